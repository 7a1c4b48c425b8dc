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
    stickslip example [NAME] [--out FILE]          the example study files installed with the package

Bad input prints one line naming the parameter, the value and the allowed range, and exits with code 2.
Every experiment folder gets a manifest ``run.json`` (see :mod:`stickslip.runs.store`); DIR is locked while a
run writes into it.
"""

from __future__ import annotations

import argparse
import atexit
import contextlib
import dataclasses
import os
import shlex
import signal
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import Any, TextIO

from stickslip.cli.arguments import out_path
from stickslip.cli.study_command import resolve_run, resolve_sweep, sweep_namespace
from stickslip.cli.studyfile import Study
from stickslip.common.interrupts import from_interrupt, noticing_ctrl_c
from stickslip.common.validation import ParameterError, check_phase
from stickslip.robot.params import RobotParams

__all__ = ["build_parser", "main"]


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


def run_experiments(*args: Any, **kwargs: Any) -> Any:
    """:func:`stickslip.runs.runner.run_experiments`, imported when a run starts (so that ``--version``, ``--help``
    and the refusals of the parser do not wait for NumPy, Numba and xarray)."""
    from stickslip.runs.runner import run_experiments as run

    return run(*args, **kwargs)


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


def build_parser() -> argparse.ArgumentParser:
    """The ``stickslip`` argument parser, every subcommand included (the docs' CLI reference is built from it)."""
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
    sw.add_argument("--out", type=out_path, metavar="DIR", help="output folder (created)")
    sw.add_argument("--config", type=Path, metavar="FILE", help=_CONFIG_HELP)
    sw.add_argument(
        "--grid",
        action="append",
        default=[],
        metavar="P=SPEC",
        help="axis: start:stop:count, start:stop:count:log, a,b,c or one value",
    )
    sw.add_argument(
        "--sample",
        action="append",
        default=[],
        metavar="P=DIST",
        help="random population: uniform:low:high, loguniform:low:high, normal:mean:sd",
    )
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
    run.add_argument("--out", type=out_path, metavar="DIR", help="output folder (created)")
    run.add_argument("--config", type=Path, metavar="FILE", help=_CONFIG_HELP)
    run.add_argument("--set", action="append", default=[], metavar="FIELD=VALUE", help="override a parameter")
    run.add_argument("--opt", action="append", default=[], metavar="NAME=VALUE", help="experiment option")
    run.add_argument("--phase-mismatch", type=float, default=None, metavar="RAD", help="motor d phase [rad] (0)")
    run.add_argument("--quick", action=argparse.BooleanOptionalAction, default=None,
                     help="short, coarse runs (explicit --opt values win)")  # fmt: skip
    run.add_argument("--resume", action="store_true", help="keep complete experiments in DIR, run the rest")
    run.add_argument("--force", action="store_true", help="replace complete results of an earlier run in DIR")
    from stickslip.cli.animate import add_parser as add_animate
    from stickslip.cli.example import add_parser as add_example
    from stickslip.cli.reproduce import add_parser as add_reproduce

    add_animate(sub)
    add_reproduce(sub)
    add_example(sub)
    return parser


def _cmd_list() -> int:
    from stickslip.cli.listing import listing_text

    sys.stdout.write(listing_text())
    return 0


def _cmd_params() -> int:

    doc = RobotParams.__doc__ or ""
    for f in dataclasses.fields(RobotParams):
        line = next((ln.strip() for ln in doc.splitlines() if ln.strip().startswith(f"{f.name}:")), f.name)
        print(f"{f.name:>4} = {f.default!r:<12} {line.partition(':')[2].strip()}")
    return 0


def _cmd_run(args: argparse.Namespace) -> int:
    study = resolve_run(args)  # --config: the file's settings, under the command line's
    if study is not None and study.is_sweep:
        return _cmd_sweep(sweep_namespace(args), study)
    if study is not None:
        print(f"[study] {study.path}: {shlex.join(study.command)}", flush=True)
    if args.force and args.resume:
        raise ParameterError("--force and --resume: give one (replace the results, or keep the complete ones)")
    params, overridden = parse_overrides(args.set)
    phase = check_phase("--phase-mismatch", args.phase_mismatch)
    outcome = run_experiments(
        args.names, args.out, params=params, overridden=overridden, options=_pairs(args.opt, "--opt"),
        quick=bool(args.quick), phase_mismatch=phase, resume=args.resume, force=args.force,
        command=["stickslip", *args.argv], extra={"study": study.record()} if study is not None else None,
    )  # fmt: skip
    return outcome.code


def _cmd_sweep(args: argparse.Namespace, study: Study | None = None) -> int:
    from stickslip.runs.executors import connect_scheduler
    from stickslip.runs.sweep import DATASET, plan_sweep, run_plan

    study = resolve_sweep(args, study)  # --config: the file's settings, under the command line's
    if study is not None:
        print(f"[study] {study.path}: {shlex.join(study.command)}", flush=True)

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
        with noticing_ctrl_c():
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
                if from_interrupt(err):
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


def run() -> None:
    """The ``stickslip`` console script: :func:`main`, then a prompt exit with its code.

    Once a command has returned, every result is written and closed; the interpreter's own teardown of the
    numerical stack (NumPy, SciPy, xarray, Numba's LLVM) then took 0.5–1 s more before the process ended, on every
    command and after every Ctrl-C. So the exit handlers run (multiprocessing's among them: its semaphores are
    unlinked, its children ended), the standard streams are flushed, and the process ends at once.
    """
    code = main()
    for stream in (sys.stdout, sys.stderr):
        with contextlib.suppress(Exception):
            stream.flush()
    atexit._run_exitfuncs()
    for stream in (sys.stdout, sys.stderr):
        with contextlib.suppress(Exception):
            stream.flush()
    os._exit(code)


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the command line (the console script calls it through :func:`run`); returns the exit code.

    A closed standard output (a pipe whose reader exited) is not an error: the rest of the output is dropped,
    the experiments still run and write their results, and the exit code is the run's own (0 when all
    succeeded).
    """
    console = argv is None  # the console script (not a call from Python)
    argv = list(sys.argv[1:] if argv is None else argv)
    parser = build_parser()
    args = parser.parse_args(argv)
    args.argv = argv
    guard = _PipeGuard(sys.stdout)
    sys.stdout = guard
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
        if args.command == "example":
            from stickslip.cli.example import cmd_example

            return cmd_example(args)
        if args.command == "reproduce":
            from stickslip.cli.reproduce import command as reproduce_command

            return reproduce_command(args)
        return _cmd_run(args)
    except ParameterError as err:
        print(f"stickslip: error: {err}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("stickslip: interrupted", file=sys.stderr)
        return 130
    except Exception as err:
        if not from_interrupt(err):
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
    run()
