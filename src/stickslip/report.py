"""A Markdown summary of a results folder written by ``stickslip run all`` (the tables in the README)."""

from __future__ import annotations

import json
import math
from pathlib import Path

__all__ = ["LOOP_UNITS", "summary_markdown"]

LOOP_UNITS = {"translation": ("mm s", 1e3, "mm", 1e3), "rotation": ("rad s", 1.0, "rad", 1.0)}
"""Per loop: (IAE unit, IAE scale from SI, error unit, error scale from SI) used in printed summaries."""


def _fmt(value: float | None, scale: float = 1.0) -> str:
    if value is None or (isinstance(value, float) and not math.isfinite(value)):
        return "–"
    return f"{value * scale:.3g}"


def summary_markdown(folder: str | Path) -> str:
    """One row per closed-loop scenario found in ``folder``: the main loop's IAE, steady-state error and
    settling time for the neural and the tuned fixed PID, the hand-design start point, and IAE after a change."""
    folder = Path(folder)
    rows = [
        "| scenario | loop | IAE neural | IAE fixed (tuned) | IAE hand design | IAE after change neural / fixed "
        "| steady-state error neural / fixed | in band from neural / fixed [s] | stall neural / fixed [s] |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    found = sorted(folder.glob("*/scenario.json")) or sorted(folder.glob("scenario.json"))
    for info_json in found:
        run = json.loads(info_json.read_text())
        metrics = json.loads((info_json.parent / "metrics.json").read_text())
        loop = run["main_loop"]
        _, iae_scale, err_unit, err_scale = LOOP_UNITS[loop]
        n = metrics.get("neural", {}).get(loop, {})
        f = metrics.get("fixed", {}).get(loop, {})
        after = "–"
        if "iae_after_change" in n:
            after = f"{_fmt(n['iae_after_change'], iae_scale)} / {_fmt(f.get('iae_after_change'), iae_scale)}"
        rows.append(
            f"| {run['scenario']} | {loop} | {_fmt(n.get('iae'), iae_scale)} | {_fmt(f.get('iae'), iae_scale)} "
            f"| {_fmt(run['hand_iae'], iae_scale)} | {after} "
            f"| {_fmt(n.get('steady_state_error'), err_scale)} / {_fmt(f.get('steady_state_error'), err_scale)} "
            f"{err_unit} | {_fmt(n.get('arrival_time'))} / {_fmt(f.get('arrival_time'))} "
            f"| {_fmt(metrics.get('neural', {}).get('run', {}).get('stall_time'))} / "
            f"{_fmt(metrics.get('fixed', {}).get('run', {}).get('stall_time'))} |"
        )
    rows.append("")
    rows.append(
        f"IAE in {LOOP_UNITS['translation'][0]} (translation) or {LOOP_UNITS['rotation'][0]} (rotation). "
        "Hand design: the fixed PID at the tuning's start gains, on the same plant (change included)."
    )
    paths = []
    for info_json in found:
        metrics = json.loads((info_json.parent / "metrics.json").read_text())
        if "path" not in metrics.get("neural", {}):
            continue
        name = json.loads(info_json.read_text())["scenario"]
        cells = []
        for key, scale in (("cross_track_rms", 1e3), ("cross_track_max", 1e3), ("final_distance", 1e3),
                           ("time_within_0.5mm", 1.0)):  # fmt: skip
            n = metrics["neural"]["path"].get(key)
            f = metrics.get("fixed", {}).get("path", {}).get(key)
            cells.append(f"{_fmt(n, scale)} / {_fmt(f, scale)}")
        paths.append(f"| {name} | " + " | ".join(cells) + " |")
    if paths:
        rows += [
            "",
            "| path scenario | cross-track RMS neural / fixed [mm] | cross-track max [mm] | final distance to the "
            "end [mm] | within 0.5 mm of the end from [s] |",
            "|---|---|---|---|---|",
            *paths,
        ]
    return "\n".join(rows)
