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
        "| steady-state error neural / fixed | settling neural / fixed [s] |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for run_json in sorted(folder.glob("*/scenario.json")):
        run = json.loads(run_json.read_text())
        metrics = json.loads((run_json.parent / "metrics.json").read_text())
        loop = run["tuning"]["loop"]
        _, iae_scale, err_unit, err_scale = LOOP_UNITS[loop]
        n = metrics.get("neural", {}).get(loop, {})
        f = metrics.get("fixed", {}).get(loop, {})
        after = "–"
        if "iae_after_change" in n:
            after = f"{_fmt(n['iae_after_change'], iae_scale)} / {_fmt(f.get('iae_after_change'), iae_scale)}"
        rows.append(
            f"| {run['scenario']} | {loop} | {_fmt(n.get('iae'), iae_scale)} | {_fmt(f.get('iae'), iae_scale)} "
            f"| {_fmt(run['tuning']['start_iae'], iae_scale)} | {after} "
            f"| {_fmt(n.get('steady_state_error'), err_scale)} / {_fmt(f.get('steady_state_error'), err_scale)} "
            f"{err_unit} | {_fmt(n.get('settling_time'))} / {_fmt(f.get('settling_time'))} |"
        )
    rows.append("")
    rows.append(f"IAE in {LOOP_UNITS['translation'][0]} (translation) or {LOOP_UNITS['rotation'][0]} (rotation). "
                "Hand design: the fixed PID at the tuning's start gains, on the nominal plant.")  # fmt: skip
    return "\n".join(rows)
