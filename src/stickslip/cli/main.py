"""The ``stickslip`` command line: a thin layer over :mod:`stickslip.experiments`.

    stickslip list                                 experiments and what they reproduce
    stickslip params                               RobotParams fields with their defaults
    stickslip summary DIR                          Markdown table of the closed-loop results in DIR
    stickslip sweep NAME --grid P=SPEC ... --out DIR   one experiment over a grid / population × seeds
        --grid P=a:b:n[:log] | a,b,c   a RobotParams field or option, every combination (repeatable)
        --sample P=DIST --n N          a random population (uniform:a:b, loguniform:a:b, normal:mean:sd)
        --seeds N|a,b,c                seeds of the experiment's seed option
        --workers N | --scheduler ADDR local processes (default every core) or a Dask scheduler
    stickslip reproduce --out DIR [--quick]        every experiment and the benchmark, and DIR/report.html
    stickslip run NAME [NAME ...] --out DIR        run experiments (``all`` runs every one, each in DIR/NAME)
        --set FIELD=VALUE     override a RobotParams field (repeatable), e.g. --set mu=0.2
        --opt NAME=VALUE      experiment option (repeatable), e.g. --opt grid=41
        --phase-mismatch RAD  initial angle of motor d relative to motor e (plant.md §2.9)
        --quick               short, coarse runs (smoke test); explicit --opt values win
        --resume              keep the complete experiments already in DIR, rerun the incomplete ones
        --force               replace the complete results of an earlier run in DIR
    stickslip animate RESULT_DIR --out robot.gif   the robot of a closed-loop result drawn from above
    stickslip run --config FILE [flags]            a study file (TOML, see :mod:`stickslip.cli.studyfile`): the
    same
        settings by name; flags given on the command line override the file's (a file with [sweep] is a sweep)
    stickslip sweep --config FILE [flags]          the same for a sweep

Bad input prints one line naming the parameter, the value and the allowed range, and exits with code 2.
Every experiment folder gets a manifest ``run.json`` (see :mod:`stickslip.runs.store`); DIR is locked while a
run writes into it.
"""

from __future__ import annotations

import argparse
import contextlib
import dataclasses
import json
import os
import signal
import sys
import time
import traceback
import warnings
from collections.abc import Iterator, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any, TextIO

from stickslip.cli.studyfile import Study, resolve_run, resolve_sweep, sweep_namespace
from stickslip.common import atomic, progress
from stickslip.common.atomic import json_safe
from stickslip.common.budget import format_bytes, format_seconds
from stickslip.common.validation import ParameterError, check_real
from stickslip.robot.params import RobotParams
from stickslip.runs.store import (
    MANIFEST,
    FolderLock,
    RunRecord,
    check_folder,
    clear_run,
    config_difference,
    folder_state,
)

if TYPE_CHECKING:  # pragma: no cover
    from stickslip.runs.experiment import Context, Estimate, Experiment

__all__ = ["main"]


def _pairs(items: Sequence[str], flag: str) -> dict[str, str]:
    out: dict[str, str] = {}
    for item in items:
        name, sep, value = item.partition("=")
        if not sep or not name.strip() or not value.strip():
            raise ParameterError(f"{flag} {item!r}: expected NAME=VALUE")
        if name.strip() in out:
            raise ParameterError(
                f"{flag} {name.strip()} given twice ({out[name.strip()]} and {value.strip()}); allowed: once"
            )
        out[name.strip()] = value.strip()
    return out


def parse_overrides(items: Sequence[str]) -> tuple[RobotParams, tuple[str, ...]]:
    """RobotParams with ``--set NAME=VALUE`` overrides applied (validated); also the names overridden."""
    pairs = _pairs(items, "--set")
    valid = RobotParams.field_names()
    changes: dict[str, float] = {}
    for name, text in pairs.items():
        if name not in valid:
            raise ParameterError(f"--set {name}: unknown RobotParams field; valid names: {', '.join(valid)}")
        try:
            changes[name] = float(text)
        except ValueError:
            raise ParameterError(f"--set {name}={text}: {text!r} is not a number") from None
    return RobotParams().replace(**changes), tuple(changes)


_CONFIG_HELP = (
    "study file (TOML): experiment, out, quick, [robot] (--set), [options] (--opt), [sweep]; flags given on the "
    "command line override the file's settings name by name"
)


def _build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="stickslip", description="Simulate and control a vibration-driven stick-slip micro-robot."
    )
    from stickslip.common.version import __version__

    parser.add_argument("--version", action="version", version=f"stickslip {__version__}")
    sub = parser.add_subparsers(dest="command", required=True)
    sub.add_parser("list", help="list the experiments")
    sub.add_parser("params", help="show the robot parameters (paper Table 1)")
    summ = sub.add_parser("summary", help="Markdown table of the closed-loop results in a results folder")
    summ.add_argument("folder", type=Path, metavar="DIR", help="folder written by 'stickslip run all'")
    sw = sub.add_parser("sweep", help="run one experiment over a grid of parameters/options and seeds")
    sw.add_argument("name", nargs="?", metavar="NAME", help="experiment to sweep (stickslip list: those with a "
                    "measure)")  # fmt: skip
    sw.add_argument("--out", type=Path, metavar="DIR", help="output folder (created)")
    sw.add_argument("--config", type=Path, metavar="FILE", help=_CONFIG_HELP)
    sw.add_argument("--grid", action="append", default=[], metavar="P=SPEC",
                    help="axis: start:stop:count, start:stop:count:log, a,b,c or one value")
    sw.add_argument("--sample", action="append", default=[], metavar="P=DIST",
                    help="random population: uniform:low:high, loguniform:low:high, normal:mean:sd")
    sw.add_argument("--n", type=int, default=None, metavar="N", help="size of the --sample population")
    sw.add_argument("--sample-seed", type=int, default=None, metavar="S", help="seed of the population draws (0)")
    sw.add_argument("--seeds", default=None, metavar="N|a,b,c", help="seeds 0..N-1, or a list")
    sw.add_argument("--set", action="append", default=[], metavar="FIELD=VALUE", help="override a parameter")
    sw.add_argument("--opt", action="append", default=[], metavar="NAME=VALUE", help="experiment option")
    sw.add_argument("--quick", action=argparse.BooleanOptionalAction, default=None,
                    help="the options' quick values (explicit --opt win)")  # fmt: skip
    sw.add_argument("--workers", type=int, default=None, metavar="N", help="local processes (default: all cores)")
    sw.add_argument("--scheduler", default=None, metavar="ADDRESS", help="Dask scheduler, e.g. tcp://host:8786")
    sw.add_argument("--resume", action="store_true", help="keep the finished cases in DIR, compute the rest")
    sw.add_argument("--force", action="store_true", help="replace what DIR holds")
    run = sub.add_parser("run", help="run experiments and write their figures and data")
    run.add_argument("names", nargs="*", metavar="NAME", help="experiment names, or 'all'")
    run.add_argument("--out", type=Path, metavar="DIR", help="output folder (created)")
    run.add_argument("--config", type=Path, metavar="FILE", help=_CONFIG_HELP)
    run.add_argument("--set", action="append", default=[], metavar="FIELD=VALUE", help="override a parameter")
    run.add_argument("--opt", action="append", default=[], metavar="NAME=VALUE", help="experiment option")
    run.add_argument("--phase-mismatch", type=float, default=None, metavar="RAD", help="motor d phase [rad] (0)")
    run.add_argument("--quick", action=argparse.BooleanOptionalAction, default=None,
                     help="short, coarse runs (explicit --opt values win)")  # fmt: skip
    run.add_argument("--resume", action="store_true", help="keep complete experiments in DIR, run the rest")
    run.add_argument("--force", action="store_true", help="replace complete results of an earlier run in DIR")
    from stickslip.cli.animate import add_parser as add_animate
    from stickslip.report.reproduce import add_parser as add_reproduce

    add_animate(sub)
    add_reproduce(sub)
    return parser


def _cmd_list() -> int:
    from stickslip.runs.experiment import REGISTRY

    width = max(len(n) for n in REGISTRY)
    for exp in REGISTRY.values():
        fig = f" [{exp.figures}]" if exp.figures else ""
        mark = (" (sweepable)" if exp.measure is not None else "") + ("" if exp.in_all else " (not in 'run all')")
        print(f"{exp.name:<{width}}  {exp.summary}{fig}{mark}")
        for opt_name, opt in exp.options.items():
            print(f"{'':<{width}}    --opt {opt_name}={opt.default}: {opt.help}")
    return 0


def _cmd_params() -> int:
    import dataclasses

    doc = RobotParams.__doc__ or ""
    for f in dataclasses.fields(RobotParams):
        line = next((ln.strip() for ln in doc.splitlines() if ln.strip().startswith(f"{f.name}:")), f.name)
        print(f"{f.name:>4} = {f.default!r:<12} {line.partition(':')[2].strip()}")
    return 0


_interrupt = {"seen": False}


def _on_sigint(signum: int, frame: object) -> None:
    """SIGINT handler: remember it (a library may swallow the KeyboardInterrupt), then raise it."""
    _interrupt["seen"] = True
    raise KeyboardInterrupt


@contextlib.contextmanager
def _noticing_ctrl_c() -> Iterator[None]:
    """Install :func:`_on_sigint` for the block (main thread only), restoring the previous handler."""
    _interrupt["seen"] = False
    try:
        previous = signal.signal(signal.SIGINT, _on_sigint)
    except ValueError:  # not the main thread
        yield
        return
    previous_hook = sys.unraisablehook

    def quiet(unraisable: Any) -> None:
        # A Ctrl-C that landed inside a callback Python cannot raise from (a weakref or GC callback) is printed as
        # "Exception ignored in ..." with a traceback; it is ours and already noticed through _interrupt.
        if isinstance(unraisable.exc_value, KeyboardInterrupt) and _interrupt["seen"]:
            return
        previous_hook(unraisable)

    sys.unraisablehook = quiet
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, previous)
        sys.unraisablehook = previous_hook


def _from_interrupt(err: BaseException) -> bool:
    """Whether ``err`` was raised because of a Ctrl-C: caused by a KeyboardInterrupt (e.g. an ImportError of a C
    extension cut short), or raised after one arrived and was swallowed (e.g. inside a C callback)."""
    if _interrupt["seen"]:
        return True
    seen = set()
    e: BaseException | None = err
    while e is not None and id(e) not in seen:
        if isinstance(e, KeyboardInterrupt):
            return True
        seen.add(id(e))
        e = e.__cause__ or e.__context__
    return False


def _config(exp_name: str, params: RobotParams, options: dict, quick: bool, phase: float) -> dict[str, Any]:
    """What makes two runs of an experiment the same run (compared by ``--resume``), JSON-normalised."""
    cfg = {
        "experiment": exp_name,
        "params": dataclasses.asdict(params),
        "options": options,
        "quick": quick,
        "phase_mismatch": phase,
    }
    return json.loads(json.dumps(json_safe(cfg)))


def _decide(targets: dict[str, Path], configs: dict[str, dict], out: Path, args: argparse.Namespace) -> set[str]:
    """Names of the experiments to keep (complete and equal, with ``--resume``); refuse what would be lost.

    Raises :class:`ParameterError` when ``--out`` holds complete results of another run and neither
    ``--resume`` (same settings) nor ``--force`` says what to do with them.
    """
    keep: set[str] = set()
    foreign: list[str] = []
    for name, target in targets.items():
        st = folder_state(target)
        if st.state != "complete" or args.force:
            continue
        diff = config_difference(st.manifest["config"], configs[name])  # type: ignore[index]
        if args.resume and diff is None:
            keep.add(name)
        elif args.resume:
            raise ParameterError(
                f"--resume: {target} holds a complete {st.manifest['experiment']} run with other settings "  # type: ignore[index]
                f"({diff}); use --force to replace it, or another --out"
            )
        else:
            foreign.append(str(target.relative_to(out)) if target != out else str(out / MANIFEST))
    nested = any(t != out for t in targets.values())
    others = [out] if nested else [p.parent for p in sorted(out.glob(f"*/{MANIFEST}"))]
    for folder in others:
        if folder_state(folder).state == "complete" and not args.force:
            foreign.append(str(folder / MANIFEST))
    if foreign:
        what = "complete results of another run" if not args.resume else "results of a different command"
        raise ParameterError(
            f"--out {out} holds {what} ({', '.join(foreign[:4])}{', ...' if len(foreign) > 4 else ''}); "
            "use --resume to keep finished experiments and run the rest, --force to replace them, or another "
            "folder"
        )
    if args.force:  # replace means replace: an interrupted forced run must not leave old and new mixed
        for folder in [*others, *targets.values()]:
            clear_run(folder)
    return keep


@contextlib.contextmanager
def _one_line_warnings(sink: list[str]) -> Iterator[None]:
    """Print each distinct warning once, as one line on stderr, and collect it for the manifest."""

    def show(message, category, filename, lineno, file=None, line=None):  # type: ignore[no-untyped-def]
        text = f"{category.__name__}: {message}"
        if text not in sink:
            sink.append(text)
            print(f"stickslip: warning: {message}", file=sys.stderr)

    with warnings.catch_warnings():
        warnings.simplefilter("always")
        warnings.showwarning = show
        yield


def _run_one(
    exp: Experiment, target: Path, ctx: Context, est: Estimate | None, config: dict, args: argparse.Namespace
) -> str:
    """Run one experiment into ``target`` with its manifest; returns ``"done"`` or ``"failed"``.

    ``KeyboardInterrupt`` is recorded (status failed, "interrupted") and propagates.
    """
    clear_run(target)  # an earlier incomplete (or --force replaced) run's files and temporaries
    record = RunRecord(target, exp.name, config, ["stickslip", *args.argv])
    record.data["set"] = sorted(ctx.overridden)
    if getattr(args, "study", None) is not None:
        record.data["study"] = args.study.record()
    record.start()
    note = ""
    if est is not None:
        note = f" (estimate: {est.steps:.2g} plant steps, about {format_seconds(est.seconds)}, "
        note += f"{format_bytes(est.memory)})"
    print(f"[{exp.name}] running ...{note}", flush=True)
    t0 = time.perf_counter()
    seen: list[str] = []
    show_bar = est is not None and est.ticks and est.seconds > 3.0
    with atomic.recording() as written:
        try:
            bar = progress.bar(f"[{exp.name}]", est.steps if est else 1, enabled=show_bar)
            with _one_line_warnings(seen), bar:
                paths = exp.run(ctx)
        except KeyboardInterrupt:
            with contextlib.suppress(OSError):  # the manifest still says "running" then: incomplete either way
                record.fail("interrupted (KeyboardInterrupt)", written, seen)
            raise
        except Exception as exc:  # one bad experiment must not lose the others
            if _from_interrupt(exc):
                with contextlib.suppress(OSError):
                    record.fail("interrupted (KeyboardInterrupt)", written, seen)
                raise KeyboardInterrupt from exc
            tb = traceback.format_exc()
            last = tb.strip().splitlines()[-1]
            try:
                err_file = atomic.write_text(target / "error.txt", tb)
                record.fail(tb, [*written, err_file], seen)
                where = f"traceback in {err_file}"
            except OSError as err:  # e.g. the disk is full: the manifest keeps saying "running"
                where = f"and the failure could not be recorded ({err.strerror})"
            print(f"[{exp.name}] FAILED ({last}); {where}", file=sys.stderr)
            return "failed"
        try:
            record.complete([*written, *paths], seen)
        except OSError as err:
            print(f"[{exp.name}] FAILED: its manifest could not be written ({err.strerror})", file=sys.stderr)
            return "failed"
    print(f"[{exp.name}] done in {time.perf_counter() - t0:.1f} s:")
    for p in paths:
        print(f"    {p}")
    return "done"


def _cmd_run(args: argparse.Namespace) -> int:
    from stickslip.runs.experiment import REGISTRY, Context, get

    study = resolve_run(args)  # --config: the file's settings, under the command line's
    if study is not None and study.is_sweep:
        return _cmd_sweep(sweep_namespace(args), study)
    args.study = study
    if study is not None:
        print(f"[study] {study.path}: {' '.join(study.command)}", flush=True)
    if args.force and args.resume:
        raise ParameterError("--force and --resume: give one (replace the results, or keep the complete ones)")
    params, overridden = parse_overrides(args.set)
    phase = check_real("--phase-mismatch", args.phase_mismatch)
    names = [n for n, e in REGISTRY.items() if e.in_all] if args.names == ["all"] else args.names
    if len(set(names)) != len(names):
        twice = sorted({n for n in names if names.count(n) > 1})
        raise ParameterError(f"experiment {twice[0]} named twice; allowed: each experiment once")
    experiments = [get(n) for n in names]  # unknown names fail here, before any work
    given = _pairs(args.opt, "--opt")
    if given and len(experiments) > 1:
        raise ParameterError("--opt applies to one experiment at a time; run that experiment on its own")
    nested = len(experiments) > 1 or args.names == ["all"]
    plans = []
    for exp in experiments:  # every input applied or refused, before any work
        options = exp.parse_options(given, quick=args.quick)
        est = exp.check(params, options, quick=args.quick, overridden=overridden, phase_mismatch=phase)
        plans.append((exp, options, est))
    check_folder(args.out)
    targets = {exp.name: args.out / exp.name if nested else args.out for exp, _, _ in plans}
    configs = {exp.name: _config(exp.name, params, opts, args.quick, phase) for exp, opts, _ in plans}

    with FolderLock(args.out), _noticing_ctrl_c():
        keep = _decide(targets, configs, args.out, args)
        failed: list[str] = []
        for exp, options, est in plans:
            target = targets[exp.name]
            if exp.name in keep:
                print(f"[{exp.name}] complete in {target}, kept (--resume)", flush=True)
                continue
            try:
                target.mkdir(parents=True, exist_ok=True)
            except OSError as err:
                failed.append(exp.name)
                print(f"[{exp.name}] FAILED: cannot create {target} ({err.strerror})", file=sys.stderr)
                continue
            quick = args.quick and not exp.quick_in_options  # else --quick is already in the options
            ctx = Context(params, target, phase, quick, options, overridden)
            try:
                if _run_one(exp, target, ctx, est, configs[exp.name], args) == "failed":
                    failed.append(exp.name)
                if _interrupt["seen"]:  # a Ctrl-C that a library swallowed still stops the run
                    raise KeyboardInterrupt
            except OSError as err:  # its manifest could not even be started (e.g. a full disk)
                failed.append(exp.name)
                print(f"[{exp.name}] FAILED: cannot write into {target} ({err.strerror})", file=sys.stderr)
            except KeyboardInterrupt:
                print(
                    f"[{exp.name}] interrupted; finished experiments are kept (--resume continues)",
                    file=sys.stderr,
                )
                return 130
    if failed:
        print(f"failed: {', '.join(failed)}", file=sys.stderr)
        return 1
    return 0


def _cmd_sweep(args: argparse.Namespace, study: Study | None = None) -> int:
    from stickslip.runs.executors import connect_scheduler
    from stickslip.runs.sweep import DATASET, plan_sweep, run_plan

    study = resolve_sweep(args, study)  # --config: the file's settings, under the command line's
    if study is not None:
        print(f"[study] {study.path}: {' '.join(study.command)}", flush=True)

    params, overridden = parse_overrides(args.set)
    grid = _pairs(args.grid, "--grid")
    sample = _pairs(args.sample, "--sample")
    options = _pairs(args.opt, "--opt")
    both = sorted(set(overridden) & (set(grid) | set(sample)))
    if both:
        flag = "--grid" if both[0] in grid else "--sample"
        raise ParameterError(f"--set {both[0]} and {flag} {both[0]}: give it once (the sweep sets it)")
    if args.scheduler is not None and args.workers is not None:
        raise ParameterError("--workers with --scheduler: the Dask cluster's workers run the cases; give one")
    plan = plan_sweep(args.name, grid, seeds=args.seeds, sample=sample, n=args.n, sample_seed=args.sample_seed,
                      params=params, options=options, quick=args.quick)  # fmt: skip
    client = connect_scheduler(args.scheduler) if args.scheduler is not None else None
    try:
        with _noticing_ctrl_c():
            try:
                result = run_plan(plan, executor=client, workers=args.workers, out=args.out, resume=args.resume,
                                  force=args.force, command=["stickslip", *args.argv],
                                  manifest={"study": study.record()} if study is not None else None)  # fmt: skip
            except KeyboardInterrupt:
                print(f"[sweep {args.name}] interrupted; the finished cases are kept in {args.out / 'cases'} "
                      "(--resume computes only the others)", file=sys.stderr)  # fmt: skip
                return 130
            except OSError as err:
                print(f"[sweep {args.name}] FAILED: cannot write into {args.out} ({err.strerror or err}); the "
                      "cases written are kept (--resume continues)", file=sys.stderr)  # fmt: skip
                return 1
            except RuntimeError as err:
                if _from_interrupt(err):
                    raise
                print(f"[sweep {args.name}] FAILED: {err}", file=sys.stderr)
                return 1
    finally:
        if client is not None:
            with contextlib.suppress(Exception):
                client.close()
    failed = result.failed
    print(f"[sweep {args.name}] {len(plan.cases)} cases ({result.computed} computed, {len(failed)} failed): "
          f"{args.out / DATASET}")  # fmt: skip
    for rec in failed[:5]:
        last = (rec.get("error") or "").strip().splitlines()[-1:] or ["?"]
        print(f"    failed: {' '.join(f'{k}={v}' for k, v in rec['values'].items())}: {last[0]}", file=sys.stderr)
    if len(failed) > 5:
        print(f"    ... and {len(failed) - 5} more (status in {args.out / DATASET})", file=sys.stderr)
    return 1 if failed else 0


class _PipeGuard:
    """Standard output that survives a closed pipe (``stickslip run ... | head -1``).

    After the reader goes away, output is dropped (stdout is pointed at /dev/null so the interpreter's last
    flush is quiet too) and the run goes on writing its results.
    """

    def __init__(self, stream: TextIO) -> None:
        self.stream = stream
        self.broken = False

    def write(self, text: str) -> int:
        if not self.broken:
            try:
                return self.stream.write(text)
            except BrokenPipeError:
                self._drop()
        return len(text)

    def flush(self) -> None:
        if not self.broken:
            try:
                self.stream.flush()
            except BrokenPipeError:
                self._drop()

    def _drop(self) -> None:
        self.broken = True
        with contextlib.suppress(OSError, ValueError, AttributeError):
            devnull = os.open(os.devnull, os.O_WRONLY)
            os.dup2(devnull, self.stream.fileno())
            os.close(devnull)

    def __getattr__(self, name: str) -> Any:
        return getattr(self.stream, name)


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``stickslip`` console script; returns the exit code.

    A closed standard output (a pipe whose reader exited) is not an error: the rest of the output is dropped,
    the experiments still run and write their results, and the exit code is the run's own (0 when all
    succeeded).
    """
    console = argv is None  # the console script (not a call from Python)
    argv = list(sys.argv[1:] if argv is None else argv)
    parser = _build_parser()
    args = parser.parse_args(argv)
    args.argv = argv
    guard = _PipeGuard(sys.stdout)
    sys.stdout = guard  # type: ignore[assignment]
    try:
        if args.command == "list":
            return _cmd_list()
        if args.command == "params":
            return _cmd_params()
        if args.command == "summary":
            from stickslip.report.summary import summary_markdown

            if not args.folder.is_dir():
                raise ParameterError(f"summary: {args.folder} is not a folder")
            print(summary_markdown(args.folder))
            return 0
        if args.command == "sweep":
            return _cmd_sweep(args)
        if args.command == "animate":
            from stickslip.cli.animate import cmd_animate

            return cmd_animate(args)
        if args.command == "reproduce":
            from stickslip.report.reproduce import command as reproduce_command

            return reproduce_command(args)
        return _cmd_run(args)
    except ParameterError as err:
        print(f"stickslip: error: {err}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("stickslip: interrupted", file=sys.stderr)
        return 130
    except Exception as err:
        if not _from_interrupt(err):
            raise
        print("stickslip: interrupted", file=sys.stderr)
        return 130
    finally:
        with contextlib.suppress(Exception):
            guard.flush()
        sys.stdout = guard.stream
        if console:  # the work is done and written: a late Ctrl-C must not print tracebacks at shutdown
            signal.signal(signal.SIGINT, signal.SIG_IGN)


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
