"""The experiment contract: named experiments, each run by ``stickslip run <name> --out DIR``.

The catalogue (:mod:`stickslip.experiments`) registers every experiment of the package on import.

An experiment is a function ``run(ctx: Context) -> list[Path]`` that computes its results (xarray Datasets),
writes them as NetCDF and its figures as PNG into ``ctx.out`` (through :mod:`stickslip.common.atomic`), and
returns the paths written. Register one with :func:`register`; the modules below register themselves on import.

Besides its options, an experiment declares what it can honour, so that the command line applies every input
or refuses it before any work: the robot parameters it sweeps or fixes (``fixes``), whether it uses
``--phase-mismatch``, the parameter sets it simulates (``variants``, checked against the stability limit) and
an estimate of its plant steps and memory (``estimate``).
"""

from __future__ import annotations

import importlib
import importlib.metadata
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from stickslip.common.budget import STEP_SECONDS, format_bytes, memory_limit
from stickslip.common.validation import ParameterError, check_int, check_real, short
from stickslip.robot.params import RobotParams
from stickslip.robot.plant import PLANT_DT

__all__ = [
    "CATALOGUE_GROUP", "REGISTRY", "Context", "Estimate", "Experiment", "Option", "get",
    "load_catalogues", "register",
]  # fmt: skip


def _range_note(low: float | None, high: float | None) -> str:
    if low is not None and high is not None:
        return f" from {low:g} to {high:g}"
    if low is not None:
        return f" >= {low:g}"
    return f" <= {high:g}" if high is not None else ""


MAX_TEXT = 100_000
"""Longest text a text option accepts [characters]."""


@dataclass(frozen=True)
class Option:
    """An experiment-specific setting, given on the command line as ``--opt name=value``.

    A number in [low, high], or with ``choices`` one of those names (``default`` is then a name too), or with
    ``text`` any text of at most :data:`MAX_TEXT` characters (a path's waypoints, a file's name: the experiment's
    ``validate`` checks what it means; text options cannot be swept); ``file``: that text names a file (a study
    file's relative name is read next to the study file).
    ``quick`` is the value ``--quick`` uses when the user does not give the option (None: the default);
    ``special`` lists values accepted outside [low, high] (e.g. -1 for "the scenario's own").
    """

    default: float | int | str
    help: str
    low: float | None = None
    high: float | None = None
    quick: float | int | None = None
    special: tuple[float, ...] = ()
    choices: tuple[str, ...] = ()
    text: bool = False
    file: bool = False

    def parse(self, name: str, value: Any) -> float | int | str:
        """Convert and check ``value`` (a string from the command line, or a number)."""
        if self.text:
            if not isinstance(value, str):
                raise ParameterError(f"option {name} = {value!r} is not text; allowed: text (quoted in a file)")
            if len(value) > MAX_TEXT:
                raise ParameterError(f"option {name}: {len(value)} characters; allowed: {MAX_TEXT} at most")
            return value.strip()
        if self.choices:
            if value not in self.choices:
                shown = ", ".join(c if c else "'' (empty)" for c in self.choices)
                raise ParameterError(f"option {name} = {value!r}; allowed: {shown}")
            return str(value)
        if isinstance(value, str):
            try:
                value = int(value) if isinstance(self.default, int) else float(value)
            except ValueError:
                kind = "an integer" if isinstance(self.default, int) else "a number"
                raise ParameterError(
                    f"option {name} = {value!r} is not {kind}; allowed: {kind}" + _range_note(self.low, self.high)
                ) from None
        if self.special and not isinstance(value, bool) and value in self.special:
            return type(self.default)(value)
        try:
            if isinstance(self.default, int):
                low = None if self.low is None else int(self.low)
                high = None if self.high is None else int(self.high)
                return check_int(f"option {name}", value, low=low, high=high)
            return check_real(f"option {name}", value, low=self.low, high=self.high)
        except ParameterError as err:
            if not self.special:
                raise
            extra = " or ".join(f"{v:g}" for v in self.special)
            raise ParameterError(f"{err}, or {extra} (see 'stickslip list')") from None


@dataclass(frozen=True)
class Estimate:
    """What a run will cost: plant steps, memory [bytes] at its peak, and how to make it smaller.

    ``threads`` is how many cores share the steps; ``ticks`` says whether the run reports progress (so a bar
    with ETA can be drawn); ``shrink`` names the options that reduce the memory.
    """

    steps: float
    memory: float
    threads: int = 1
    ticks: bool = False
    shrink: str = ""

    @property
    def seconds(self) -> float:
        """Estimated wall time [s]."""
        return self.steps * STEP_SECONDS / max(self.threads, 1)


@dataclass(frozen=True)
class Context:
    """What an experiment is run with.

    Attributes:
        params: robot parameters (Table 1 with the user's ``--set`` overrides).
        out: folder to write into (created by the runner).
        phase_mismatch: initial angle of motor d relative to motor e [rad] (plant.md §2.9).
        quick: a short, coarse version for smoke tests (same code path, smaller sizes).
        options: experiment-specific settings, already parsed and checked (``--quick`` values applied).
        overridden: names of RobotParams fields the user set explicitly.
        resume: ``--resume`` of an interrupted run of a resumable experiment: keep the finished work in ``out``.
    """

    params: RobotParams
    out: Path
    phase_mismatch: float = 0.0
    quick: bool = False
    options: dict[str, float | int | str] = field(default_factory=dict)
    overridden: tuple[str, ...] = ()
    resume: bool = False

    @property
    def phases(self) -> tuple[float, float]:
        """Initial motor angles (θ_e, θ_d) [rad]."""
        return (0.0, self.phase_mismatch)


Variants = Callable[[RobotParams, dict[str, Any], bool], list[tuple[str, RobotParams]]]
Estimator = Callable[[RobotParams, dict[str, Any], bool], Estimate]
Measure = Callable[[RobotParams, dict[str, Any]], dict[str, float]]


@dataclass(frozen=True)
class Experiment:
    """A registered experiment: its name, a one-line summary, the paper figures it reproduces and options.

    Attributes:
        fixes: RobotParams field -> why the experiment cannot honour a ``--set`` of it (it sweeps or fixes it);
            or a function of the options giving that mapping.
        phase_mismatch: whether the experiment uses ``--phase-mismatch``.
        quick_in_options: ``--quick`` is exactly the options' quick values (the runner then applies them and
            runs the function with ``quick=False``, so explicit options win).
        quick_fixes: options that the function's quick mode sets whatever ``--opt`` says (refused with --quick).
        variants: the parameter sets the experiment simulates (default: the given ones), with a label each.
        estimate: plant steps and memory of a run, or None when unknown.
        validate: ``validate(params, options)`` raises :class:`ParameterError` for any other input the run
            cannot honour (a path that is not one, a phase map that cannot reach a demand), before any work.
        measure: ``measure(params, options) -> {metric: value}``, the run's scalar results without writing any
            file: one case of a sweep (:mod:`stickslip.runs.sweep`). None: the experiment cannot be swept.
        sweep_metrics: the metrics a sweep's figures show (default: the steady rates ``speed``, ``yaw_rate``).
        in_all: part of ``stickslip run all`` (False for the long fair benchmark and its building block, which
            are run on their own).
        resumable: the experiment keeps its own finished work (the benchmark's case records): ``--resume`` of an
            interrupted run leaves its files in place and the run gets ``Context.resume`` True.
        resolve: ``resolve(options, quick) -> {name: value}``, the values a run actually uses for options whose
            parsed value stands for another (``t_end`` 0: the scenario's own horizon); recorded in run.json as
            ``options_used``. None: every option is used as parsed.
        fingerprint: ``fingerprint(options) -> {name: text}``, what the options name beyond their own text
            (a file's absolute path and the hash of its bytes): part of what makes two runs the same run, so a
            ``--resume`` after the file changed is refused as other settings (:meth:`identity`).
    """

    name: str
    summary: str
    figures: str
    run: Callable[[Context], list[Path]]
    options: dict[str, Option]
    fixes: dict[str, str] | Callable[[dict[str, Any]], dict[str, str]] = field(default_factory=dict)
    phase_mismatch: bool = False
    quick_in_options: bool = False
    quick_fixes: tuple[str, ...] = ()
    variants: Variants | None = None
    estimate: Estimator | None = None
    validate: Callable[[RobotParams, dict[str, Any]], None] | None = None
    measure: Measure | None = None
    sweep_metrics: tuple[str, ...] = ()
    in_all: bool = True
    resumable: bool = False
    resolve: Callable[[dict[str, Any], bool], dict[str, Any]] | None = None
    fingerprint: Callable[[dict[str, Any]], dict[str, str]] | None = None

    def identity(self, options: dict[str, Any]) -> dict[str, Any]:
        """``options`` and their :attr:`fingerprint`: what a resume or a sweep case compares."""
        return {**options, **(self.fingerprint(options) if self.fingerprint is not None else {})}

    def parse_options(self, given: dict[str, Any], quick: bool = False) -> dict[str, float | int | str]:
        """Defaults, then ``--quick`` values for the options not given, then ``given`` (checked).

        Unknown names raise :class:`ParameterError` listing the valid ones.
        """
        unknown = sorted(set(given) - set(self.options))
        if unknown:
            valid = ", ".join(self.options) or "(none)"
            raise ParameterError(
                f"unknown option(s) {', '.join(unknown)} for experiment {self.name}; valid options: {valid}"
            )
        if quick:
            clash = [n for n in self.quick_fixes if n in given]
            if clash:
                opt = self.options[clash[0]]
                raise ParameterError(
                    f"--opt {clash[0]} with --quick: the quick version of {self.name} always uses "
                    f"{clash[0]} = {opt.quick}; drop --quick or --opt {clash[0]}"
                )
        parsed = {name: opt.default for name, opt in self.options.items()}
        if quick:
            parsed.update({n: o.quick for n, o in self.options.items() if o.quick is not None})
        parsed.update({name: self.options[name].parse(name, value) for name, value in given.items()})
        return parsed

    def options_used(self, options: dict[str, Any], quick: bool = False) -> dict[str, Any]:
        """``options`` with the values a run actually uses in place of the ones that stand for another."""
        return {**options, **(self.resolve(options, quick) if self.resolve is not None else {})}

    def fixed_params(self, options: dict[str, Any]) -> dict[str, str]:
        """RobotParams fields this run sweeps or fixes, with the reason."""
        return self.fixes(options) if callable(self.fixes) else dict(self.fixes)

    def check(
        self,
        params: RobotParams,
        options: dict[str, Any],
        *,
        quick: bool = False,
        overridden: tuple[str, ...] = (),
        phase_mismatch: float = 0.0,
        max_memory: float | None = None,
        deep: bool = True,
    ) -> Estimate | None:
        """Refuse (:class:`ParameterError`, one line) any input this run would not honour; return its estimate.

        Checks, in order: ``--set`` of a swept or fixed parameter, ``--phase-mismatch`` where unused, the
        stability limit of every parameter set the run simulates, the experiment's own ``validate`` (only when
        ``deep``: it may build what the run builds, e.g. a phase map) and the memory limit.
        """
        from stickslip.robot.simulation import stability_error

        fixed = self.fixed_params(options)
        for name in overridden:
            if name in fixed:
                raise ParameterError(
                    f"--set {name}={short(getattr(params, name))}: experiment {self.name} {fixed[name]}, so it "
                    f"cannot honour it; drop --set {name} or leave {self.name} out"
                )
        if phase_mismatch != 0.0 and not self.phase_mismatch:
            raise ParameterError(
                f"--phase-mismatch {phase_mismatch:g}: experiment {self.name} does not use it (it starts both "
                "motors in phase); allowed: 0 for this experiment"
            )
        cases = [("", params)] + (self.variants(params, options, quick) if self.variants else [])
        for label, p in cases:
            msg = stability_error(p, PLANT_DT, overridden, label)
            if msg:
                raise ParameterError(f"{self.name}: {msg}")
        if deep and self.validate is not None:
            self.validate(params, options)
        if self.estimate is None:
            return None
        est = self.estimate(params, options, quick)
        limit = memory_limit(max_memory)
        if est.memory > limit:
            raise ParameterError(
                f"{self.name} would need about {format_bytes(est.memory)} of memory (limit {format_bytes(limit)}, "
                f"settable with STICKSLIP_MEMORY_LIMIT); allowed: {est.shrink or 'a shorter horizon'}"
            )
        return est


REGISTRY: dict[str, Experiment] = {}


def register(
    name: str,
    summary: str,
    figures: str = "",
    *,
    fixes: dict[str, str] | Callable[[dict[str, Any]], dict[str, str]] | None = None,
    phase_mismatch: bool = False,
    variants: Variants | None = None,
    estimate: Estimator | None = None,
    validate: Callable[[RobotParams, dict[str, Any]], None] | None = None,
    measure: Measure | None = None,
    sweep_metrics: tuple[str, ...] = (),
    in_all: bool = True,
    resumable: bool = False,
    resolve: Callable[[dict[str, Any], bool], dict[str, Any]] | None = None,
    fingerprint: Callable[[dict[str, Any]], dict[str, str]] | None = None,
    quick_in_options: bool = False,
    quick_fixes: tuple[str, ...] = (),
    **options: Option,
) -> Callable[[Callable[[Context], list[Path]]], Callable[[Context], list[Path]]]:
    """Decorator that registers ``run(ctx) -> list[Path]`` as experiment ``name`` (see :class:`Experiment`)."""

    def deco(func: Callable[[Context], list[Path]]) -> Callable[[Context], list[Path]]:
        if name in REGISTRY:
            raise ValueError(f"experiment {name!r} registered twice")
        REGISTRY[name] = Experiment(
            name, summary, figures, func, dict(options), fixes=fixes or {}, phase_mismatch=phase_mismatch,
            quick_in_options=quick_in_options, quick_fixes=quick_fixes, variants=variants, estimate=estimate,
            validate=validate, measure=measure, sweep_metrics=tuple(sweep_metrics), in_all=in_all,
            resumable=resumable, resolve=resolve, fingerprint=fingerprint,
        )  # fmt: skip
        return func

    return deco


CATALOGUE_GROUP = "stickslip.experiments"
"""Entry-point group of experiment catalogues: each entry names a module whose import registers experiments
(this package's own is :mod:`stickslip.experiments`; another installed package can add its own)."""

_catalogues_loaded = False


def load_catalogues() -> dict[str, Experiment]:
    """Import every catalogue of :data:`CATALOGUE_GROUP` once, and return the registry.

    The contract never imports a catalogue by name: catalogues are found through their packages' entry points
    (``[project.entry-points."stickslip.experiments"]``), the plug-in mechanism of Python packaging. In a source
    tree that was never installed (no entry points at all) this package's own catalogue is loaded.
    """
    global _catalogues_loaded
    if not _catalogues_loaded:
        _catalogues_loaded = True
        points = list(importlib.metadata.entry_points(group=CATALOGUE_GROUP))
        if points:
            for point in points:
                point.load()
        else:  # pragma: no cover - only in a source tree without package metadata
            importlib.import_module(CATALOGUE_GROUP)
    return REGISTRY


def get(name: str) -> Experiment:
    """The experiment called ``name``; an unknown name raises :class:`ParameterError` listing the valid ones."""
    registry = load_catalogues()
    try:
        return registry[name]
    except KeyError:
        raise ParameterError(f"unknown experiment {name!r}; valid names: {', '.join(registry)}") from None
