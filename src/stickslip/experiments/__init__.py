"""Registry of named experiments, each run by ``stickslip run <name> --out DIR``.

An experiment is a function ``run(ctx: Context) -> list[Path]`` that computes its results (xarray Datasets),
writes them as NetCDF and its figures as PNG into ``ctx.out``, and returns the paths written. Register one with
:func:`register`; the modules below register themselves on import.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from ..params import RobotParams
from ..validation import ParameterError, check_int, check_real

__all__ = ["REGISTRY", "Context", "Experiment", "Option", "get", "register"]


@dataclass(frozen=True)
class Option:
    """An experiment-specific setting, given on the command line as ``--opt name=value``.

    A number in [low, high], or with ``choices`` one of those names (``default`` is then a name too).
    """

    default: float | int | str
    help: str
    low: float | None = None
    high: float | None = None
    choices: tuple[str, ...] = ()

    def parse(self, name: str, value: Any) -> float | int | str:
        """Convert and check ``value`` (a string from the command line, or a number)."""
        if self.choices:
            if value not in self.choices:
                raise ParameterError(f"option {name} = {value!r}; allowed: {', '.join(self.choices)}")
            return str(value)
        if isinstance(value, str):
            try:
                value = int(value) if isinstance(self.default, int) else float(value)
            except ValueError:
                kind = "an integer" if isinstance(self.default, int) else "a number"
                raise ParameterError(f"option {name} = {value!r} is not {kind}") from None
        if isinstance(self.default, int):
            low = None if self.low is None else int(self.low)
            high = None if self.high is None else int(self.high)
            return check_int(f"option {name}", value, low=low, high=high)
        return check_real(f"option {name}", value, low=self.low, high=self.high)


@dataclass(frozen=True)
class Context:
    """What an experiment is run with.

    Attributes:
        params: robot parameters (Table 1 with the user's ``--set`` overrides).
        out: folder to write into (created by the runner).
        phase_mismatch: initial angle of motor d relative to motor e [rad] (plant.md §2.9).
        quick: a short, coarse version for smoke tests (same code path, smaller sizes).
        options: experiment-specific settings, already parsed and checked.
        overridden: names of RobotParams fields the user set explicitly.
    """

    params: RobotParams
    out: Path
    phase_mismatch: float = 0.0
    quick: bool = False
    options: dict[str, float | int | str] = field(default_factory=dict)
    overridden: tuple[str, ...] = ()

    @property
    def phases(self) -> tuple[float, float]:
        """Initial motor angles (θ_e, θ_d) [rad]."""
        return (0.0, self.phase_mismatch)


@dataclass(frozen=True)
class Experiment:
    """A registered experiment: its name, a one-line summary, the paper figures it reproduces and options.

    ``validate(params, options)`` raises :class:`ParameterError` for inputs the experiment cannot honour; the
    command line calls it before any work.
    """

    name: str
    summary: str
    figures: str
    run: Callable[[Context], list[Path]]
    options: dict[str, Option]
    validate: Callable[[RobotParams, dict[str, Any]], None] | None = None

    def parse_options(self, given: dict[str, Any]) -> dict[str, float | int | str]:
        """Defaults updated by ``given``; unknown names raise :class:`ParameterError` listing the valid ones."""
        unknown = sorted(set(given) - set(self.options))
        if unknown:
            valid = ", ".join(self.options) or "(none)"
            raise ParameterError(
                f"unknown option(s) {', '.join(unknown)} for experiment {self.name}; valid options: {valid}"
            )
        parsed = {name: opt.default for name, opt in self.options.items()}
        parsed.update({name: self.options[name].parse(name, value) for name, value in given.items()})
        return parsed


REGISTRY: dict[str, Experiment] = {}


def register(
    name: str,
    summary: str,
    figures: str = "",
    validate: Callable[[RobotParams, dict[str, Any]], None] | None = None,
    **options: Option,
) -> Callable[[Callable[[Context], list[Path]]], Callable[[Context], list[Path]]]:
    """Decorator that registers ``run(ctx) -> list[Path]`` as experiment ``name``."""

    def deco(func: Callable[[Context], list[Path]]) -> Callable[[Context], list[Path]]:
        if name in REGISTRY:
            raise ValueError(f"experiment {name!r} registered twice")
        REGISTRY[name] = Experiment(name, summary, figures, func, dict(options), validate)
        return func

    return deco


def get(name: str) -> Experiment:
    """The experiment called ``name``; an unknown name raises :class:`ParameterError` listing the valid ones."""
    try:
        return REGISTRY[name]
    except KeyError:
        raise ParameterError(f"unknown experiment {name!r}; valid names: {', '.join(REGISTRY)}") from None


# Importing the modules registers their experiments, in this order.
from . import sweeps, motion_map, control, identifier_check  # noqa: E402, F401, I001
