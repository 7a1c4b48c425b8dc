"""What the report of ``stickslip reproduce`` shows, read from a results folder: plain data, no HTML.

:func:`collect` reads each experiment's folder (manifest, figures, JSON and NetCDF results, printed output),
the closed-loop tables of :func:`stickslip.report.summary.summary_markdown`, the benchmark's tables, the parameter
set (Table 1) and the deviations from the paper (:mod:`stickslip.report.deviations`, measured again from the folder
where its files allow). :mod:`stickslip.report.html` renders the result.
"""

from __future__ import annotations

import dataclasses
import math
import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from stickslip.common.atomic import read_json

__all__ = ["ExperimentData", "Figure", "ReportData", "Table", "collect", "markdown_tables", "params_table"]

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
             "final_distance": "m", "time_within_0.5mm": "s"},
}  # fmt: skip
"""SI units of the closed-loop metrics (:mod:`stickslip.control.metrics`) per loop."""


@dataclass(frozen=True)
class Table:
    """A table: ``header`` and ``rows`` of text cells, a ``title`` and a ``note`` below it."""

    title: str
    header: list[str]
    rows: list[list[str]]
    note: str = ""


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


def fmt(value: Any, digits: int = 4) -> str:
    """A cell: numbers to ``digits`` significant digits, None/NaN as '–', lists shortened."""
    if value is None:
        return "–"
    if isinstance(value, bool):
        return "yes" if value else "no"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        return "–" if not math.isfinite(value) else f"{value:.{digits}g}"
    if isinstance(value, list | tuple):
        shown = ", ".join(fmt(v, digits) for v in value[:6])
        return f"[{shown}{', …' if len(value) > 6 else ''}]"
    return str(value)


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
        rows.append([f.name, fmt(getattr(params, f.name), 6), unit, desc])
    return Table("Parameter set (paper Table 1, SI units)", ["field", "value", "unit", "meaning"], rows,
                 "Motor winding R = 11.2 Ω and L = 0.102 mH of Table 1 are not fields: eq 20 is the actuator "
                 "model (plant.md §2.7).")  # fmt: skip


def markdown_tables(text: str, title: str = "") -> list[Table]:
    """The pipe tables of a Markdown text; the paragraph after a table becomes its note."""
    tables: list[Table] = []
    lines = text.splitlines()
    i = 0
    while i < len(lines):
        if lines[i].startswith("|") and i + 1 < len(lines) and re.match(r"^\|(\s*-+\s*\|)+$", lines[i + 1]):
            header = [c.strip() for c in lines[i].strip().strip("|").split("|")]
            rows = []
            i += 2
            while i < len(lines) and lines[i].startswith("|"):
                rows.append([c.strip() for c in lines[i].strip().strip("|").split("|")])
                i += 1
            note = []
            j = i
            while j < len(lines) and not lines[j].strip():
                j += 1
            while j < len(lines) and lines[j].strip() and not lines[j].startswith("|"):
                note.append(lines[j].strip())
                j += 1
            tables.append(Table(title, header, rows, " ".join(note)))
            i = j
        else:
            i += 1
    return tables


def _read_json(path: Path) -> Any:
    try:
        return read_json(path)
    except (OSError, ValueError):
        return None


def _metrics_tables(metrics: dict[str, Any]) -> list[Table]:
    """``metrics.json`` ({controller: {loop: {metric: value}}}): one table per loop, a row per controller."""
    loops: dict[str, list[str]] = {}
    for per_loop in metrics.values():
        for loop, vals in (per_loop or {}).items():
            if isinstance(vals, dict):
                keys = loops.setdefault(loop, [])
                keys += [k for k in vals if k not in keys]
    tables = []
    for loop, keys in loops.items():
        units = METRIC_UNITS.get(loop, {})
        header = ["controller", *[f"{k} [{units[k]}]" if k in units else k for k in keys]]
        rows = [[ctrl, *[fmt((per.get(loop) or {}).get(k)) for k in keys]] for ctrl, per in metrics.items()
                if isinstance(per, dict) and loop in per]  # fmt: skip
        tables.append(Table(f"metrics.json: {loop}", header, rows))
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
            rows = [[k, fmt(v)] for k, v in leaves.items()]
            tables.append(Table(f"{name}: {' / '.join(parent) or 'values'}", ["name", "value"], rows))
            continue
        rows = [[" / ".join(parent) or "–", *[fmt(leaves[k]) for k in keys]] for parent, leaves in members]
        tables.append(Table(name, ["", *keys], rows))
    return tables


def _item(x: Any) -> Any:
    """A NumPy scalar as a Python value (strings and objects as they are)."""
    return x.item() if hasattr(x, "item") else x


def netcdf_tables(path: Path) -> list[Table]:
    """A NetCDF result's small variables (at most 2 dimensions, none of them time) as tables, with units."""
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

        def label(v: str) -> str:
            unit = ds[v].attrs.get("units")
            return f"{v} [{unit}]" if unit else v

        def coord(dim: str) -> list[str]:
            values = ds[dim].values if dim in ds.coords else np.arange(ds.sizes[dim])
            return [fmt(_item(x)) for x in values]

        for dim, names in one_d.items():
            cols = [np.asarray(ds[n].values) for n in names]
            unit = ds[dim].attrs.get("units") if dim in ds.coords else None
            header = [f"{dim} [{unit}]" if unit else dim, *[label(n) for n in names]]
            rows = [[c, *[fmt(_item(col[i])) for col in cols]] for i, c in enumerate(coord(dim))]
            tables.append(Table(path.name, header, rows))
        for name in two_d:
            var = ds[name]
            d0, d1 = (str(d) for d in var.dims)
            header = [f"{label(name)}: {d0} \\ {d1}", *coord(d1)]
            vals = np.asarray(var.values)
            rows = [[c, *[fmt(_item(vals[i, j])) for j in range(vals.shape[1])]] for i, c in enumerate(coord(d0))]
            tables.append(Table(path.name, header, rows))
    return tables[:_MAX_NC_TABLES]


def benchmark_tables(folder: Path) -> list[Table]:
    """The benchmark's results per controller variant (summary.json) and after each change (benchmark.json)."""
    summary = _read_json(folder / "summary.json")
    record = _read_json(folder / "benchmark.json") or {}
    if not isinstance(summary, dict):
        return []
    opts = record.get("options") or {}
    size = f"{opts.get('robots', '?')} robots × {opts.get('seeds', '?')} seed(s)"
    header = ["variant", "IAE / robust PID, mean", "worst", "divergences", "nominal robot, IAE / nominal PID"]
    rows = [[v, fmt(s.get("iae_ratio_mean"), 4), fmt(s.get("iae_ratio_worst"), 4), fmt(s.get("divergences")),
             fmt(s.get("nominal_ratio"), 4)] for v, s in summary.items()]  # fmt: skip
    rows.append(["robust_pid", "1", "1", "–", "–"])
    tables = [Table(f"Benchmark ({size}): every controller variant", header, rows,
                    "Ratios per robot to the robust PID's IAE on the same robot; divergences over every run of "
                    "the variant (NaN/inf or an error above 30 mm).")]  # fmt: skip
    changes = record.get("changes") or {}
    if changes:
        variants = list(next(iter(changes.values())))
        header = ["change on the nominal robot", *[f"{v}: IAE after [mm s]" for v in variants],
                  "neural / nominal PID"]  # fmt: skip
        rows = []
        for change, per in changes.items():
            cells = [fmt((per.get(v) or {}).get("iae_after_change", float("nan")) * 1e3, 3) for v in variants]
            ratio = (per.get("neural") or {}).get("after_change_ratio_to_nominal_pid")
            rows.append([change, *cells, fmt(ratio, 4)])
        tables.append(Table("Benchmark: after a change", header, rows))
    targets = record.get("targets") or {}
    if targets:
        tables.append(Table("Benchmark: the issue's targets", ["target", ""],
                            [[k, "met" if ok else "missed"] for k, ok in targets.items()]))  # fmt: skip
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
    if name == "benchmark":
        data.tables += benchmark_tables(target)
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
    from stickslip.report.deviations import DEVIATIONS, measured
    from stickslip.report.summary import summary_markdown

    folder = Path(folder)
    steps = record.get("steps") or {}
    experiments = [_safe_experiment(folder, n, steps.get(n)) for n in names]
    try:
        closed = markdown_tables(summary_markdown(folder), "Closed-loop scenarios: neural PID against fixed PID")
    except (ParameterError, OSError, ValueError):
        closed = []
    bench = next((e for e in experiments if e.name == "benchmark" and e.status == "complete"), None)
    benchmark = benchmark_tables(folder / "benchmark") if bench else []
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
