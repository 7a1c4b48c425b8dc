"""The ``stickslip`` command line: a thin layer over :mod:`stickslip.experiments`.

    stickslip list                                 experiments and what they reproduce
    stickslip params                               RobotParams fields with their defaults
    stickslip summary DIR                          Markdown table of the closed-loop results in DIR
    stickslip run NAME [NAME ...] --out DIR        run experiments (``all`` runs every one, each in DIR/NAME)
        --set FIELD=VALUE     override a RobotParams field (repeatable), e.g. --set mu=0.2
        --opt NAME=VALUE      experiment option (repeatable), e.g. --opt grid=41
        --phase-mismatch RAD  initial angle of motor d relative to motor e (plant.md §2.9)
        --quick               short, coarse runs (smoke test)

Bad input prints one line naming the parameter, the value and the allowed range, and exits with code 2.
"""

from __future__ import annotations

import argparse
import sys
import time
import traceback
from collections.abc import Sequence
from pathlib import Path

from .params import RobotParams
from .validation import ParameterError, check_real

__all__ = ["main"]


def _pairs(items: Sequence[str], flag: str) -> dict[str, str]:
    out: dict[str, str] = {}
    for item in items:
        name, sep, value = item.partition("=")
        if not sep or not name.strip() or not value.strip():
            raise ParameterError(f"{flag} {item!r}: expected NAME=VALUE")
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


def _build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="stickslip", description="Simulate and control a vibration-driven stick-slip micro-robot."
    )
    sub = parser.add_subparsers(dest="command", required=True)
    sub.add_parser("list", help="list the experiments")
    sub.add_parser("params", help="show the robot parameters (paper Table 1)")
    summ = sub.add_parser("summary", help="Markdown table of the closed-loop results in a results folder")
    summ.add_argument("folder", type=Path, metavar="DIR", help="folder written by 'stickslip run all'")
    run = sub.add_parser("run", help="run experiments and write their figures and data")
    run.add_argument("names", nargs="+", metavar="NAME", help="experiment names, or 'all'")
    run.add_argument("--out", required=True, type=Path, metavar="DIR", help="output folder (created)")
    run.add_argument("--set", action="append", default=[], metavar="FIELD=VALUE", help="override a parameter")
    run.add_argument("--opt", action="append", default=[], metavar="NAME=VALUE", help="experiment option")
    run.add_argument("--phase-mismatch", type=float, default=0.0, metavar="RAD", help="motor d phase [rad]")
    run.add_argument("--quick", action="store_true", help="short, coarse runs")
    return parser


def _cmd_list() -> int:
    from .experiments import REGISTRY

    width = max(len(n) for n in REGISTRY)
    for exp in REGISTRY.values():
        fig = f" [{exp.figures}]" if exp.figures else ""
        print(f"{exp.name:<{width}}  {exp.summary}{fig}")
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


def _cmd_run(args: argparse.Namespace) -> int:
    from .experiments import REGISTRY, Context, get

    params, overridden = parse_overrides(args.set)
    phase = check_real("--phase-mismatch", args.phase_mismatch)
    names = list(REGISTRY) if args.names == ["all"] else args.names
    experiments = [get(n) for n in names]  # unknown names fail here, before any work
    given = _pairs(args.opt, "--opt")
    if given and len(experiments) > 1:
        raise ParameterError("--opt applies to one experiment at a time; run that experiment on its own")
    options = {e.name: e.parse_options(given) for e in experiments}
    for e in experiments:
        if e.validate is not None:
            e.validate(params, options[e.name])
    nested = len(experiments) > 1 or args.names == ["all"]

    failed: list[str] = []
    for exp in experiments:
        out = args.out / exp.name if nested else args.out
        out.mkdir(parents=True, exist_ok=True)
        ctx = Context(params, out, phase, args.quick, options[exp.name], overridden)
        t0 = time.perf_counter()
        print(f"[{exp.name}] running ...", flush=True)
        try:
            paths = exp.run(ctx)
        except KeyboardInterrupt:
            print(f"[{exp.name}] interrupted; results of the experiments before it are kept", file=sys.stderr)
            return 130
        except Exception:  # one bad experiment must not lose the others
            failed.append(exp.name)
            (out / "error.txt").write_text(traceback.format_exc())
            print(f"[{exp.name}] FAILED; traceback in {out / 'error.txt'}", file=sys.stderr)
            continue
        print(f"[{exp.name}] done in {time.perf_counter() - t0:.1f} s:")
        for p in paths:
            print(f"    {p}")
    if failed:
        print(f"failed: {', '.join(failed)}", file=sys.stderr)
        return 1
    return 0


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``stickslip`` console script; returns the exit code."""
    parser = _build_parser()
    args = parser.parse_args(argv)
    try:
        if args.command == "list":
            return _cmd_list()
        if args.command == "params":
            return _cmd_params()
        if args.command == "summary":
            from .report import summary_markdown

            if not args.folder.is_dir():
                raise ParameterError(f"summary: {args.folder} is not a folder")
            print(summary_markdown(args.folder))
            return 0
        return _cmd_run(args)
    except ParameterError as err:
        print(f"stickslip: error: {err}", file=sys.stderr)
        return 2


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
