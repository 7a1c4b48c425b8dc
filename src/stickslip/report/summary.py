"""A Markdown summary of a results folder written by ``stickslip run all`` (the tables in the README)."""

from __future__ import annotations

import json
import math
from pathlib import Path

from stickslip.common.atomic import read_json
from stickslip.control.metrics import LOOP_UNITS

__all__ = ["summary_markdown", "sweep_markdown"]


def _fmt(value: float | None, scale: float = 1.0) -> str:
    if value is None or (isinstance(value, float) and not math.isfinite(value)):
        return "–"
    return f"{value * scale:.3g}"


def _read_json(path: Path) -> dict:
    try:
        data = read_json(path)
    except FileNotFoundError:
        raise ValueError(f"{path.name} is missing") from None
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as err:
        raise ValueError(f"{path.name} is unreadable ({err})") from None
    if not isinstance(data, dict):
        raise ValueError(f"{path.name} is not a JSON object")
    return data


def _scenario_folders(folder: Path) -> list[Path]:
    """``folder`` itself if it is one scenario's folder, else its sub-folders that hold a scenario's files."""
    from stickslip.runs.store import ManifestError, read_manifest
    from stickslip.studies.scenarios import SCENARIOS

    def is_scenario(f: Path) -> bool:
        if (f / "scenario.json").is_file():
            return True
        try:
            m = read_manifest(f)
        except ManifestError:
            return (f / "metrics.json").is_file() or f.name in SCENARIOS
        return m is not None and m.get("experiment") in SCENARIOS

    if is_scenario(folder):
        return [folder]
    return [f for f in sorted(folder.iterdir()) if f.is_dir() and is_scenario(f)]


def _row(folder: Path) -> str | None:
    """The table row of one complete scenario folder; ValueError (with the reason) if it cannot be read."""
    run = _read_json(folder / "scenario.json")
    metrics = _read_json(folder / "metrics.json")
    if "path" in metrics.get("neural", {}):
        return None  # a path scenario: its own table
    try:
        loop = run["main_loop"]
        _, iae_scale, err_unit, err_scale = LOOP_UNITS[loop]
        n = metrics.get("neural", {}).get(loop, {})
        f = metrics.get("fixed", {}).get(loop, {})
        stall = [metrics.get(c, {}).get("run", {}).get("stall_time") for c in ("neural", "fixed")]
        after = "–"
        if "iae_after_change" in n:
            after = f"{_fmt(n['iae_after_change'], iae_scale)} / {_fmt(f.get('iae_after_change'), iae_scale)}"
        return (
            f"| {run['scenario']} | {loop} | {_fmt(n.get('iae'), iae_scale)} | {_fmt(f.get('iae'), iae_scale)} "
            f"| {_fmt(run['hand_iae'], iae_scale)} | {after} "
            f"| {_fmt(n.get('steady_state_error'), err_scale)} / {_fmt(f.get('steady_state_error'), err_scale)} "
            f"{err_unit} | {_fmt(n.get('arrival_time'))} / {_fmt(f.get('arrival_time'))} "
            f"| {_fmt(stall[0])} / {_fmt(stall[1])} |"
        )
    except (KeyError, TypeError, AttributeError) as err:
        raise ValueError(f"scenario.json or metrics.json lacks {err}") from None


def _limit_row(folder: Path) -> str | None:
    """The row of the limit table: each loop's IAE over the limit IAE of the robot (None: no limits recorded)."""
    metrics = _read_json(folder / "metrics.json")
    run = _read_json(folder / "scenario.json")
    cells = []
    for loop in ("translation", "rotation"):
        iae_unit, iae_scale, _, _ = LOOP_UNITS[loop]
        n = metrics.get("neural", {}).get(loop, {})
        f = metrics.get("fixed", {}).get(loop, {})
        if "limit_iae" not in n:
            return None
        cells.append(f"{_fmt(n['limit_iae'], iae_scale)} {iae_unit}")
        cells.append(f"{_fmt(n.get('limit_ratio'))} / {_fmt(f.get('limit_ratio'))}")
    return f"| {run['scenario']} | " + " | ".join(cells) + " |"


def _path_row(folder: Path) -> str | None:
    """The path-table row of a guidance scenario's folder (None for a reference-tracking scenario)."""
    metrics = _read_json(folder / "metrics.json")
    if "path" not in metrics.get("neural", {}):
        return None
    cells = []
    keys = (
        ("progress", 100.0),
        ("cross_track_rms", 1e3),
        ("cross_track_max", 1e3),
        ("final_distance", 1e3),
        ("time_within_0.5mm", 1.0),
        ("final_heading_error", 1.0),
    )
    for key, scale in keys:
        n = metrics["neural"]["path"].get(key)
        f = metrics.get("fixed", {}).get("path", {}).get(key)
        cells.append(f"{_fmt(n, scale)} / {_fmt(f, scale)}")
    return f"| {_read_json(folder / 'scenario.json')['scenario']} | " + " | ".join(cells) + " |"


def summary_markdown(folder: str | Path) -> str:
    """One row per complete closed-loop scenario in ``folder`` (a ``run all`` folder or one scenario's folder):
    the main loop's IAE, steady-state error, arrival time and stall time for the neural and the fixed PID, the
    hand design, and IAE after a change; then a table of the path scenarios (cross-track error, arrival).
    Incomplete scenarios (manifest ``run.json`` not complete, files not matching it, unreadable files) are
    listed below the table as incomplete, with the reason.

    Raises:
        ParameterError: the folder is empty, holds no closed-loop results, or none of them is complete.
    """
    from stickslip.common.validation import ParameterError
    from stickslip.runs.store import folder_state

    folder = Path(folder)
    if not any(folder.iterdir()):
        raise ParameterError(f"summary: {folder} is empty; allowed: a folder written by 'stickslip run'")
    if (folder / "cases").is_dir() or (folder / "sweep.nc").is_file():
        return sweep_markdown(folder)
    candidates = _scenario_folders(folder)
    if not candidates:
        raise ParameterError(
            f"summary: {folder} holds no closed-loop results (no scenario folder with scenario.json or a "
            "closed-loop run.json); allowed: a folder written by 'stickslip run all' or by one scenario"
        )
    rows = [
        "| scenario | loop | IAE neural | IAE fixed (tuned) | IAE hand design | IAE after change neural / fixed "
        "| steady-state error neural / fixed | in band from neural / fixed [s] | stall neural / fixed [s] |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    incomplete: list[str] = []
    paths: list[str] = []
    limits: list[str] = []
    for f in candidates:
        st = folder_state(f)
        if st.state != "complete":
            incomplete.append(f"{f.name} ({st.reason or 'no manifest run.json'})")
            continue
        try:
            row = _row(f)
            path_row = _path_row(f)
            limit_row = _limit_row(f)
            if row:
                rows.append(row)
            if limit_row:
                limits.append(limit_row)
        except ValueError as err:
            incomplete.append(f"{f.name} ({err})")
            continue
        if path_row:
            paths.append(path_row)
    if len(rows) == 2 and not paths:
        raise ParameterError(
            f"summary: no complete closed-loop results in {folder}; incomplete: {'; '.join(incomplete)}"
        )
    rows.append("")
    rows.append(
        f"IAE in {LOOP_UNITS['translation'][0]} (translation) or {LOOP_UNITS['rotation'][0]} (rotation). "
        "Hand design: the fixed PID at the tuning's start gains, on the same plant (change included). "
        "In band: from when the main loop's error stays within 0.2 mm or 0.01 rad."
    )
    if paths:
        rows += [
            "",
            "| path scenario | path run neural / fixed [%] | cross-track RMS [mm] | cross-track max [mm] "
            "| final distance to the end [mm] | within 0.5 mm of the end from [s] | final heading error [rad] |",
            "|---|---|---|---|---|---|---|",
            *paths,
        ]
    if limits:
        rows += [
            "",
            "| scenario | limit IAE of x | IAE / limit of x, neural / fixed | limit IAE of φ "
            "| IAE / limit of φ, neural / fixed |",
            "|---|---|---|---|---|",
            *limits,
            "",
            "Limit IAE: the IAE of the robot's limit response (moving at its top speeds, from its own phase map, "
            "towards the reference as it is now); IAE / limit ≥ 1 is how far a controller is from what the robot "
            "can do (– where the reference never leaves the start).",
        ]
    if incomplete:
        rows.append("")
        rows.append(f"Incomplete, not in the table (rerun with --resume): {'; '.join(incomplete)}.")
    return "\n".join(rows)


def sweep_markdown(folder: str | Path, metrics: list[str] | None = None) -> str:
    """A sweep folder's results as a Markdown table: one row per grid point (and population member), the
    figure's metrics (default: both controllers' main-loop IAE, or the drive's steady rates) as the mean over
    seeds with min … max, and the failed cases.

    Raises:
        ParameterError: the sweep is not complete (no ``sweep.nc``; ``--resume`` completes it).
    """
    import numpy as np

    from stickslip.common.validation import ParameterError
    from stickslip.runs.store import folder_state
    from stickslip.runs.sweep import _default_metrics, load_sweep

    folder = Path(folder)
    st = folder_state(folder)
    if st.state != "complete":
        why = st.reason or st.state
        if why.startswith("status running"):
            why = "its manifest says running: the sweep is still running, or was stopped without saying so"
        raise ParameterError(f"summary: {folder} holds a sweep that is not complete ({why}); "
                             "'stickslip sweep ... --resume' completes it")  # fmt: skip
    ds = load_sweep(folder)
    names = metrics or _default_metrics(str(ds.attrs["experiment"]), ds) or [
        str(v) for v in ds.data_vars if v not in ("status", "error", "case_id", "elapsed")][:3]  # fmt: skip
    point_dims = [str(d) for d in ds.status.dims if d != "seed"]
    sampled = [str(c) for c in ds.coords if ds[c].dims == ("sample",) and c != "sample"]
    header = [*point_dims, *sampled, *names, "failed"]
    rows = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    seeds = ds.sizes.get("seed", 1)
    for index in np.ndindex(*[ds.sizes[d] for d in point_dims]):
        sel = ds.isel(dict(zip(point_dims, index, strict=True)))
        cells = [f"{sel[d].values.item():.4g}" if np.issubdtype(sel[d].dtype, np.number) else str(sel[d].values)
                 for d in point_dims]  # fmt: skip
        cells += [f"{float(sel[c].values):.4g}" for c in sampled]
        for name in names:
            v = np.asarray(sel[name].values, dtype=float).ravel()
            ok = v[np.isfinite(v)]
            if not ok.size:
                cells.append("–")
            elif seeds > 1:
                cells.append(f"{ok.mean():.4g} ({ok.min():.4g} … {ok.max():.4g})")
            else:
                cells.append(f"{ok.mean():.4g}")
        cells.append(str(int(np.sum(np.asarray(sel.status.values).ravel() != "complete"))))
        rows.append("| " + " | ".join(cells) + " |")
    note = f"{ds.attrs['experiment']}: {int(ds.attrs['n_cases'])} cases, {int(ds.attrs['n_failed'])} failed"
    if seeds > 1:
        note += f"; mean over {seeds} seeds (min … max)"
    return "\n".join([note + "; SI units", "", *rows])
