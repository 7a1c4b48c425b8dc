"""What the closed-loop experiments (registered by :mod:`.control` and :mod:`.identifier_check`) can honour.

Kept apart from those modules so that their code stays as it is: the quick values of their options, the
parameters they fix, and estimates of their cost. None of them uses ``--phase-mismatch`` (both motors start in
phase), so the command line refuses it for them.
"""

from __future__ import annotations

import dataclasses
from typing import Any

from .. import loop as _loop
from ..params import RobotParams
from . import PLANT_DT, Estimate, Experiment, Option

__all__ = ["declare"]

_LOG_BYTES = 8 * len(getattr(_loop, "LOG_COLUMNS", range(32)))
"""Bytes per controller sample of one closed-loop log."""
_PRIMITIVE_STEPS = 13 * 13 * (0.5 + 8.0) / PLANT_DT
"""Plant steps of the motion map behind the motion primitives (upper bound)."""


def _scenario_estimate(scenario: Any) -> Any:
    def estimate(params: RobotParams, options: dict[str, Any], quick: bool) -> Estimate:
        t_end = float(options["t_end"]) or scenario.t_end
        samples = t_end / float(options["ts"])
        steps = (int(options["tune_evals"]) + 2) * t_end / PLANT_DT
        if scenario.allocation == "primitives":
            steps += _PRIMITIVE_STEPS
        per_second = 6 * _LOG_BYTES / float(options["ts"])  # kernel log + signal copies, for 3 runs held
        return Estimate(
            steps, samples * 6 * _LOG_BYTES, ticks=False,
            shrink=f"a shorter --opt t_end (each simulated second keeps {per_second / 1e6:.2g} MB) or a longer "
            "--opt ts",
        )  # fmt: skip

    return estimate


def _design_estimate(params: RobotParams, options: dict[str, Any], quick: bool) -> Estimate:
    t_end = 3.0 if quick else 20.0
    return Estimate(30 * int(options["seeds"]) * t_end / PLANT_DT, 4 * _LOG_BYTES * t_end / 1e-2)


def _seed_estimate(params: RobotParams, options: dict[str, Any], quick: bool) -> Estimate:
    from .control import SCENARIOS

    scale = 0.1 if quick else 1.0
    t_total = sum(s.t_end for s in SCENARIOS.values()) * scale
    return Estimate(int(options["seeds"]) * t_total / PLANT_DT + 2 * _PRIMITIVE_STEPS, 4 * _LOG_BYTES * 120 / 1e-2)


_CHECK_SCENARIOS = ("translate", "track-ramp", "track-sine", "rotate-low-friction")


def _check_estimate(params: RobotParams, options: dict[str, Any], quick: bool) -> Estimate:
    from .control import SCENARIOS

    t_end = SCENARIOS[_CHECK_SCENARIOS[int(options["scenario_index"])]].t_end
    return Estimate((int(options["checks"]) / 2 + 1) * t_end / PLANT_DT, 4 * _LOG_BYTES * t_end / 1e-2)


def _check_fixes(options: dict[str, Any]) -> dict[str, str]:
    if _CHECK_SCENARIOS[int(options["scenario_index"])] == "rotate-low-friction":
        return {"mu": "replays rotate-low-friction, which runs on a mu = 0.1 surface"}
    return {}


def _with_quick(exp: Experiment, quick: dict[str, float | int]) -> dict[str, Option]:
    return {n: dataclasses.replace(o, quick=quick.get(n, o.quick)) for n, o in exp.options.items()}


def declare(registry: dict[str, Experiment]) -> None:
    """Attach the traits above to the closed-loop experiments in ``registry`` (in place)."""
    from .control import SCENARIOS

    for name, sc in SCENARIOS.items():
        exp = registry[name]
        options = _with_quick(exp, {"t_end": 3.0, "tune_evals": 4})
        dz = options["deadzone"]
        options["deadzone"] = dataclasses.replace(dz, low=0.0, special=(-1.0,))
        fixes = {"mu": "runs on a mu = 0.1 surface"} if name == "rotate-low-friction" else {}
        registry[name] = dataclasses.replace(
            exp, options=options, quick_in_options=True, fixes=fixes, estimate=_scenario_estimate(sc)
        )
    exp = registry["neural-design"]
    registry["neural-design"] = dataclasses.replace(
        exp, options=_with_quick(exp, {"seeds": 1}), quick_fixes=("seeds",), estimate=_design_estimate
    )
    exp = registry["seed-study"]
    options = _with_quick(exp, {"seeds": 2})
    options["deadzone"] = dataclasses.replace(options["deadzone"], low=0.0, special=(-1.0,))
    registry["seed-study"] = dataclasses.replace(
        exp, options=options, quick_fixes=("seeds",), estimate=_seed_estimate
    )
    exp = registry["identifier-check"]
    registry["identifier-check"] = dataclasses.replace(
        exp, options=_with_quick(exp, {"checks": 3}), quick_in_options=True, fixes=_check_fixes,
        estimate=_check_estimate,
    )  # fmt: skip
