"""Running experiments into folders: the library's runner behind ``stickslip run`` and ``stickslip reproduce``.

:func:`run_experiments` applies or refuses every input before any work (unknown names, options, ``--set`` of a
parameter an experiment sweeps, the stability and memory limits), locks the output folder, keeps or replaces
what it holds (``resume``/``force``), and runs each experiment into its folder with a manifest ``run.json``
(:mod:`stickslip.runs.store`): one failing experiment never loses the others, and a Ctrl-C keeps every finished
one. It prints one line per experiment (and a progress bar for long ones) on standard output.
"""

from __future__ import annotations

import contextlib
import dataclasses
import json
import sys
import time
import traceback
import warnings
from collections.abc import Iterator, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from stickslip.common import atomic, progress
from stickslip.common.atomic import json_safe
from stickslip.common.budget import format_bytes, format_seconds
from stickslip.common.interrupts import from_interrupt, interrupt_seen, noticing_ctrl_c
from stickslip.common.validation import ParameterError, check_phase
from stickslip.robot.params import RobotParams
from stickslip.runs import experiment as contract
from stickslip.runs.experiment import Context, Estimate, Experiment
from stickslip.runs.store import (
    MANIFEST,
    FolderLock,
    RunRecord,
    check_folder,
    clear_run,
    config_difference,
    folder_state,
)

__all__ = ["RunOutcome", "run_config", "run_experiments"]


@dataclass(frozen=True)
class RunOutcome:
    """What :func:`run_experiments` did: each experiment's status (``done``, ``kept`` by ``resume``, ``failed``)
    and whether a Ctrl-C stopped it (the experiments not listed did not run)."""

    statuses: dict[str, str]
    interrupted: bool = False

    @property
    def failed(self) -> list[str]:
        """The experiments that failed."""
        return [n for n, s in self.statuses.items() if s == "failed"]

    @property
    def code(self) -> int:
        """The command line's exit code: 130 interrupted, 1 some failed, else 0."""
        return 130 if self.interrupted else (1 if self.failed else 0)


def run_config(name: str, params: RobotParams, options: dict, quick: bool, phase: float) -> dict[str, Any]:
    """What makes two runs of an experiment the same run (compared by ``resume``), JSON-normalised."""
    cfg = {
        "experiment": name,
        "params": dataclasses.asdict(params),
        "options": options,
        "quick": quick,
        "phase_mismatch": phase,
    }
    return json.loads(json.dumps(json_safe(cfg)))


def _decide(targets: dict[str, Path], configs: dict[str, dict], out: Path, resume: bool, force: bool) -> set[str]:
    """Names of the experiments to keep (complete and equal, with ``resume``); refuse what would be lost.

    Raises :class:`ParameterError` when ``out`` holds complete results of another run and neither ``resume``
    (same settings) nor ``force`` says what to do with them.
    """
    keep: set[str] = set()
    foreign: list[str] = []
    for name, target in targets.items():
        st = folder_state(target)
        if st.state != "complete" or force:
            continue
        diff = config_difference(st.manifest["config"], configs[name])  # type: ignore[index]
        if resume and diff is None:
            keep.add(name)
        elif resume:
            raise ParameterError(
                f"--resume: {target} holds a complete {st.manifest['experiment']} run with other settings "  # type: ignore[index]
                f"({diff}); use --force to replace it, or another --out"
            )
        else:
            foreign.append(str(target.relative_to(out)) if target != out else str(out / MANIFEST))
    nested = any(t != out for t in targets.values())
    others = [out] if nested else [p.parent for p in sorted(out.glob(f"*/{MANIFEST}"))]
    for folder in others:
        if folder_state(folder).state == "complete" and not force:
            foreign.append(str(folder / MANIFEST))
    if foreign:
        what = "complete results of another run" if not resume else "results of a different command"
        raise ParameterError(
            f"--out {out} holds {what} ({', '.join(foreign[:4])}{', ...' if len(foreign) > 4 else ''}); "
            "use --resume to keep finished experiments and run the rest, --force to replace them, or another "
            "folder"
        )
    if force:  # replace means replace: an interrupted forced run must not leave old and new mixed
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


def run_one(exp: Experiment, target: Path, ctx: Context, est: Estimate | None, config: dict,
            command: Sequence[str], extra: Mapping[str, Any] | None = None) -> str:  # fmt: skip
    """Run one experiment into ``target`` with its manifest; returns ``"done"`` or ``"failed"``.

    ``KeyboardInterrupt`` is recorded (status failed, "interrupted") and propagates.
    """
    # an earlier incomplete (or force-replaced) run's files and temporaries; a resumed resumable experiment
    # continues from its files, so only the old manifest and temporaries go
    clear_run(target, keep_files=ctx.resume)
    record = RunRecord(target, exp.name, config, list(command))
    record.data["options_used"] = json_safe(exp.options_used(dict(ctx.options), ctx.quick))
    record.data["set"] = sorted(ctx.overridden)
    record.data.update(extra or {})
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
            if from_interrupt(exc):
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


def run_experiments(
    names: Sequence[str],
    out: str | Path,
    *,
    params: RobotParams | None = None,
    overridden: tuple[str, ...] = (),
    options: Mapping[str, Any] | None = None,
    quick: bool = False,
    phase_mismatch: float = 0.0,
    resume: bool = False,
    force: bool = False,
    command: Sequence[str] = ("stickslip",),
    extra: Mapping[str, Any] | None = None,
) -> RunOutcome:
    """Run the experiments ``names`` (``["all"]``: every one of ``run all``) into ``out``.

    One experiment runs into ``out`` itself; several (or ``all``) each into ``out/<name>``.

    Args:
        names: registered experiment names (``stickslip list``), each once.
        out: output folder (created; locked while the run writes).
        params: the robot (default: Table 1), with ``overridden`` naming the fields the user set.
        options: one experiment's options by name (text or values, parsed and checked by the experiment).
        quick: every experiment's short version (explicit ``options`` win).
        phase_mismatch: initial angle of motor d relative to motor e [rad].
        resume: keep the complete experiments in ``out`` with the same settings, run the others.
        force: replace what ``out`` holds.
        command: the command line recorded in each manifest.
        extra: more fields for each manifest (e.g. the study file's record).

    Returns:
        Each experiment's status; ``code`` is the command line's exit code.

    Raises:
        ParameterError: bad input, before any work (one line naming the parameter, value and allowed range).
    """
    if force and resume:
        raise ParameterError("--force and --resume: give one (replace the results, or keep the complete ones)")
    params = RobotParams() if params is None else params
    phase_mismatch = check_phase("phase_mismatch", phase_mismatch)
    check_folder(out, create=False)  # the cheap checks first: a bad folder before the experiments' own checks
    out = Path(out)
    registry = contract.load_catalogues()
    every = list(names) == ["all"]
    names = [n for n, e in registry.items() if e.in_all] if every else list(names)
    if not names:
        raise ParameterError("no experiment named; allowed: one or more names of 'stickslip list', or 'all'")
    if len(set(names)) != len(names):
        twice = sorted({n for n in names if names.count(n) > 1})
        raise ParameterError(f"experiment {twice[0]} named twice; allowed: each experiment once")
    experiments = [contract.get(n) for n in names]  # unknown names fail here, before any work
    given = dict(options or {})
    if given and len(experiments) > 1:
        raise ParameterError("--opt applies to one experiment at a time; run that experiment on its own")
    nested = len(experiments) > 1 or every
    plans = []
    for exp in experiments:  # every input applied or refused, before any work
        opts = exp.parse_options(given, quick=quick)
        est = exp.check(params, opts, quick=quick, overridden=overridden, phase_mismatch=phase_mismatch)
        plans.append((exp, opts, est))
    check_folder(out)
    targets = {exp.name: out / exp.name if nested else out for exp, _, _ in plans}
    configs = {exp.name: run_config(exp.name, params, exp.identity(opts), quick, phase_mismatch)
               for exp, opts, _ in plans}  # fmt: skip

    statuses: dict[str, str] = {}
    with FolderLock(out), noticing_ctrl_c():
        keep = _decide(targets, configs, out, resume, force)
        for exp, opts, est in plans:
            target = targets[exp.name]
            if exp.name in keep:
                statuses[exp.name] = "kept"
                print(f"[{exp.name}] complete in {target}, kept (--resume)", flush=True)
                continue
            try:
                target.mkdir(parents=True, exist_ok=True)
            except OSError as err:
                statuses[exp.name] = "failed"
                print(f"[{exp.name}] FAILED: cannot create {target} ({err.strerror})", file=sys.stderr)
                continue
            quick_run = quick and not exp.quick_in_options  # else quick is already in the options
            ctx = Context(params, target, phase_mismatch, quick_run, opts, overridden, resume and exp.resumable)
            try:
                statuses[exp.name] = run_one(exp, target, ctx, est, configs[exp.name], command, extra)
                if interrupt_seen():  # a Ctrl-C that a library swallowed still stops the run
                    raise KeyboardInterrupt
            except OSError as err:  # its manifest could not even be started (e.g. a full disk)
                statuses[exp.name] = "failed"
                print(f"[{exp.name}] FAILED: cannot write into {target} ({err.strerror})", file=sys.stderr)
            except KeyboardInterrupt:
                statuses.pop(exp.name, None)
                print(
                    f"[{exp.name}] interrupted; finished experiments are kept (--resume continues)",
                    file=sys.stderr,
                )
                return RunOutcome(statuses, interrupted=True)
    failed = [n for n, s in statuses.items() if s == "failed"]
    if failed:
        print(f"failed: {', '.join(failed)}", file=sys.stderr)
    return RunOutcome(statuses)
