"""What the report of ``stickslip reproduce`` shows, read from a results folder: plain data, no HTML.

:func:`collect` reads each experiment's folder (manifest, figures, JSON and NetCDF results, printed output),
the closed-loop tables (:mod:`stickslip.report.closed_loop`), the benchmark's tables, the parameter
set (Table 1) and the deviations from the paper (:mod:`stickslip.report.deviations`, measured again from the folder
where its files allow). :mod:`stickslip.report.html` renders the result.
"""

from __future__ import annotations

import dataclasses
import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from stickslip.common.atomic import read_json
from stickslip.report.tables import Cell, Table, display_unit, fmt, humanise, scaled, tidy

__all__ = ["ExperimentData", "Figure", "ReportData", "Table", "collect", "fmt", "params_table"]

_MAX_NC_TABLES = 6
_MAX_CELLS = 64
_SERIES_DIMS = {"t", "time"}

METRIC_UNITS = {
    "translation": {"iae": "m s", "ise": "m² s", "settling_time": "s", "steady_state_error": "m",
                    "effort": "V² s", "iae_after_arrival": "m s", "arrival_time": "s", "iae_after_change": "m s"},
    "rotation": {"iae": "rad s", "ise": "rad² s", "settling_time": "s", "steady_state_error": "rad",
                 "effort": "V² s", "iae_after_arrival": "rad s", "arrival_time": "s", "iae_after_change": "rad s"},
    "run": {"motor_effort": "V² s", "ripple_hold": "m", "ripple_hold_phi": "rad", "stall_time": "s"},
    "path": {"progress": "1", "final_heading_error": "rad", "cross_track_rms": "m", "cross_track_max": "m",
             "final_distance": "m", "time_within_0.5mm": "s", "completion_time": "s", "complete_for_good": "s",
             "plan_time": "s", "time_over_plan": "1"},
}  # fmt: skip
"""SI units of the closed-loop metrics (:mod:`stickslip.control.metrics`) per loop."""


@dataclass(frozen=True)
class Figure:
    """A PNG figure: its file name and bytes."""

    name: str
    png: bytes


@dataclass
class ExperimentData:
    """One experiment's results: status from its manifest, figures, tables, printed output, error."""

    name: str
    summary: str = ""
    paper: str = ""
    status: str = "not run"
    reason: str = ""
    elapsed: float | None = None
    figures: list[Figure] = field(default_factory=list)
    tables: list[Table] = field(default_factory=list)
    log: str = ""
    error: str = ""


@dataclass
class ReportData:
    """Everything the report shows (see :func:`collect`)."""

    meta: dict[str, Any]
    params: Table
    experiments: list[ExperimentData]
    closed_loop: list[Table]
    benchmark: list[Table]
    deviations: list[dict[str, str]]
    failures: list[tuple[str, str]]


def params_table(params: Any = None) -> Table:
    """Table 1: every :class:`~stickslip.robot.params.RobotParams` field, its value, unit and meaning."""
    from stickslip.robot.params import RobotParams

    params = params or RobotParams()
    doc = RobotParams.__doc__ or ""
    rows = []
    for f in dataclasses.fields(RobotParams):
        line = next((ln.strip() for ln in doc.splitlines() if ln.strip().startswith(f"{f.name}:")), f"{f.name}:")
        text = line.partition(":")[2].strip()
        m = re.search(r"\[([^\]]+)\]", text)
        unit = m.group(1) if m else ""
        desc = re.sub(r"\s*\[[^\]]+\]", "", text).rstrip(".")
        rows.append([f.name, getattr(params, f.name), unit, desc])
    return Table("Parameter set (paper Table 1, SI units)", ["field", "value", "unit", "meaning"], rows,
                 "Motor winding R = 11.2 Ω and L = 0.102 mH of Table 1 are not fields: eq 20 is the actuator "
                 "model (plant.md §2.7).")  # fmt: skip


def _read_json(path: Path) -> Any:
    try:
        return read_json(path)
    except (OSError, ValueError):
        return None


def _metrics_tables(metrics: dict[str, Any]) -> list[Table]:
    """``metrics.json`` ({controller: {loop: {metric: value}}}): one table per loop, a row per metric (in the
    figures' units) and a column per controller."""
    loops: dict[str, list[str]] = {}
    for per_loop in metrics.values():
        for loop, vals in (per_loop or {}).items():
            if isinstance(vals, dict):
                keys = loops.setdefault(loop, [])
                keys += [k for k in vals if k not in keys]
    controllers = [c for c, per in metrics.items() if isinstance(per, dict)]
    tables = []
    for loop, keys in loops.items():
        units = METRIC_UNITS.get(loop, {})
        rows: list[list[Cell]] = []
        for k in keys:
            unit, scale = display_unit(units.get(k))
            if k == "progress":  # a fraction of the path, shown as the closed-loop table shows it
                unit, scale = "%", 100.0
            label = humanise(k) + (f" [{unit}]" if unit else "")
            cells = [(metrics[c].get(loop) or {}).get(k) for c in controllers]
            rows.append([label, *[scaled(v, scale) for v in cells]])
        title = f"{loop.capitalize()} loop: every metric of each controller" if loop != "run" else (
            "The whole run: motor effort, ripple while holding, stall time")  # fmt: skip
        tables.append(Table(title, ["metric", *controllers], rows))
    return tables


def _leaves(obj: Any, path: tuple[str, ...] = ()) -> list[tuple[tuple[str, ...], Any]]:
    if isinstance(obj, dict):
        out = []
        for k, v in obj.items():
            out += _leaves(v, (*path, str(k)))
        return out
    return [(path, obj)]


def json_tables(name: str, data: Any) -> list[Table]:
    """A JSON result as tables: leaves grouped by their parent, one table per set of leaf names."""
    if not isinstance(data, dict):
        return []
    groups: dict[tuple[str, ...], dict[str, Any]] = {}
    for path, value in _leaves(data):
        if not path:
            continue
        if isinstance(value, list) and len(value) > 8:
            continue  # per-seed or per-robot lists: in the NetCDF
        groups.setdefault(path[:-1], {})[path[-1]] = value
    by_keys: dict[tuple[str, ...], list[tuple[tuple[str, ...], dict[str, Any]]]] = {}
    for parent, leaves in groups.items():
        by_keys.setdefault(tuple(leaves), []).append((parent, leaves))
    tables = []
    for keys, members in by_keys.items():
        if len(members) == 1 and len(keys) > 8:  # a flat record: two columns
            parent, leaves = members[0]
            rows = [[humanise(k), v] for k, v in leaves.items()]
            tables.append(Table(f"{name}: {' / '.join(parent) or 'values'}", ["name", "value"], rows))
            continue
        rows = [[" / ".join(parent) or "–", *[leaves[k] for k in keys]] for parent, leaves in members]
        tables.append(Table(name, ["", *[humanise(k) for k in keys]], rows))
    return tables


def _item(x: Any) -> Any:
    """A NumPy scalar as a Python value (strings and objects as they are)."""
    return x.item() if hasattr(x, "item") else x


def netcdf_tables(path: Path) -> list[Table]:
    """A NetCDF result's small variables (at most 2 dimensions, none of them time) as tables, in the figures'
    units, each column explained by its variable's long name."""
    import numpy as np
    import xarray as xr

    tables: list[Table] = []
    try:
        ds = xr.open_dataset(path, engine="scipy")
    except Exception:  # an unreadable file: its manifest check reports it
        return tables
    with ds:
        one_d: dict[str, list[str]] = {}
        two_d: list[str] = []
        for name, var in ds.data_vars.items():
            if set(var.dims) & _SERIES_DIMS or not 1 <= var.ndim <= 2 or var.size > _MAX_CELLS:
                continue
            if var.ndim == 1:
                one_d.setdefault(str(var.dims[0]), []).append(str(name))
            else:
                two_d.append(str(name))

        def shown(v: str) -> tuple[str, float]:
            unit, scale = display_unit(ds[v].attrs.get("units"))
            label = str(ds[v].attrs.get("symbol") or humanise(v))
            return (f"{label} [{unit}]" if unit else label), scale

        def tip(v: str) -> str:
            return str(ds[v].attrs.get("long_name", ""))

        def coord(dim: str) -> list[Cell]:
            if dim not in ds.coords:
                return list(range(ds.sizes[dim]))
            _, scale = shown(dim)
            return [scaled(_item(x), scale) for x in ds[dim].values]

        def label(dim: str) -> str:
            return shown(dim)[0] if dim in ds.coords else humanise(dim)

        def values(v: str) -> Any:
            """``v``'s values, with rounding noise (below 1e-9 of its largest magnitude) written as 0."""
            arr = np.asarray(ds[v].values)
            if arr.dtype.kind == "f" and arr.size and np.isfinite(arr).any():
                arr = np.where(np.abs(arr) < 1e-9 * np.nanmax(np.abs(arr)), 0.0, arr)
            return arr

        for dim, names in one_d.items():
            header = [label(dim), *[shown(n)[0] for n in names]]
            scales = [shown(n)[1] for n in names]
            cols = [[scaled(_item(x), sc) for x in values(n)] for n, sc in zip(names, scales, strict=True)]
            rows = [[c, *[col[i] for col in cols]] for i, c in enumerate(coord(dim))]
            what = tip(dim) or humanise(dim)
            tables.append(Table(f"{path.name}: per {what}", header, rows, tips=[tip(dim), *map(tip, names)]))
        for name in two_d:
            var = ds[name]
            d0, d1 = (str(d) for d in var.dims)
            head, scale = shown(name)
            header = [f"{head}: {label(d0)} \\ {label(d1)}", *[fmt(c) for c in coord(d1)]]
            vals = values(name)
            rows = [[c, *[scaled(_item(vals[i, j]), scale) for j in range(vals.shape[1])]]
                    for i, c in enumerate(coord(d0))]  # fmt: skip
            tables.append(Table(f"{path.name}: {tip(name) or humanise(name)} per {label(d0)} and {label(d1)}",
                                header, rows))  # fmt: skip
    return tables[:_MAX_NC_TABLES]


def benchmark_tables(folder: Path) -> list[Table]:
    """The benchmark's results per controller variant (summary.json) and after each change (benchmark.json)."""
    summary = _read_json(folder / "summary.json")
    record = _read_json(folder / "benchmark.json") or {}
    if not isinstance(summary, dict):
        return []
    opts = record.get("options") or {}
    size = f"{opts.get('robots', '?')} robots × {opts.get('seeds', '?')} seed(s)"
    header = ["variant", "median", "mean", "worst", "robots over 2×", "mean", "worst", "divergences",
              "nominal robot: IAE / nominal PID"]  # fmt: skip
    groups = [("", 1), ("IAE / the robot's limit", 4), ("IAE / robust PID", 2), ("", 2)]
    keys = ("limit_ratio_median", "limit_ratio_mean", "limit_ratio_worst", "robots_over_2x", "iae_ratio_mean",
            "iae_ratio_worst", "divergences", "nominal_ratio")  # fmt: skip
    rows: list[list[Cell]] = [[v, *[s.get(k) for k in keys]] for v, s in summary.items()]
    tables = [Table(f"Benchmark ({size}): every controller variant, designed on the nominal robot", header, rows,
                    "IAE over the robot's limit: per test robot (mean over seeds), the IAE over the least IAE any "
                    "controller could reach, moving at the robot's own top speeds from its phase map; IAE / "
                    "robust PID: per robot, to the robust PID's IAE on the same robot; divergences over every run "
                    "of the variant (NaN/inf or an error above 30 mm).", groups)]  # fmt: skip
    changes = record.get("changes") or {}
    if changes:
        variants = list(next(iter(changes.values())))
        header = ["variant"]
        groups = [("", 1)]
        for change in changes:
            header += ["IAE after [mm s]", "/ nominal PID"]
            groups.append((f"after the {change.replace('-', ' ')}", 2))
        rows = []
        for v in variants:
            row: list[Cell] = [v]
            for per in changes.values():
                got = per.get(v) or {}
                row += [scaled(got.get("iae_after_change"), 1e3), got.get("after_change_ratio_to_nominal_pid")]
            rows.append(row)
        tables.append(
            Table(
                "Benchmark: after a change of the nominal robot's plant, every variant",
                header,
                rows,
                "IAE from the change to the end, and over the nominal PID's on the same run.",
                groups,
            )
        )
    targets = record.get("targets") or {}
    if targets:
        quick = int(opts.get("robots", 64) or 64) < 64
        note = ("This run is smaller than the benchmark the targets are set for (64 robots × 3 seeds): they are "
                "checked, not met or missed in earnest." if quick else "")  # fmt: skip
        tables.append(Table("Benchmark: its targets", ["target", "met or missed"],
                            [[k, "met" if ok else "missed"] for k, ok in targets.items()], note))  # fmt: skip
    return tables


def _experiment(folder: Path, name: str, step: dict[str, Any] | None) -> ExperimentData:
    from stickslip.runs.experiment import load_catalogues

    REGISTRY = load_catalogues()
    from stickslip.runs.store import folder_state

    exp = REGISTRY.get(name)
    data = ExperimentData(name, exp.summary if exp else "", exp.figures if exp else "")
    target = folder / name
    log = folder / "logs" / f"{name}.txt"
    data.log = log.read_text(encoding="utf-8", errors="replace") if log.is_file() else ""
    st = folder_state(target)
    manifest = st.manifest or {}
    if step:
        data.elapsed = step.get("elapsed")
    if st.state == "complete":
        data.status = "complete"
    elif st.state == "empty":
        data.status = "not run" if not step else step.get("status", "failed")
        data.reason = (step or {}).get("error", "") or "no manifest"
    else:
        data.status = "failed" if manifest.get("status") == "failed" else "incomplete"
        data.reason = st.reason
    if data.status != "complete":
        err = target / "error.txt"
        data.error = (err.read_text(encoding="utf-8", errors="replace") if err.is_file()
                      else (manifest.get("error") or (step or {}).get("error") or ""))  # fmt: skip
        return data
    # the experiment's own files (not, say, the benchmark's sweep cases in sub-folders)
    files = [target / e["path"] for e in manifest.get("files", []) if len(Path(e["path"]).parts) == 1]
    data.figures = [Figure(p.name, p.read_bytes()) for p in sorted(files) if p.suffix == ".png"]
    if (target / "metrics.json").is_file():
        data.tables += _metrics_tables(_read_json(target / "metrics.json") or {})
    for p in sorted(files):
        if p.suffix == ".json" and p.name not in (
            "metrics.json",
            "summary.json",
            "benchmark.json",
            "scenario.json",
        ):
            data.tables += json_tables(p.name, _read_json(p))
    if "metrics.json" not in {p.name for p in files} and name != "benchmark":
        for p in sorted(files):
            if p.suffix == ".nc":
                data.tables += netcdf_tables(p)
    data.tables = tidy(data.tables)
    return data


def _safe_experiment(folder: Path, name: str, step: dict[str, Any] | None) -> ExperimentData:
    """:func:`_experiment`, or its error as the experiment's status: one unreadable folder must not lose the
    report."""
    try:
        return _experiment(folder, name, step)
    except Exception as err:
        import traceback

        return ExperimentData(
            name,
            status="unreadable",
            reason=f"its results could not be read ({err})",
            error=traceback.format_exc(),
        )


def collect(folder: str | Path, record: dict[str, Any], names: list[str]) -> ReportData:
    """Everything the report shows, from ``folder`` and the reproduce record (settings, steps, machine)."""
    from stickslip.common.validation import ParameterError
    from stickslip.common.version import __version__
    from stickslip.report.closed_loop import closed_loop_tables
    from stickslip.report.deviations import DEVIATIONS, measured
    from stickslip.report.summary import closed_loop_results

    folder = Path(folder)
    steps = record.get("steps") or {}
    experiments = [_safe_experiment(folder, n, steps.get(n)) for n in names]
    try:
        closed = closed_loop_tables(closed_loop_results(folder))
    except (ParameterError, OSError, ValueError):
        closed = []
    bench = next((e for e in experiments if e.name == "benchmark" and e.status == "complete"), None)
    benchmark = tidy(benchmark_tables(folder / "benchmark")) if bench else []
    deviations = []
    for d in DEVIATIONS:
        now = measured(d, folder)
        deviations.append({"key": d.key, "kind": d.kind, "topic": d.topic, "paper": d.paper, "ours": d.ours,
                           "reason": d.reason, "command": d.command, "recorded": d.recorded,
                           "measured": now or ""})  # fmt: skip
    failures = [(e.name, (e.reason or e.status) + (f": {e.error.strip().splitlines()[-1]}"
                                                   if e.error.strip() else ""))
                for e in experiments if e.status != "complete"]  # fmt: skip
    meta = {
        "command": " ".join(record.get("command") or []),
        "version": __version__,
        "quick": bool((record.get("settings") or {}).get("quick")),
        "status": record.get("status", "?"),
        "started": record.get("started"),
        "ended": record.get("ended"),
        "wall_s": record.get("wall_s"),
        "cpu_s": record.get("cpu_s"),
        "workers": record.get("workers"),
        "machine": record.get("machine") or {},
        "missing": record.get("missing") or [],
    }
    return ReportData(meta, params_table(), experiments, closed, benchmark, deviations, failures)
