"""A study file turned into the command line it stands for, under the flags actually given (name by name).

:func:`resolve_run` and :func:`resolve_sweep` read ``--config`` (:mod:`stickslip.cli.studyfile` checks the file)
and fill the parsed arguments of ``stickslip run`` / ``stickslip sweep`` from it.
"""

from __future__ import annotations

import argparse
from collections.abc import Mapping, Sequence
from pathlib import Path

from stickslip.cli.studyfile import (
    Study,
    _bool,
    _experiments,
    _number_text,
    _options,
    _robot,
    _string,
    _sweep_table,
    load,
)
from stickslip.common.validation import ParameterError, check_phase

__all__ = ["resolve_run", "resolve_sweep", "sweep_namespace"]


def _split(items: Sequence[str]) -> dict[str, str]:
    """``NAME=VALUE`` items of the command line by name (malformed ones are left to the usual checks)."""
    return {item.partition("=")[0].strip(): item for item in items if "=" in item}


def _merge(file_values: Mapping[str, str], cli_items: Sequence[str], drop: set[str]) -> list[str]:
    """The file's ``NAME=VALUE`` items for the names the command line does not give, then the command line's."""
    given = set(_split(cli_items)) | drop
    return [f"{k}={v}" for k, v in file_values.items() if k not in given] + list(cli_items)


def _common(
    study: Study, args: argparse.Namespace, experiments: list[str]
) -> tuple[dict[str, str], dict[str, str]]:
    """Check the file's keys shared by run and sweep and fill ``args`` (command line first)."""
    robot = _robot(study)
    options = _options(study, experiments)
    out = _string(study, "out", study.data["out"]) if "out" in study.data else None
    if args.out is None:
        if out is None:
            raise ParameterError(f'{study.path}: no output folder; allowed: out = "DIR" in the file, or --out DIR')
        args.out = Path(out)
    quick = _bool(study, "quick")
    if args.quick is None:
        args.quick = bool(quick)
    resume, force = _bool(study, "resume"), _bool(study, "force")
    if not args.resume and not args.force:  # either flag on the command line replaces both keys
        args.resume, args.force = bool(resume), bool(force)
    return robot, options


def _command(kind: str, args: argparse.Namespace, names: Sequence[str]) -> list[str]:
    cmd = ["stickslip", kind, *names, "--out", str(args.out)]
    cmd += [f for item in args.set for f in ("--set", item)]
    cmd += [f for item in args.opt for f in ("--opt", item)]
    cmd += ["--quick"] if args.quick else []
    cmd += ["--resume"] if args.resume else []
    cmd += ["--force"] if args.force else []
    return cmd


def resolve_run(args: argparse.Namespace) -> Study | None:
    """Fill ``args`` of ``stickslip run`` from ``args.config`` (command line first); None without a file.

    Without ``--config`` this only supplies the defaults (``quick`` False, ``phase_mismatch`` 0) and refuses a
    missing NAME or ``--out``.
    """
    if args.config is None:
        if not args.names:
            raise ParameterError("run: no experiment; allowed: NAME ... (stickslip list), 'all', or --config FILE")
        if args.out is None:
            raise ParameterError('run: no output folder; allowed: --out DIR (or out = "DIR" in a --config file)')
        args.quick = bool(args.quick)
        args.phase_mismatch = 0.0 if args.phase_mismatch is None else args.phase_mismatch
        return None
    study = load(args.config)
    if study.is_sweep:
        return study  # the caller runs it as a sweep (resolve_sweep)
    names = _experiments(study, args.names)
    robot, options = _common(study, args, names)
    args.names = names
    args.set = _merge(robot, args.set, set())
    args.opt = _merge(options, args.opt, set())
    try:
        phase = check_phase("--phase-mismatch", study.data.get("phase_mismatch", 0.0))
    except ParameterError as err:
        raise study.refuse("phase_mismatch", str(err)) from None
    if args.phase_mismatch is None:
        args.phase_mismatch = phase
    cmd = _command("run", args, names)
    if args.phase_mismatch:
        cmd += ["--phase-mismatch", _number_text(float(args.phase_mismatch))]
    study.command[:] = cmd
    return study


def sweep_namespace(run_args: argparse.Namespace) -> argparse.Namespace:
    """The ``stickslip sweep`` arguments of a ``stickslip run --config`` whose file is a sweep."""
    if run_args.phase_mismatch is not None:
        raise ParameterError(f"--phase-mismatch with --config {run_args.config}: the file is a sweep ([sweep]), "
                             "and a sweep has no phase mismatch; drop --phase-mismatch")  # fmt: skip
    if len(run_args.names) > 1:
        raise ParameterError(f"--config {run_args.config} is a sweep ([sweep]): it sweeps one experiment; "
                             "allowed: one NAME")  # fmt: skip
    return argparse.Namespace(
        command="sweep", name=run_args.names[0] if run_args.names else None, out=run_args.out, grid=[], sample=[],
        n=None, sample_seed=None, seeds=None, set=run_args.set, opt=run_args.opt, quick=run_args.quick,
        workers=None, scheduler=None, resume=run_args.resume, force=run_args.force, config=run_args.config,
        argv=run_args.argv,
    )  # fmt: skip


def resolve_sweep(args: argparse.Namespace, study: Study | None = None) -> Study | None:
    """Fill ``args`` of ``stickslip sweep`` from ``args.config`` (command line first); None without a file.

    A name given on the command line (``--set``, ``--opt``, ``--grid`` or ``--sample``) replaces everything the
    file says about it (its ``[robot]`` or ``[options]`` value and its axis); ``--workers`` and ``--scheduler``
    replace both of the file's.
    """
    if args.config is None:
        if args.name is None:
            raise ParameterError("sweep: no experiment; allowed: NAME (stickslip list), or --config FILE")
        if args.out is None:
            raise ParameterError('sweep: no output folder; allowed: --out DIR (or out = "DIR" in a --config file)')
        args.quick = bool(args.quick)
        args.sample_seed = 0 if args.sample_seed is None else args.sample_seed
        return None
    study = study if study is not None else load(args.config)
    if "phase_mismatch" in study.data:
        raise study.refuse("phase_mismatch", "a sweep has no phase mismatch; allowed: no phase_mismatch key")
    if isinstance(study.data.get("experiment"), list) and args.name is None:
        raise study.refuse("experiment", "a sweep sweeps one experiment; allowed: one name")
    (name,) = _experiments(study, [args.name] if args.name else [])
    if name == "all":
        raise study.refuse("experiment", "a sweep sweeps one experiment; allowed: one name, not 'all'")
    robot, options = _common(study, args, [name])
    sweep = _sweep_table(study, name)
    cli = set(_split(args.set)) | set(_split(args.opt)) | set(_split(args.grid)) | set(_split(args.sample))
    if args.seeds is not None:  # --seeds replaces the file's seed option; --opt seed the file's seeds
        cli.add("seed")
    if "seed" in cli:
        sweep.pop("seeds", None)
    args.name = name
    args.set = _merge(robot, args.set, cli)
    args.opt = _merge(options, args.opt, cli)
    args.grid = _merge(sweep["grid"], args.grid, cli)
    args.sample = _merge(sweep["sample"], args.sample, cli)
    if args.n is None and "n" in sweep:
        args.n = int(sweep["n"])
    if args.sample_seed is None:
        args.sample_seed = int(sweep.get("sample_seed", 0))
    if args.seeds is None and "seeds" in sweep:
        args.seeds = sweep["seeds"]
    if args.workers is None and args.scheduler is None:
        args.workers = int(sweep["workers"]) if "workers" in sweep else None
        args.scheduler = sweep.get("scheduler")
    cmd = _command("sweep", args, [name])
    cmd += [f for item in args.grid for f in ("--grid", item)]
    cmd += [f for item in args.sample for f in ("--sample", item)]
    for flag, value in (("--n", args.n), ("--seeds", args.seeds), ("--workers", args.workers),
                        ("--scheduler", args.scheduler)):  # fmt: skip
        if value is not None:
            cmd += [flag, str(value)]
    if args.sample_seed:
        cmd += ["--sample-seed", str(args.sample_seed)]
    study.command[:] = cmd
    return study
