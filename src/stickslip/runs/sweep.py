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

import concurrent.futures as cf
import contextlib
import dataclasses
import hashlib
import json
import math
import sys
import time
import traceback
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import xarray as xr

from stickslip.common.atomic import remove_temporaries, write_json, write_netcdf
from stickslip.common.budget import format_seconds
from stickslip.common.validation import ParameterError, short
from stickslip.robot.params import RobotParams
from stickslip.runs import executors
from stickslip.runs.experiment import Measure, get, load_catalogues
from stickslip.runs.grid import (
    MAX_CASES,
    MAX_SEED,
    Distribution,
    draw_population,
    parse_axis,
    parse_distribution,
    parse_seeds,
)
from stickslip.runs.store import (
    MANIFEST,
    FolderLock,
    RunRecord,
    check_folder,
    config_difference,
    read_manifest,
)

__all__ = ["Case", "SweepPlan", "SweepResult", "load_sweep", "plan_sweep", "run_plan", "sweep"]

CASES = "cases"
"""Sub-folder of a sweep's output with one JSON record per finished case."""
DATASET = "sweep.nc"
"""The collected dataset in a sweep's output folder."""
KIND = "sweep"
"""The ``experiment`` field of a sweep folder's manifest."""


@dataclass(frozen=True)
class Case:
    """One run of a sweep: its position ``index`` in the dataset, the robot, the options, and its id.

    ``values`` maps each swept name (grid axes, sampled parameters, ``seed``) to this case's value.
    """

    index: tuple[int, ...]
    values: dict[str, Any]
    params: RobotParams
    options: dict[str, Any]
    case_id: str

    def label(self) -> str:
        """The swept values, e.g. ``mu=0.2 k=1e+04 seed=1``."""
        return _label(self.values)


def _label(values: Mapping[str, Any]) -> str:
    return " ".join(f"{k}={short(v) if isinstance(v, float) else v}" for k, v in values.items())


@dataclass(frozen=True)
class SweepPlan:
    """A checked sweep: the experiment, its dimensions and coordinates, the cases, and the config.

    ``config`` (JSON) is what makes two sweeps the same sweep (``resume`` compares it).
    """

    experiment: str
    dims: tuple[str, ...]
    coords: dict[str, Any]
    cases: tuple[Case, ...]
    config: dict[str, Any]
    population: dict[str, list[float]] = field(default_factory=dict)
    measure: Measure | None = None
    """The experiment's measure, handed to the workers (it pickles: no worker looks a name up)."""

    @property
    def shape(self) -> tuple[int, ...]:
        """Length of every dimension."""
        return tuple(len(self.coords[d]) for d in self.dims)


@dataclass
class SweepResult:
    """A finished (or, without ``out``, in-memory) sweep.

    Attributes:
        dataset: one variable per metric over the sweep's dimensions (NaN where a case failed), plus per case
            ``status`` ("complete"/"failed"), ``error`` (its last line), ``case_id`` and ``elapsed`` [s].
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


def _case_id(experiment: str, params: RobotParams, options: dict[str, Any]) -> str:
    blob = json.dumps({"experiment": experiment, "params": dataclasses.asdict(params), "options": options},
                      sort_keys=True, default=str)  # fmt: skip
    return hashlib.sha256(blob.encode()).hexdigest()[:16]


def _json_value(v: Any) -> Any:
    return float(v) if isinstance(v, np.floating) else int(v) if isinstance(v, np.integer) else v


def plan_sweep(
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
) -> SweepPlan:
    """Check a sweep and list its cases (no work); every problem raises :class:`ParameterError` (one line).

    Args:
        experiment: a registered experiment that can be swept (it has a ``measure``).
        grid: name -> values (a spec string such as ``"0.1:0.5:9"``, ``"1e3:1e5:5:log"``, ``"1,2,3"``, a
            number, or a list): each name a RobotParams field or an option of the experiment.
        seeds: a count (0 … N−1) or a list of seeds of the experiment's ``seed`` option (None: the option's
            value, one seed). Refused for an experiment without a seed.
        sample: name -> distribution (``"uniform:0.15:0.45"``, ``"loguniform:a:b"``, ``"normal:mean:sd"``),
            drawn ``n`` times from PCG64 seeded ``sample_seed`` (one population, crossed with the grid).
        params: the robot every case starts from (Table 1 by default).
        options: the experiment's options shared by every case (as for ``stickslip run --opt``).
        quick: the options' ``--quick`` values for the options not given.
    """
    exp = get(experiment)
    if exp.measure is None:
        can = ", ".join(name for name, e in load_catalogues().items() if e.measure is not None)
        raise ParameterError(f"experiment {experiment} cannot be swept (it writes files, not one case's metrics); "
                             f"allowed: {can}")  # fmt: skip
    if quick and not exp.quick_in_options:
        raise ParameterError(f"--quick: experiment {experiment} has no quick options to sweep with")
    base = params if params is not None else RobotParams()
    given = {str(k): v for k, v in (options or {}).items()}
    grid = dict(grid or {})
    sample = dict(sample or {})
    fields = RobotParams.field_names()
    base_options = exp.parse_options(given, quick=quick)
    fixed = exp.fixed_params(base_options)
    seeded = "seed" in exp.options

    def kind_of(name: str, flag: str) -> str:
        if name == "seed":
            raise ParameterError(f"{flag} seed: seeds are given with --seeds (seeds= in the API), not {flag}")
        if name in fields:
            if name in fixed:
                raise ParameterError(f"{flag} {name}: experiment {experiment} {fixed[name]}; it cannot sweep it")
            return "param"
        if name in exp.options:
            if name in given:
                raise ParameterError(f"{flag} {name} and --opt {name}: give it once (the sweep sets it)")
            return "option"
        raise ParameterError(
            f"{flag} {name}: neither a RobotParams field nor an option of {experiment}; valid names: "
            f"{', '.join(fields)}; options: {', '.join(n for n in exp.options if n != 'seed') or '(none)'}"
        )

    axes: dict[str, list[Any]] = {}
    kinds: dict[str, str] = {}
    for name, spec in grid.items():
        kinds[name] = kind_of(name, "--grid")
        opt = exp.options.get(name) if kinds[name] == "option" else None
        if opt is not None and opt.choices and isinstance(spec, str) and ":" not in spec:
            values = [p.strip() for p in spec.split(",")]  # names, as written (not read as numbers)
        else:
            values = parse_axis(name, spec)
        if opt is not None and isinstance(opt.default, int):  # 2.0 from "2" or "1:4:4" is the integer 2
            values = [int(v) if isinstance(v, float) and v.is_integer() else v for v in values]
        if kinds[name] == "param":
            bad = [v for v in values if not isinstance(v, float)]
            if bad:
                raise ParameterError(f"--grid {name}={bad[0]!r}: not a number")
        else:
            try:
                values = [exp.options[name].parse(name, v) for v in values]
            except ParameterError as err:
                raise ParameterError(f"--grid {name}: {err}") from None
        if len({json.dumps(_json_value(v)) for v in values}) != len(values):
            raise ParameterError(f"--grid {name}: a value occurs twice; allowed: each value once")
        axes[name] = [_json_value(v) for v in values]
    dists: dict[str, Distribution] = {}
    for name, spec in sample.items():
        if name in axes:
            raise ParameterError(f"--sample {name} and --grid {name}: give it once")
        kinds[name] = kind_of(name, "--sample")
        if kinds[name] == "option" and (exp.options[name].choices or isinstance(exp.options[name].default, int)):
            raise ParameterError(f"--sample {name}: option {name} is not a real number; allowed: --grid {name}")
        dists[name] = parse_distribution(name, spec)
    if dists and n is None:
        raise ParameterError("--sample needs --n, the size of the population (n= in the API)")
    if n is not None:
        if not dists:
            raise ParameterError(f"--n {n}: without --sample there is no population to draw")
        if isinstance(n, bool) or not isinstance(n, int) or not 1 <= n <= MAX_CASES:
            raise ParameterError(f"--n {n!r}; allowed: a whole number 1 ... {MAX_CASES}")
    if isinstance(sample_seed, bool) or not isinstance(sample_seed, int) or not 0 <= sample_seed <= MAX_SEED:
        raise ParameterError(f"--sample-seed {sample_seed!r}; allowed: a whole number 0 ... {MAX_SEED}")
    if sample_seed != 0 and not dists:
        raise ParameterError(f"--sample-seed {sample_seed}: without --sample there is no population to draw")
    if seeds is not None and not seeded:
        raise ParameterError(f"--seeds: experiment {experiment} has no seed (it is deterministic); drop --seeds")
    if seeds is not None and "seed" in given:
        raise ParameterError("--seeds and --opt seed: give the seeds once")
    seed_list = parse_seeds(seeds) if seeds is not None else None

    dims: list[str] = list(axes)
    coords: dict[str, Any] = dict(axes)
    population = draw_population(dists, n, sample_seed) if dists else {}
    if dists:
        dims.append("sample")
        coords["sample"] = list(range(n or 0))
    if seeded:
        dims.append("seed")
        coords["seed"] = seed_list if seed_list is not None else [int(base_options["seed"])]
        if not all(0 <= sd <= MAX_SEED for sd in coords["seed"]):
            raise ParameterError(f"option seed = {coords['seed'][0]}; allowed: 0 ... {MAX_SEED} in a sweep")
    total = math.prod(len(coords[d]) for d in dims)
    if total > MAX_CASES:
        raise ParameterError(f"the sweep has {total} cases; allowed: at most {MAX_CASES}")

    cases: list[Case] = []
    deep_done: list[dict[str, Any]] = []
    for index in np.ndindex(*[len(coords[d]) for d in dims]):
        values: dict[str, Any] = {}
        p_changes: dict[str, float] = {}
        o_changes: dict[str, Any] = {}
        for d, i in zip(dims, index, strict=True):
            if d == "sample":
                for name in dists:
                    values[name] = population[name][i]
                    (p_changes if kinds[name] == "param" else o_changes)[name] = population[name][i]
            elif d == "seed":
                values["seed"] = coords["seed"][i]
                o_changes["seed"] = coords["seed"][i]
            else:
                values[d] = coords[d][i]
                (p_changes if kinds[d] == "param" else o_changes)[d] = coords[d][i]
        try:
            p = base.replace(**p_changes)
            opts = exp.parse_options({**given, **o_changes}, quick=quick)
            deep = opts not in deep_done  # the experiment's own checks once per distinct set of options
            exp.check(p, opts, quick=quick, overridden=tuple(p_changes), deep=deep)
            if deep:
                deep_done.append(opts)
        except ParameterError as err:
            raise ParameterError(f"sweep case {_label(values)}: {err}") from None
        cases.append(Case(tuple(int(i) for i in index), values, p, opts,
                          _case_id(experiment, p, opts)))  # fmt: skip
    from stickslip.common.version import __version__

    shared = {k: v for k, v in base_options.items() if k not in axes and k not in dists and k != "seed"}
    config = {
        "kind": KIND,
        "experiment": experiment,
        "version": __version__,
        "params": dataclasses.asdict(base),
        "options": shared,
        "grid": axes,
        "sample": {k: d.text() for k, d in dists.items()},
        "n": n,
        "sample_seed": sample_seed if dists else None,
        "seeds": coords.get("seed"),
    }
    config = json.loads(json.dumps(config, default=_json_value))
    return SweepPlan(experiment, tuple(dims), coords, tuple(cases), config, population, exp.measure)


# -- running ----------------------------------------------------------------------------------------------------


class _Progress:
    """Cases done out of the total, with failures and an ETA: a bar on a terminal, else a line every 10 s."""

    def __init__(self, label: str, total: int, done: int, enabled: bool) -> None:
        self.label, self.total = label, total
        self.done, self.failed = done, 0
        self.t_first: float | None = None  # the first case finished now: workers' start-up is not in the ETA
        self.first_done = done
        self._last = 0.0
        try:
            self.tty = sys.stderr.isatty()
        except (AttributeError, ValueError):
            self.tty = False
        self.enabled = enabled

    def update(self, failed: bool) -> None:
        if self.t_first is None:
            self.t_first = time.monotonic()
            self.first_done = self.done + 1
        self.done += 1
        self.failed += int(failed)
        now = time.monotonic()
        if self.enabled and (now - self._last >= (0.2 if self.tty else 10.0) or self.done == self.total):
            self._last = now
            self.draw(now)

    def text(self, now: float) -> str:
        left = self.total - self.done
        since = self.done - self.first_done
        if self.t_first is not None and since > 0:
            eta = (now - self.t_first) / since * left
        else:
            eta = 0.0 if left == 0 else float("nan")
        fail = f", {self.failed} failed" if self.failed else ""
        eta_text = format_seconds(eta) if eta == eta else "?"
        return f"{self.label} {self.done}/{self.total} {_cases(self.total)}{fail}, ETA {eta_text}"

    def draw(self, now: float) -> None:
        with contextlib.suppress(OSError, ValueError):
            if self.tty:
                width = 24
                filled = int(round(self.done / max(self.total, 1) * width))
                sys.stderr.write(f"\r[{'#' * filled}{'.' * (width - filled)}] {self.text(now)}   ")
            else:
                sys.stderr.write(self.text(now) + "\n")
            sys.stderr.flush()

    def clear(self) -> None:
        if self.enabled and self.tty:
            with contextlib.suppress(OSError, ValueError):
                sys.stderr.write("\r" + " " * 100 + "\r")

    def close(self) -> None:
        if self.enabled and self.tty:
            with contextlib.suppress(OSError, ValueError):
                sys.stderr.write("\n")
                sys.stderr.flush()


def _submit(executor: cf.Executor, plan: SweepPlan, case: Case) -> cf.Future:
    return executor.submit(executors.execute_case, plan.measure, dataclasses.asdict(case.params), case.options)


def _run_cases(
    plan: SweepPlan,
    todo: list[Case],
    executor: Any,
    workers: int,
    on_done: Callable[[Case, dict[str, Any]], None],
) -> None:
    """Run ``todo`` and hand each record to ``on_done`` as it finishes (in completion order).

    Serial in this process for one local worker and no executor. A local pool that breaks (a worker killed
    by the system) is restarted; the cases that were running then run again one at a time, and one that
    breaks the pool on its own is recorded as failed.
    """
    if executor is None and workers == 1:
        for case in todo:
            on_done(case, executors.execute_case(plan.measure, dataclasses.asdict(case.params), case.options))
        return
    own = executor is None
    ex, window = (executors.local_pool(workers), 2 * workers) if own else executors.as_executor(executor)
    queue = list(reversed(todo))
    suspects: list[Case] = []  # were running when a local pool broke: rerun alone
    running: dict[cf.Future, Case] = {}
    restarts = 0  # pool restarts in a row with no case finished in between
    progressed = False

    pool_broke = False  # our pool refused a submission: it broke; restart it once its futures have reported

    def submit(case: Case) -> None:
        nonlocal pool_broke
        try:
            running[_submit(ex, plan, case)] = case
        except (cf.process.BrokenProcessPool, RuntimeError) as err:
            if own:  # the case never ran: it goes back in the queue
                queue.append(case)
                pool_broke = True
            else:  # a caller's executor that broke or was shut down
                on_done(case, _lost(f"the executor cannot run it ({type(err).__name__}: {err})"))

    try:
        while queue or suspects or running:
            if suspects and not running and not pool_broke:
                submit(suspects.pop())
            while not pool_broke and not suspects and queue and len(running) < window:
                submit(queue.pop())
            done, _ = cf.wait(list(running), timeout=0.5, return_when=cf.FIRST_COMPLETED)
            broken: list[Case] = []
            for fut in done:
                case = running.pop(fut)
                try:
                    record = fut.result()
                except cf.process.BrokenProcessPool:
                    broken.append(case)
                    continue
                except Exception as err:  # e.g. Dask's KilledWorker: this case is lost, the sweep goes on
                    record = _lost(f"{type(err).__name__}: {err}")
                progressed = True
                on_done(case, record)
            if broken and not own:  # a caller's pool: it cannot be restarted here
                for case in broken:
                    on_done(case, _lost("the executor's worker process died (BrokenProcessPool)"))
            elif own and (broken or (pool_broke and not running)):
                restarts = 0 if progressed else restarts + 1
                progressed = False
                if restarts >= 3:  # the workers die before finishing anything: not one bad case
                    raise RuntimeError(
                        "the local worker processes died 3 times in a row before finishing any case; if a "
                        "script calls stickslip.sweep, it needs  if __name__ == '__main__':  around the call"
                    )
                alone = len(broken) == 1 and not running and not suspects and not pool_broke
                for fut, case in list(running.items()):  # a broken pool fails every pending future
                    broken.append(case)
                    running.pop(fut)
                if alone:
                    on_done(broken[0], _lost("the worker process died running this case (BrokenProcessPool)"))
                else:
                    suspects.extend(broken)
                executors.stop_executor(ex, kill=True)
                ex = executors.local_pool(workers)
                pool_broke = False
    except BaseException:
        executors.stop_executor(ex, kill=True) if own else _cancel(running)
        raise
    if own:
        executors.stop_executor(ex, kill=False)


def _lost(why: str) -> dict[str, Any]:
    """The record of a case whose run was lost (not an error of the case itself)."""
    return {"status": "failed", "metrics": {}, "warnings": [], "elapsed": float("nan"), "error": why}


def _cancel(running: dict[cf.Future, Case]) -> None:
    for fut in running:
        fut.cancel()


# -- collecting -------------------------------------------------------------------------------------------------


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
    elapsed = np.full(shape, np.nan)
    n_warn = np.zeros(shape, dtype=np.int32)
    for case in plan.cases:
        rec = records[case.case_id]
        n_warn[case.index] = len(rec.get("warnings", []))
        for name, value in rec.get("metrics", {}).items():
            data[name][case.index] = executors.decode_metric(value)
        status[case.index] = rec["status"]
        err = (rec.get("error") or "").strip()
        error[case.index] = err.splitlines()[-1] if err else ""
        ids[case.index] = case.case_id
        elapsed[case.index] = executors.decode_metric(rec.get("elapsed"))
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
    variables["elapsed"] = (dims, elapsed, {"units": "s", "long_name": "wall time of the case"})
    coords: dict[str, Any] = {}
    for d in dims:
        values = plan.coords[d]
        numeric = all(isinstance(v, float | int) and not isinstance(v, bool) for v in values)
        unit = param_unit(d)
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
        try:
            rec = json.loads(path.read_text(encoding="utf-8"))
        except (OSError, ValueError):
            continue  # cannot happen for files written atomically; such a case is simply run again
        if path.stem in wanted and rec.get("case_id") == path.stem and rec.get("status") == "complete":
            found[path.stem] = rec
    return found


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
    bar = _Progress(f"[sweep {plan.experiment}]", len(plan.cases), len(records), show_progress)
    if show_progress:
        kept_note = f", {len(records)} kept from the earlier run" if records else ""
        print(f"[sweep {plan.experiment}] {len(todo)} of {len(plan.cases)} {_cases(len(plan.cases))} to run on "
              f"{_where(executor, n_workers)}{kept_note}", file=sys.stderr, flush=True)  # fmt: skip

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
        _run_cases(plan, todo, executor, n_workers, on_done)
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
    record.complete(files, [f"{text} ({n} {_cases(n)})" for text, n in warned.items()])
    return ds


def _cases(n: int) -> str:
    return "case" if n == 1 else "cases"


def _run_in_memory(plan: SweepPlan, executor: Any, workers: int, show: bool) -> SweepResult:
    records: dict[str, dict[str, Any]] = {}
    bar = _Progress(f"[sweep {plan.experiment}]", len(plan.cases), 0, show)

    def on_done(case: Case, rec: dict[str, Any]) -> None:
        records[case.case_id] = _case_record(plan, case, rec)
        bar.update(rec["status"] != "complete")

    try:
        _run_cases(plan, list(plan.cases), executor, workers, on_done)
    finally:
        bar.close()
    return SweepResult(_collect(plan, records), records, None, computed=len(plan.cases))


def _where(executor: Any, workers: int) -> str:
    if executor is None:
        return "this process" if workers == 1 else f"{workers} local worker processes"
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
    with xr.open_dataset(path, engine="scipy") as ds:
        return ds.load()
