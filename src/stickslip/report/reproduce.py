"""``stickslip reproduce --out DIR``: every experiment, through the run store, and one self-contained report.

Runs every experiment of ``stickslip run all`` and the fair benchmark, each as ``stickslip run NAME --out
DIR/NAME`` (the same code path, manifests ``run.json``, ``--resume``/``--force``), several at a time on a pool
of local processes (:func:`stickslip.runs.executors.local_pool`), longest first; the benchmark gets the
workers of its own sweeps. Then it writes ``DIR/report.html`` (:mod:`stickslip.report.data` collects,
:mod:`stickslip.report.html` renders), ``DIR/reproduce.json`` (what ran, how long, the machine) and each
experiment's printed output as ``DIR/logs/NAME.txt``.

``--quick`` runs every experiment in its ``--quick`` form, the benchmark's too (``stickslip run benchmark
--quick``: 4 robots × 1 seed with short tuning): the same code paths, fewer and shorter cases; the report says
so at the top.

Exit codes: 0 all experiments complete; 1 some failed (the report lists them, with the error); 2 bad input
(before any work); 130 Ctrl-C (finished experiments kept; ``--resume`` runs only the others).
"""

from __future__ import annotations

import concurrent.futures as cf
import contextlib
import io
import json
import os
import platform
import resource
import shutil
import sys
import time
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

from stickslip.common import atomic
from stickslip.common.validation import ParameterError
from stickslip.runs.store import FolderLock, check_folder, config_difference, folder_state, now_iso

__all__ = ["RECORD", "Step", "StepResult", "plan", "reproduce"]

RECORD = "reproduce.json"
"""The reproduce run's own record in DIR: its settings, every step's outcome, the machine."""
REPORT = "report.html"
LOGS = "logs"

_FIRST = ("benchmark", "seed-study", "neural-design", "translate")
"""Started first: the longest runs (the rest follow in registry order)."""


@dataclass(frozen=True)
class Step:
    """One experiment of the reproduction: ``stickslip run name --out DIR/name [--quick] --opt k=v ...``."""

    name: str
    options: dict[str, str] = field(default_factory=dict)

    def argv(self, out: Path, quick: bool, resume: bool, force: bool) -> list[str]:
        """The ``stickslip`` arguments that run this step into ``out / name``."""
        args = ["run", self.name, "--out", str(out / self.name)]
        args += ["--quick"] if quick else []
        for k, v in self.options.items():
            args += ["--opt", f"{k}={v}"]
        args += ["--resume"] if resume else []
        args += ["--force"] if force else []
        return args


@dataclass(frozen=True)
class StepResult:
    """What one step did: ``status`` complete, kept (``--resume``), failed, refused or interrupted."""

    name: str
    status: str
    code: int
    elapsed: float
    started: str
    ended: str
    log: str = ""
    error: str = ""
    cpu_s: float = 0.0


def plan(quick: bool, workers: int, names: list[str] | None = None) -> list[Step]:
    """The steps, longest first: every experiment of ``run all`` and the benchmark (or just ``names``)."""
    from stickslip.runs.experiment import load_catalogues

    REGISTRY = load_catalogues()

    chosen = names if names is not None else [n for n, e in REGISTRY.items() if e.in_all] + ["benchmark"]
    order = [n for n in _FIRST if n in chosen] + [n for n in chosen if n not in _FIRST]
    steps = []
    for name in order:
        opts: dict[str, str] = {}
        if name == "benchmark":
            # quick: its few runs in its own worker (a pool of its own would compute the phase map twice more)
            opts = {"workers": "1" if quick else str(workers)}
        steps.append(Step(name, opts))
    return steps


def _settings(steps: list[Step], quick: bool) -> dict[str, Any]:
    from stickslip.common.version import __version__

    return {"quick": quick, "version": __version__,
            "steps": {s.name: {k: v for k, v in s.options.items() if k != "workers"} for s in steps}}  # fmt: skip


def run_step(step: Step, out: Path, quick: bool, resume: bool, force: bool) -> StepResult:
    """Run one step through the library's runner (:func:`stickslip.runs.runner.run_experiments`, the code
    behind ``stickslip run``) in this process, its output captured; never raises."""
    from stickslip.runs.runner import run_experiments

    started, t0, cpu0 = now_iso(), time.perf_counter(), _cpu_seconds()
    buf = io.StringIO()
    status, code, error = "failed", 1, ""
    try:
        with contextlib.redirect_stdout(buf), contextlib.redirect_stderr(buf):
            outcome = run_experiments([step.name], out / step.name, options=step.options, quick=quick,
                                      resume=resume, force=force,
                                      command=["stickslip", *step.argv(out, quick, resume, force)])  # fmt: skip
        code = outcome.code
        if outcome.interrupted:
            status = "interrupted"
        else:
            status = {"done": "complete", "kept": "kept"}.get(outcome.statuses.get(step.name, ""), "failed")
    except ParameterError as err:
        status, code, error = "refused", 2, str(err)
        buf.write(f"stickslip: error: {err}\n")
    except KeyboardInterrupt:
        status, code = "interrupted", 130
    except BaseException:  # a crash of one experiment is that step's failure
        import traceback

        error = traceback.format_exc()
    log = buf.getvalue()
    if status not in ("complete", "kept") and not error:
        lines = [ln for ln in log.splitlines() if "FAILED" in ln or "error:" in ln or "interrupted" in ln]
        error = lines[-1].strip() if lines else f"exit code {code}"
    return StepResult(
        step.name, status, code, time.perf_counter() - t0, started, now_iso(), log, error, _cpu_seconds() - cpu0
    )


def _machine(load_start: tuple[float, ...]) -> dict[str, Any]:
    try:
        cores = len(os.sched_getaffinity(0))
    except AttributeError:  # pragma: no cover - not Linux
        cores = os.cpu_count() or 1
    return {
        "host": platform.node(),
        "platform": platform.platform(),
        "python": platform.python_version(),
        "cores": cores,
        "load_start": [round(x, 2) for x in load_start],
        "load_end": [round(x, 2) for x in os.getloadavg()],
    }


def _cpu_seconds() -> float:
    """CPU time [s] of this process and its finished children (a step's delta: the experiment's own CPU)."""
    own = resource.getrusage(resource.RUSAGE_SELF)
    kids = resource.getrusage(resource.RUSAGE_CHILDREN)
    return own.ru_utime + own.ru_stime + kids.ru_utime + kids.ru_stime


def _refuse_foreign(out: Path, settings: dict[str, Any], steps: list[Step], resume: bool, force: bool) -> None:
    """Refuse (:class:`ParameterError`) to mix this run with another one's results in ``out``."""
    old = None
    with contextlib.suppress(OSError, ValueError):
        old = json.loads((out / RECORD).read_text(encoding="utf-8"))
    complete = [s.name for s in steps if folder_state(out / s.name).state == "complete"]
    if force:
        return
    if resume:
        if isinstance(old, dict) and "settings" in old:
            diff = config_difference(old["settings"], settings)
            if diff:
                raise ParameterError(f"--resume: {out} holds a reproduce run with other settings ({diff}); use "
                                     "--force to replace it, or another --out")  # fmt: skip
        return
    if complete or isinstance(old, dict):
        shown = ", ".join(complete[:4]) + (", ..." if len(complete) > 4 else "")
        raise ParameterError(f"--out {out} holds results of an earlier run ({shown or RECORD}); use --resume to "
                             "keep finished experiments and run the rest, --force to replace them, or another "
                             "folder")  # fmt: skip


def _already_complete(step: Step, out: Path, quick: bool) -> bool:
    """Whether ``out/step.name`` holds this step's complete run (same config as ``run`` would record; the
    benchmark's worker count, which does not change its results, left out)."""
    from stickslip.robot.params import RobotParams
    from stickslip.runs.experiment import get
    from stickslip.runs.runner import run_config

    st = folder_state(out / step.name)
    if st.state != "complete" or st.manifest is None:
        return False
    exp = get(step.name)
    new = run_config(
        step.name, RobotParams(), exp.identity(exp.parse_options(step.options, quick=quick)), quick, 0.0
    )
    old = json.loads(json.dumps(st.manifest.get("config") or {}))
    for cfg in (new, old):
        (cfg.get("options") or {}).pop("workers", None)
    return config_difference(old, new) is None


def _kept(step: Step, out: Path) -> StepResult:
    log = out / LOGS / f"{step.name}.txt"
    text = log.read_text(encoding="utf-8", errors="replace") if log.is_file() else ""
    return StepResult(step.name, "kept", 0, 0.0, now_iso(), now_iso(), text)


def _progress(done: int, total: int, res: StepResult, t0: float, running: list[str]) -> None:
    mins, secs = divmod(int(time.perf_counter() - t0), 60)
    busy = f"; running: {', '.join(running)}" if running else ""
    note = f" ({res.error})" if res.error and res.status not in ("complete", "kept") else ""
    print(f"[{done:>2}/{total}] {res.status:<11} {res.name} in {res.elapsed:.1f} s{note} "
          f"(elapsed {mins}:{secs:02d}{busy})", flush=True)  # fmt: skip


LOST_TRIES = 2
"""Runs of an experiment during which its worker process died, after which it is recorded as failed."""


def _run_all(steps: list[Step], out: Path, quick: bool, workers: int, resume: bool, force: bool,
             results: dict[str, StepResult]) -> bool:  # fmt: skip
    """Run the steps, filling ``results``; True if Ctrl-C stopped the run."""
    from stickslip.runs.executors import POOL_LOST, stop_executor

    t0 = time.perf_counter()
    total = len(steps)
    if resume:  # complete and the same: kept here, not sent to a worker
        for step in [s for s in steps if _already_complete(s, out, quick)]:
            results[step.name] = _kept(step, out)
            _progress(len(results), total, results[step.name], t0, [])
        steps = [s for s in steps if s.name not in results]
        if not steps:
            return False
    if workers == 1:
        for step in steps:
            print(f"[{len(results) + 1:>2}/{total}] running     {step.name} ...", flush=True)
            res = run_step(step, out, quick, resume, force)
            results[step.name] = res
            _save_log(out, res)
            _progress(len(results), total, res, t0, [])
            if res.status == "interrupted":
                return True
        return False
    nominal_map = _nominal_map()
    pool = _pool(workers, nominal_map)
    futures: dict[cf.Future, str] = {}
    by_name = {s.name: s for s in steps}
    tries: dict[str, int] = {}  # times an experiment was running when a worker died
    try:
        for step in steps:
            futures[pool.submit(run_step, step, out, quick, resume, force)] = step.name
        pending = set(futures)
        started_note = ", ".join(s.name for s in steps[:workers])
        print(f"        started: {started_note}", flush=True)
        order = [s.name for s in steps]

        def record(res: StepResult) -> None:
            results[res.name] = res
            _save_log(out, res)
            _progress(len(results), total, res, t0, [n for n in order if n not in results][:workers])

        while pending:
            was_running = {futures[f] for f in pending if f.running()}
            finished, pending = cf.wait(pending, timeout=0.5, return_when=cf.FIRST_COMPLETED)
            lost: list[str] = []
            for fut in finished:
                name = futures[fut]
                try:
                    res = fut.result()
                except POOL_LOST:  # a worker died (killed by the system, say): the pool is broken
                    lost.append(name)
                    continue
                except Exception as err:
                    res = StepResult(name, "failed", 1, 0.0, "", now_iso(), "", f"{type(err).__name__}: {err}")
                record(res)
                if res.status == "interrupted":
                    raise KeyboardInterrupt
            if lost:  # a broken pool fails every future it holds: a new pool runs them again
                cf.wait(pending, timeout=5.0)  # they fail at once (one that finished first keeps its result)
                for fut in [f for f in pending if f.done() and not f.cancelled() and f.exception() is None]:
                    pending.discard(fut)
                    record(fut.result())
                everything = set(lost) | {futures[f] for f in pending}
                charged = (was_running & everything) or set(lost)  # those that were running when it broke
                stop_executor(pool, kill=True)
                pool = _pool(workers, nominal_map)
                pending = set()
                for name in sorted(everything, key=order.index):
                    tries[name] = tries.get(name, 0) + (name in charged)
                    if tries[name] > LOST_TRIES:  # it takes its worker down: not a stray kill
                        record(StepResult(name, "failed", 1, 0.0, "", now_iso(), "", f"its worker process died "
                                          f"{tries[name]} times running it (BrokenProcessPool)"))  # fmt: skip
                        continue
                    fut = pool.submit(run_step, by_name[name], out, quick, resume, force)
                    futures[fut] = name
                    pending.add(fut)
                print(f"        a worker process died: {len(pending)} experiment(s) started again on a new pool",
                      flush=True)  # fmt: skip
    except KeyboardInterrupt:
        stop_executor(pool, kill=True)
        return True
    stop_executor(pool, kill=False)
    return False


def _nominal_map() -> Any:
    """The nominal robot's phase map, which every closed-loop experiment's allocation uses: computed once here
    (on every core) and handed to the workers instead of once in each of them (about 10 s of one core)."""
    from stickslip.robot.maps import cached_phase_map
    from stickslip.robot.params import RobotParams

    return cached_phase_map(RobotParams())


def _init_worker(parent: int, nominal_map: Any) -> None:
    """A reproduce worker: the sweep workers' set-up (:func:`stickslip.runs.executors._worker_init`) and the
    nominal phase map preloaded."""
    from stickslip.robot.maps import preload_phase_map
    from stickslip.robot.params import RobotParams
    from stickslip.runs.executors import _worker_init

    _worker_init(parent)
    preload_phase_map(nominal_map, RobotParams())


def _pool(workers: int, nominal_map: Any) -> cf.ProcessPoolExecutor:
    """Local worker processes as :func:`stickslip.runs.executors.local_pool` starts them (forkserver, Ctrl-C
    left to this process, exit with it), each given the nominal phase map."""
    from stickslip.runs.executors import local_pool

    return local_pool(workers, initializer=_init_worker, initargs=(os.getpid(), nominal_map))


def _save_log(out: Path, res: StepResult) -> None:
    with contextlib.suppress(OSError):
        (out / LOGS).mkdir(exist_ok=True)
        atomic.write_text(out / LOGS / f"{res.name}.txt", res.log)


def reproduce(
    out: str | Path,
    *,
    quick: bool = False,
    workers: int | None = None,
    resume: bool = False,
    force: bool = False,
    names: list[str] | None = None,
    command: list[str] | None = None,
) -> int:
    """Run every experiment into ``out`` and write ``out/report.html``; returns the exit code (module doc).

    Args:
        out: results folder (created); each experiment in ``out/<name>``.
        quick: the short version (every experiment's ``--quick``, a 4-robot benchmark).
        workers: experiments run at once on local processes, and the benchmark's workers (default: every
            core); 1 runs them one after another in this process.
        resume: keep the complete experiments in ``out`` (same settings), run the others.
        force: replace what ``out`` holds.
        names: run only these experiments (default: all of ``run all`` and the benchmark).
        command: the command line to record (default ``sys.argv``).

    Raises:
        ParameterError: bad input, before any work (one line naming it).
    """
    from stickslip.robot.params import RobotParams
    from stickslip.runs.executors import worker_count
    from stickslip.runs.experiment import get

    if force and resume:
        raise ParameterError("--force and --resume: give one (replace the results, or keep the complete ones)")
    n_workers = worker_count(workers)
    out = Path(out)
    steps = plan(quick, n_workers, names)
    for step in steps:  # unknown names and bad options are refused here, before any work
        exp = get(step.name)
        opts = exp.parse_options(step.options, quick=quick)
        exp.check(RobotParams(), opts, quick=quick, deep=False)
    check_folder(out)
    settings = _settings(steps, quick)
    command = command if command is not None else ["stickslip", *sys.argv[1:]]
    with FolderLock(out):
        _refuse_foreign(out, settings, steps, resume, force)
        if force:
            with contextlib.suppress(OSError):
                shutil.rmtree(out / "benchmark" / "sweeps")  # its finished cases, kept across resumes
        load_start = os.getloadavg()
        record: dict[str, Any] = {"format": "stickslip-reproduce/1", "status": "running", "settings": settings,
                                  "command": command, "workers": n_workers, "started": now_iso(), "ended": None,
                                  "steps": {}}  # fmt: skip
        atomic.write_json(out / RECORD, record)
        what = "quick version" if quick else "full version"
        print(f"stickslip reproduce ({what}): {len(steps)} experiments on {n_workers} worker process(es) "
              f"into {out}", flush=True)  # fmt: skip
        t0, cpu0 = time.perf_counter(), _cpu_seconds()
        results: dict[str, StepResult] = {}
        interrupted = _run_all(steps, out, quick, n_workers, resume, force, results)
        wall = time.perf_counter() - t0
        failed = [r.name for r in results.values() if r.status not in ("complete", "kept")]
        missing = [s.name for s in steps if s.name not in results]
        status = "interrupted" if interrupted else ("failed" if failed else "complete")
        cpu = _cpu_seconds() - cpu0 + (sum(r.cpu_s for r in results.values()) if n_workers > 1 else 0.0)
        record.update(status=status, ended=now_iso(), wall_s=wall, cpu_s=cpu,
                      machine=_machine(load_start),
                      steps={n: {k: v for k, v in asdict(r).items() if k != "log"} for n, r in results.items()},
                      missing=missing)  # fmt: skip
        with contextlib.suppress(OSError):
            atomic.write_json(out / RECORD, record)
        if interrupted:  # Ctrl-C ends the process at once: the report (seconds of reading) waits for --resume
            print(f"stickslip reproduce: interrupted; finished experiments are kept ({len(missing)} not run or "
                  f"not finished: --resume runs only those and writes {REPORT})", file=sys.stderr)  # fmt: skip
            return 130
        try:
            report = write_report(out, record, steps)
            print(f"report: {report} ({wall:.0f} s wall, load {record['machine']['load_end'][0]:.2f})", flush=True)
        except OSError as err:
            print(f"stickslip reproduce: the report could not be written ({err.strerror or err})", file=sys.stderr)
            return 1
    if failed:
        print(f"stickslip reproduce: failed: {', '.join(failed)} (see {out / REPORT})", file=sys.stderr)
        return 1
    return 0


def write_report(out: Path, record: dict[str, Any], steps: list[Step]) -> Path:
    """Collect ``out``'s results and write ``out/report.html`` atomically."""
    from stickslip.report.data import collect
    from stickslip.report.html import render

    data = collect(out, record, [s.name for s in steps])
    return atomic.write_text(out / REPORT, render(data))
