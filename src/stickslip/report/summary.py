"""A Markdown summary of a results folder written by ``stickslip run all`` (the tables in the README)."""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from stickslip.common.atomic import read_json
from stickslip.control.metrics import LOOP_UNITS

__all__ = ["PATH_SCALES", "ClosedLoopResults", "closed_loop_results", "summary_markdown", "sweep_markdown"]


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


_PAIR = ("neural", "fixed")
PATH_SCALES = {"progress": 100.0, "cross_track_rms": 1e3, "cross_track_max": 1e3, "final_distance": 1e3,
               "time_within_0.5mm": 1.0, "final_heading_error": 1.0, "completion_time": 1.0,
               "complete_for_good": 1.0, "plan_time": 1.0, "time_over_plan": 1.0}  # fmt: skip
"""The path scenarios' metrics in the summary and the report, in order, and the factor from SI to the unit
shown (%, mm, s, rad)."""


def _pair(metrics: dict, loop: str, key: str, group: str | None = None) -> tuple[Any, Any]:
    """``key`` of ``loop`` (or of ``group``) for the neural and the fixed controller (None where missing)."""
    return tuple((metrics.get(c, {}).get(group or loop) or {}).get(key) for c in _PAIR)  # type: ignore[return-value]


def _scenario_record(folder: Path) -> dict[str, Any]:
    """One complete scenario folder's results in SI units: ``main`` (its main loop's metrics, None for a path
    scenario), ``path`` (a path scenario's, else None) and ``limit`` (the limit IAE and ratios of both loops,
    None where not recorded). ValueError (with the reason) if they cannot be read."""
    run = _read_json(folder / "scenario.json")
    metrics = _read_json(folder / "metrics.json")
    try:
        rec: dict[str, Any] = {"scenario": run["scenario"], "main": None, "path": None, "limit": None}
        if "path" in metrics.get("neural", {}):
            rec["path"] = {k: _pair(metrics, "path", k) for k in PATH_SCALES}
        else:
            loop = run["main_loop"]
            if loop not in LOOP_UNITS:
                raise KeyError(f"main_loop {loop!r}")
            changed = "iae_after_change" in metrics.get("neural", {}).get(loop, {})
            rec["main"] = {"loop": loop, "iae": (*_pair(metrics, loop, "iae"), run["hand_iae"]),
                           "after": _pair(metrics, loop, "iae_after_change") if changed else None,
                           "sse": _pair(metrics, loop, "steady_state_error"),
                           "arrival": _pair(metrics, loop, "arrival_time"),
                           "stall": _pair(metrics, loop, "stall_time", "run")}  # fmt: skip
        if all("limit_iae" in metrics.get("neural", {}).get(lp, {}) for lp in ("translation", "rotation")):
            rec["limit"] = {
                lp: {"iae": metrics["neural"][lp]["limit_iae"], "ratio": _pair(metrics, lp, "limit_ratio")}
                for lp in ("translation", "rotation")
            }
    except (KeyError, TypeError, AttributeError) as err:
        raise ValueError(f"scenario.json or metrics.json lacks {err}") from None
    return rec


@dataclass(frozen=True)
class ClosedLoopResults:
    """The closed-loop scenarios of a results folder (:func:`closed_loop_results`): one record per complete
    scenario (:func:`_scenario_record`, SI units) and the incomplete ones with their reasons."""

    records: list[dict[str, Any]]
    incomplete: list[str]


def closed_loop_results(folder: str | Path) -> ClosedLoopResults:
    """The complete closed-loop scenarios of ``folder`` (a ``run all`` folder or one scenario's folder), read
    once for the summary's Markdown and the report's tables.

    Raises:
        ParameterError: the folder is empty, holds no closed-loop results, or none of them is complete.
    """
    from stickslip.common.validation import ParameterError
    from stickslip.runs.store import folder_state

    folder = Path(folder)
    if not any(folder.iterdir()):
        raise ParameterError(f"summary: {folder} is empty; allowed: a folder written by 'stickslip run'")
    candidates = _scenario_folders(folder)
    if not candidates:
        raise ParameterError(
            f"summary: {folder} holds no closed-loop results (no scenario folder with scenario.json or a "
            "closed-loop run.json); allowed: a folder written by 'stickslip run all' or by one scenario"
        )
    records: list[dict[str, Any]] = []
    incomplete: list[str] = []
    for f in candidates:
        st = folder_state(f)
        if st.state != "complete":
            incomplete.append(f"{f.name} ({st.reason or 'no manifest run.json'})")
            continue
        try:
            records.append(_scenario_record(f))
        except ValueError as err:
            incomplete.append(f"{f.name} ({err})")
    if not records:
        raise ParameterError(
            f"summary: no complete closed-loop results in {folder}; incomplete: {'; '.join(incomplete)}"
        )
    return ClosedLoopResults(records, incomplete)


def _cells(values: tuple[Any, ...], scale: float = 1.0) -> str:
    return " / ".join(_fmt(v, scale) for v in values)


def _main_row(r: dict[str, Any]) -> str:
    m = r["main"]
    _, iae_scale, err_unit, err_scale = LOOP_UNITS[m["loop"]]
    n_iae, f_iae, hand = m["iae"]
    after = "–" if m["after"] is None else _cells(m["after"], iae_scale)
    return (f"| {r['scenario']} | {m['loop']} | {_fmt(n_iae, iae_scale)} | {_fmt(f_iae, iae_scale)} "
            f"| {_fmt(hand, iae_scale)} | {after} | {_cells(m['sse'], err_scale)} {err_unit} "
            f"| {_cells(m['arrival'])} | {_cells(m['stall'])} |")  # fmt: skip


def _limit_row(r: dict[str, Any]) -> str:
    cells = []
    for loop in ("translation", "rotation"):
        iae_unit, iae_scale, _, _ = LOOP_UNITS[loop]
        limit = r["limit"][loop]["iae"]
        cells.append(f"{_fmt(limit, iae_scale)} {iae_unit}" if limit else "–")  # 0: the reference never moves
        cells.append(_cells(r["limit"][loop]["ratio"]))
    return f"| {r['scenario']} | " + " | ".join(cells) + " |"


def summary_markdown(folder: str | Path) -> str:
    """One row per complete closed-loop scenario in ``folder`` (a ``run all`` folder or one scenario's folder):
    the main loop's IAE, steady-state error, arrival time and stall time for the neural and the fixed PID, the
    hand design, and IAE after a change; then a table of the path scenarios (cross-track error, arrival).
    Incomplete scenarios (manifest ``run.json`` not complete, files not matching it, unreadable files) are
    listed below the table as incomplete, with the reason.

    Raises:
        ParameterError: the folder is empty, holds no closed-loop results, or none of them is complete.
    """
    folder = Path(folder)
    if folder.is_dir() and ((folder / "cases").is_dir() or (folder / "sweep.nc").is_file()):
        return sweep_markdown(folder)
    res = closed_loop_results(folder)
    rows = [
        "| scenario | loop | IAE neural | IAE fixed (tuned) | IAE hand design | IAE after change neural / fixed "
        "| steady-state error neural / fixed | in band from neural / fixed [s] | stall neural / fixed [s] |",
        "|---|---|---|---|---|---|---|---|---|",
        *[_main_row(r) for r in res.records if r["main"]],
    ]
    paths = [f"| {r['scenario']} | " + " | ".join(_cells(v, PATH_SCALES[k]) for k, v in r["path"].items()) + " |"
             for r in res.records if r["path"]]  # fmt: skip
    limits = [_limit_row(r) for r in res.records if r["limit"]]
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
            LIMIT_NOTE,
        ]
    if res.incomplete:
        rows.append("")
        rows.append(f"Incomplete, not in the table (rerun with --resume): {'; '.join(res.incomplete)}.")
    return "\n".join(rows)


LIMIT_NOTE = (
    "Limit IAE: the IAE of the robot's limit response (moving at its top speeds, from its own phase map, towards "
    "the reference as it is now); IAE / limit ≥ 1 is how far a controller is from what the robot can do (– where "
    "the reference never leaves the start)."
)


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
