"""Sweeps: one experiment over a grid of robot parameters and options, random populations and seeds.

    result = stickslip.sweep("translate", grid={"mu": "0.2:0.5:4", "k": [1e4, 1e5]}, seeds=3, out="sw")
    result.dataset          # xarray: one variable per metric over (mu, k, seed), NaN where a case failed
    result.to_pandas()      # one row per case

Every combination of the grid axes (× the population members of ``sample``) × seed is one *case*: the
experiment's ``measure`` (its scalar results, no files) on that robot with those options. Everything is
checked before any case runs. With ``out``, each finished case is written whole as ``out/cases/<id>.json``
(its metrics, or its error, with provenance: parameters, options, host, process, wall time, warnings) as soon
as it completes; ``resume=True`` keeps those and computes only the missing and the failed ones; the collected
dataset ``out/sweep.nc`` and figures are written at the end, and the folder's manifest ``run.json`` says
``complete`` last (:mod:`stickslip.runs.store`). A case that raises is recorded with its error and the sweep
goes on. Cases run on local processes by default (:mod:`stickslip.runs.executors`), on any
``concurrent.futures.Executor``, or on a Dask cluster (a ``dask.distributed.Client``); all give the same
numbers bit for bit.
"""

from __future__ import annotations

import contextlib
import dataclasses
import json
import sys
import traceback
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import xarray as xr

from stickslip.common.atomic import decode_float, remove_temporaries, write_json, write_netcdf
from stickslip.common.validation import ParameterError
from stickslip.robot.params import RobotParams
from stickslip.runs import executors
from stickslip.runs.dispatch import Progress, cases_word, run_cases
from stickslip.runs.experiment import get
from stickslip.runs.grid import (
    Distribution,
)
from stickslip.runs.store import (
    MANIFEST,
    FolderLock,
    RunRecord,
    check_folder,
    config_difference,
    read_manifest,
)
from stickslip.runs.sweep_plan import CASES, DATASET, KIND, Case, SweepPlan, plan_sweep

__all__ = ["CASES", "DATASET", "Case", "SweepPlan", "SweepResult", "load_sweep", "plan_sweep", "run_plan", "sweep"]


@dataclass
class SweepResult:
    """A finished (or, without ``out``, in-memory) sweep.

    Attributes:
        dataset: one variable per metric over the sweep's dimensions (NaN where a case failed), plus per case
            ``status`` ("complete"/"failed"), ``error`` (its last line) and ``case_id`` (each case's wall time is
            in its record, not here: two identical sweeps write identical files).
        records: case id -> the full record (as in ``out/cases/<id>.json``).
        path: the output folder, or None.
        computed: how many cases this call computed (the others were kept from an earlier, resumed run).
    """

    dataset: xr.Dataset
    records: dict[str, dict[str, Any]] = field(repr=False)
    path: Path | None = None
    computed: int = 0

    @property
    def failed(self) -> list[dict[str, Any]]:
        """Records of the cases that failed."""
        return [r for r in self.records.values() if r["status"] != "complete"]

    def to_pandas(self) -> Any:
        """One row per case (the swept values and every metric) as a ``pandas.DataFrame``."""
        return self.dataset.to_dataframe().reset_index()


def _collect(plan: SweepPlan, records: dict[str, dict[str, Any]]) -> xr.Dataset:
    shape = plan.shape
    names: list[str] = []
    for case in plan.cases:
        for name in records[case.case_id].get("metrics", {}):
            if name not in names:
                names.append(name)
    data = {name: np.full(shape, np.nan) for name in names}
    status = np.full(shape, "", dtype=object)
    error = np.full(shape, "", dtype=object)
    ids = np.full(shape, "", dtype=object)
    n_warn = np.zeros(shape, dtype=np.int32)
    for case in plan.cases:
        rec = records[case.case_id]
        n_warn[case.index] = len(rec.get("warnings", []))
        for name, value in rec.get("metrics", {}).items():
            data[name][case.index] = decode_float(value)
        status[case.index] = rec["status"]
        err = (rec.get("error") or "").strip()
        error[case.index] = err.splitlines()[-1] if err else ""
        ids[case.index] = case.case_id
    dims = plan.dims
    from stickslip.plots.sweep import unit_of
    from stickslip.robot.params import param_unit

    variables: dict[str, Any] = {
        name: (dims, arr, {"long_name": name, **({"units": unit_of(name)} if unit_of(name) else {})})
        for name, arr in data.items()
    }
    variables["n_warnings"] = (dims, n_warn, {"long_name": "distinct warnings of the case (in its record)"})
    variables["status"] = (dims, status.astype(str), {"long_name": "case status (complete or failed)"})
    variables["error"] = (dims, error.astype(str), {"long_name": "last line of the case's error, if it failed"})
    variables["case_id"] = (dims, ids.astype(str), {"long_name": "case record cases/<case_id>.json"})
    coords: dict[str, Any] = {}
    for d in dims:
        values = plan.coords[d]
        numeric = all(isinstance(v, float | int) and not isinstance(v, bool) for v in values)
        unit = param_unit(d) or (_option_unit(plan.experiment, d) if numeric else "")
        coords[d] = (d, np.asarray(values, dtype=float if d not in ("seed", "sample") else np.int32) if numeric
                     else np.asarray(values, dtype=str), {"units": unit} if unit else {})  # fmt: skip
    for name, pop in plan.population.items():
        unit = param_unit(name)
        coords[name] = ("sample", np.asarray(pop, dtype=float),
                        {"long_name": f"sampled {name} ({plan.config['sample'][name]})",
                         **({"units": unit} if unit else {})})  # fmt: skip
    from stickslip.common.version import __version__

    attrs = {
        "experiment": plan.experiment,
        "sweep_config": json.dumps(plan.config, sort_keys=True),
        "stickslip_version": __version__,
        "n_cases": len(plan.cases),
        "n_failed": int(np.sum(status != "complete")),
    }
    return xr.Dataset(variables, coords=coords, attrs=attrs)


def _read_records(folder: Path, plan: SweepPlan) -> dict[str, dict[str, Any]]:
    """The complete case records of ``plan`` already in ``folder/cases`` (failed ones are run again)."""
    found: dict[str, dict[str, Any]] = {}
    wanted = {c.case_id for c in plan.cases}
    for path in sorted((folder / CASES).glob("*.json")):
        if path.stem not in wanted:
            continue
        try:
            rec = json.loads(path.read_text(encoding="utf-8"))
        except (OSError, ValueError) as err:
            problem = f"not readable JSON ({type(err).__name__})"
        else:
            problem = record_problem(rec, path.stem)
        if problem:
            print(f"stickslip: incomplete: {path}: {problem}; the case is computed again", file=sys.stderr,
                  flush=True)  # fmt: skip
        elif rec["status"] == "complete":
            found[path.stem] = rec
    return found


def _option_unit(experiment: str, name: str) -> str:
    """The unit of option ``name`` of ``experiment`` as its help gives it (``"voltage of motor e [V]"`` -> ``V``),
    or ''."""
    import re

    try:
        opt = get(experiment).options.get(name)
    except ParameterError:  # not a registered experiment
        return ""
    m = re.search(r"\[([^\]\s]+(?: [^\]\s]+)?)\]", opt.help) if opt is not None else None
    return m.group(1) if m else ""


def record_problem(rec: Any, case_id: str) -> str:
    """What is wrong with case record ``rec`` read from ``<case_id>.json`` ('' if nothing): a record that is not
    an object, names another case, has no known status, or a complete one whose metrics are not numbers."""
    if not isinstance(rec, dict):
        return f"a {type(rec).__name__}, not a case record (a JSON object)"
    if rec.get("case_id") != case_id:
        return f"case_id {rec.get('case_id')!r}, not {case_id!r}"
    if rec.get("status") not in ("complete", "failed"):
        return f"status {rec.get('status')!r}; allowed: 'complete' or 'failed'"
    if rec["status"] == "complete":
        metrics = rec.get("metrics")
        if not isinstance(metrics, dict):
            return "no metrics"
        for name, value in metrics.items():
            try:
                decode_float(value)
            except (TypeError, ValueError):
                return f"metric {name} = {value!r} is not a number"
    return ""


def _prepare_folder(out: Path, plan: SweepPlan, resume: bool, force: bool) -> None:
    """Refuse to mix this sweep with another run in ``out``; clear it for ``force``."""
    try:
        manifest = read_manifest(out)
    except Exception as err:
        if not force:
            raise ParameterError(f"--out {out}: {err}; use --force to replace it, or another folder") from None
        manifest = None
    if (out / CASES).exists() and not (out / CASES).is_dir():
        raise ParameterError(f"--out {out}: {out / CASES} is a file, where the sweep keeps its case records; "
                             "allowed: a folder without it, or remove it")  # fmt: skip
    case_files = list((out / CASES).glob("*.json")) if (out / CASES).is_dir() else []
    if force:
        for path in [*case_files, out / DATASET, *out.glob("sweep_*.png"), out / MANIFEST]:
            with contextlib.suppress(OSError):
                path.unlink()
        remove_temporaries(out)
        remove_temporaries(out / CASES)
        return
    if manifest is None:
        others = [p.parent.name for p in out.glob(f"*/{MANIFEST}")]
        if others or case_files:
            what = f"results of other runs ({', '.join(others[:3])})" if others else "case files of a sweep"
            raise ParameterError(f"--out {out} holds {what}; use --resume, --force, or another folder")
        return
    if manifest.get("experiment") != KIND:
        raise ParameterError(
            f"--out {out} holds a {manifest.get('experiment')} run, not a sweep; use --force to replace it, "
            "or another folder"
        )
    if not resume:
        raise ParameterError(
            f"--out {out} holds a sweep ({manifest.get('status')}); use --resume to keep its finished cases "
            "and compute the rest, --force to replace it, or another folder"
        )
    diff = config_difference(manifest.get("config", {}), plan.config)
    if diff is not None:
        raise ParameterError(
            f"--resume: {out} holds a different sweep ({diff}); use --force to replace it, or another folder"
        )


def _case_record(plan: SweepPlan, case: Case, record: dict[str, Any]) -> dict[str, Any]:
    return {
        "case_id": case.case_id,
        "experiment": plan.experiment,
        "values": case.values,
        "index": list(case.index),
        "params": dataclasses.asdict(case.params),
        "options": case.options,
        **record,
    }


def sweep(
    experiment: str,
    grid: Mapping[str, Any] | None = None,
    *,
    seeds: int | str | Sequence[int] | None = None,
    sample: Mapping[str, str | Distribution] | None = None,
    n: int | None = None,
    sample_seed: int = 0,
    params: RobotParams | None = None,
    options: Mapping[str, Any] | None = None,
    quick: bool = False,
    executor: Any = None,
    workers: int | None = None,
    out: str | Path | None = None,
    resume: bool = False,
    force: bool = False,
    figures: bool = True,
    show_progress: bool = True,
    command: Sequence[str] | None = None,
) -> SweepResult:
    """Run ``experiment`` over every case of a grid × population × seeds; see the module docstring.

    Args are those of :func:`plan_sweep`, and:
        executor: None (local processes, ``workers`` of them; one worker runs in this process), any
            ``concurrent.futures.Executor``, or a ``dask.distributed.Client``.
        workers: local worker processes (default: every core); refused together with ``executor``.
        out: folder for the case records, ``sweep.nc``, figures and the manifest (None: nothing is written).
        resume: keep the finished cases of an interrupted (or partly failed) sweep of the same config in
            ``out`` and compute only the others.
        force: replace whatever ``out`` holds.
        figures: write the default figure (:func:`stickslip.plots.sweep.sweep_figures`) into ``out``.
        show_progress: the case count with ETA on standard error.

    A Ctrl-C stops the workers at once; the finished cases are kept (``resume`` continues).
    """
    plan = plan_sweep(experiment, grid, seeds=seeds, sample=sample, n=n, sample_seed=sample_seed, params=params,
                      options=options, quick=quick)  # fmt: skip
    return run_plan(plan, executor=executor, workers=workers, out=out, resume=resume, force=force,
                    figures=figures, show_progress=show_progress, command=command)  # fmt: skip


def run_plan(
    plan: SweepPlan,
    *,
    executor: Any = None,
    workers: int | None = None,
    out: str | Path | None = None,
    resume: bool = False,
    force: bool = False,
    figures: bool = True,
    show_progress: bool = True,
    command: Sequence[str] | None = None,
    manifest: Mapping[str, Any] | None = None,
) -> SweepResult:
    """Run a sweep already checked by :func:`plan_sweep` (the arguments are those of :func:`sweep`; ``manifest``
    holds extra entries for the manifest, e.g. the study file the sweep came from)."""
    if executor is not None and workers is not None:
        raise ParameterError(f"workers = {workers!r} with an executor: the executor decides; give one of them")
    if resume and force:
        raise ParameterError("--force and --resume: give one (replace the sweep, or keep its finished cases)")
    if out is None and (resume or force):
        raise ParameterError("resume/force need an output folder (out=, --out)")
    executors.refuse_nested(executor, workers)
    n_workers = executors.worker_count(workers) if executor is None else 1
    if executor is not None:
        executors.as_executor(executor)  # refuse a wrong type before any work
    folder = Path(out) if out is not None else None
    records: dict[str, dict[str, Any]] = {}
    if folder is None:
        return _run_in_memory(plan, executor, n_workers, show_progress)
    check_folder(folder)
    with FolderLock(folder):
        _prepare_folder(folder, plan, resume, force)
        records.update(_read_records(folder, plan) if resume else {})
        todo = [c for c in plan.cases if c.case_id not in records]
        n_workers = max(1, min(n_workers, len(todo)))
        record = RunRecord(folder, KIND, plan.config, list(command or ["stickslip.sweep", plan.experiment]))
        record.data["seed"] = None
        record.data.update(manifest or {})
        (folder / CASES).mkdir(exist_ok=True)
        record.start()
        warned: dict[str, int] = {}
        try:
            ds = _run_into(folder, plan, todo, records, executor, n_workers, show_progress, figures, record,
                           warned)  # fmt: skip
        except KeyboardInterrupt:
            with contextlib.suppress(OSError):
                record.fail("interrupted (KeyboardInterrupt)", [], list(warned))
            raise
        except BaseException:
            with contextlib.suppress(OSError):  # e.g. a full disk: the folder says failed, --resume continues
                record.fail(traceback.format_exc(), [], list(warned))
            raise
    return SweepResult(ds, records, folder, computed=len(todo))


def _run_into(
    folder: Path,
    plan: SweepPlan,
    todo: list[Case],
    records: dict[str, dict[str, Any]],
    executor: Any,
    n_workers: int,
    show_progress: bool,
    figures: bool,
    record: RunRecord,
    warned: dict[str, int],
) -> xr.Dataset:
    """Run ``todo`` into ``folder``: a case file as each finishes, then the dataset, figures and manifest."""
    bar = Progress(f"[sweep {plan.experiment}]", len(plan.cases), len(records), show_progress)
    if show_progress:
        kept_note = f", {len(records)} kept from the earlier run" if records else ""
        print(f"[sweep {plan.experiment}] {len(todo)} of {len(plan.cases)} {cases_word(len(plan.cases))} to run "
              f"on {_where(executor, n_workers)}{kept_note}", file=sys.stderr, flush=True)  # fmt: skip

    def on_done(case: Case, rec: dict[str, Any]) -> None:
        full = _case_record(plan, case, rec)
        write_json(folder / CASES / f"{case.case_id}.json", full)
        records[case.case_id] = full
        for text in rec.get("warnings", []):
            if text not in warned and show_progress:
                bar.clear()
                print(f"stickslip: warning: {text.partition(': ')[2] or text} (first at {case.label()}; cases "
                      f"with it are counted in run.json)", file=sys.stderr, flush=True)  # fmt: skip
            warned[text] = warned.get(text, 0) + 1
        bar.update(rec["status"] != "complete")

    try:
        run_cases(plan, todo, executor, n_workers, on_done)
    finally:
        bar.close()
    ds = _collect(plan, records)
    files = [folder / CASES / f"{c.case_id}.json" for c in plan.cases]
    files.append(write_netcdf(ds, folder / DATASET))
    if figures:
        from stickslip.common.atomic import save_figure
        from stickslip.plots.sweep import sweep_figures

        for name, fig in sweep_figures(ds, _default_metrics(plan.experiment, ds)):
            files.append(save_figure(fig, folder / f"sweep_{name}.png"))
    record.data["cases"] = {"total": len(plan.cases), "failed": int(ds.attrs["n_failed"]), "computed": len(todo)}
    record.data["warning_cases"] = dict(warned)
    record.complete(files, [f"{text} ({n} {cases_word(n)})" for text, n in warned.items()])
    return ds


def _run_in_memory(plan: SweepPlan, executor: Any, workers: int, show: bool) -> SweepResult:
    records: dict[str, dict[str, Any]] = {}
    bar = Progress(f"[sweep {plan.experiment}]", len(plan.cases), 0, show)

    def on_done(case: Case, rec: dict[str, Any]) -> None:
        records[case.case_id] = _case_record(plan, case, rec)
        bar.update(rec["status"] != "complete")

    try:
        run_cases(plan, list(plan.cases), executor, workers, on_done)
    finally:
        bar.close()
    return SweepResult(_collect(plan, records), records, None, computed=len(plan.cases))


def _where(executor: Any, workers: int) -> str:
    if executor is None:
        return "this process" if workers == 1 else f"{workers} local worker processes"
    if isinstance(executor, executors.SharedPool):
        return f"{executor.workers} local worker processes"
    address = getattr(getattr(executor, "scheduler", None), "address", None)
    return f"the Dask scheduler at {address}" if address else type(executor).__name__


def _default_metrics(experiment: str, ds: xr.Dataset) -> list[str]:
    """The metrics a sweep's figures show: the experiment's ``sweep_metrics``, else the steady rates."""
    names = get(experiment).sweep_metrics or ("speed", "yaw_rate")
    return [name for name in names if name in ds]


def load_sweep(folder: str | Path) -> xr.Dataset:
    """The collected dataset of a complete sweep folder (opened and loaded into memory)."""
    path = Path(folder) / DATASET
    if not path.is_file():
        raise ParameterError(f"{folder}: no {DATASET} (a sweep that has not finished; --resume completes it)")
    try:
        with xr.open_dataset(path, engine="scipy") as ds:
            ds = ds.load()
    except (OSError, ValueError, TypeError, KeyError) as err:
        raise ParameterError(f"incomplete: {path}: not a readable sweep dataset ({type(err).__name__})") from None
    missing = [v for v in ("status", "error", "case_id") if v not in ds.variables]
    if missing or "experiment" not in ds.attrs:
        what = ", ".join(missing + (["the experiment attribute"] if "experiment" not in ds.attrs else []))
        raise ParameterError(f"incomplete: {path}: no {what} (not written by a sweep, or damaged)")
    return ds
