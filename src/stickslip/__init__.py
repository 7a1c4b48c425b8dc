"""stickslip: simulation and neural self-tuning control of a vibration-driven stick-slip micro-robot.

Open loop: :class:`RobotParams` (paper Table 1), :func:`motor_speed` (eq 20), :func:`simulate` (eqs 17–21 as
completed by spec plant.md), :func:`steady_rates`. Control: :class:`NeuralPID` (§2-2, eqs 1–16),
:class:`NeuralIdentifier`, :class:`FixedPID`, :func:`run_siso` (any SISO plant), :func:`run_closed_loop`
(the robot's two-loop closed loop of Fig. 11) and :func:`loop_metrics`. Sweeps: :func:`sweep` (any experiment
with a measure over grids, populations and seeds; local processes or Dask), imported on first use.

Every public name is imported on first use (PEP 562): ``import stickslip`` and the command line start without
loading NumPy, Numba or xarray until something needs them.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

from stickslip.common.version import __version__ as __version__

_EXPORTS = {
    "ParameterError": "stickslip.common.validation",
    "Mixer": "stickslip.control.allocation",
    "PhaseAllocator": "stickslip.control.allocation",
    "Primitive": "stickslip.control.primitives",
    "Primitives": "stickslip.control.allocation",
    "ClosedLoopResult": "stickslip.control.closed_loop",
    "LoopSettings": "stickslip.control.closed_loop",
    "run_closed_loop": "stickslip.control.closed_loop",
    "FixedPID": "stickslip.control.controller",
    "FixedPIDConfig": "stickslip.control.controller",
    "NeuralPID": "stickslip.control.controller",
    "NeuralPIDConfig": "stickslip.control.controller",
    "Path": "stickslip.control.guidance",
    "NeuralIdentifier": "stickslip.control.identifier",
    "NeuralIdentifierConfig": "stickslip.control.identifier",
    "NotFittedError": "stickslip.control.identifier",
    "Encoder": "stickslip.control.measurement",
    "MeasurementFilter": "stickslip.control.measurement",
    "loop_metrics": "stickslip.control.metrics",
    "path_metrics": "stickslip.control.metrics",
    "tracking_metrics": "stickslip.control.metrics",
    "LoopDivergedError": "stickslip.control.siso",
    "SISOResult": "stickslip.control.siso",
    "run_siso": "stickslip.control.siso",
    "motor_speed": "stickslip.robot.actuator",
    "SteadyRates": "stickslip.robot.analysis",
    "period_average": "stickslip.robot.analysis",
    "ripple": "stickslip.robot.analysis",
    "steady_rates": "stickslip.robot.analysis",
    "motion_map": "stickslip.robot.maps",
    "phase_map": "stickslip.robot.maps",
    "RobotParams": "stickslip.robot.params",
    "SimulationResult": "stickslip.robot.results",
    "simulate": "stickslip.robot.simulation",
    "sweep": "stickslip.runs.sweep",
    "SweepResult": "stickslip.runs.sweep",
}
"""Public name -> the module that defines it."""

if TYPE_CHECKING:
    from stickslip.common.validation import ParameterError
    from stickslip.control.allocation import Mixer, PhaseAllocator, Primitives
    from stickslip.control.closed_loop import ClosedLoopResult, LoopSettings, run_closed_loop
    from stickslip.control.controller import FixedPID, FixedPIDConfig, NeuralPID, NeuralPIDConfig
    from stickslip.control.guidance import Path
    from stickslip.control.identifier import NeuralIdentifier, NeuralIdentifierConfig, NotFittedError
    from stickslip.control.measurement import Encoder, MeasurementFilter
    from stickslip.control.metrics import loop_metrics, path_metrics, tracking_metrics
    from stickslip.control.primitives import Primitive
    from stickslip.control.siso import LoopDivergedError, SISOResult, run_siso
    from stickslip.robot.actuator import motor_speed
    from stickslip.robot.analysis import SteadyRates, period_average, ripple, steady_rates
    from stickslip.robot.maps import motion_map, phase_map
    from stickslip.robot.params import RobotParams
    from stickslip.robot.results import SimulationResult
    from stickslip.robot.simulation import simulate
    from stickslip.runs.sweep import sweep

__all__ = [
    "ClosedLoopResult",
    "Encoder",
    "FixedPID",
    "FixedPIDConfig",
    "LoopDivergedError",
    "LoopSettings",
    "MeasurementFilter",
    "Mixer",
    "NeuralIdentifier",
    "NeuralIdentifierConfig",
    "NeuralPID",
    "NeuralPIDConfig",
    "NotFittedError",
    "ParameterError",
    "Path",
    "PhaseAllocator",
    "Primitive",
    "Primitives",
    "RobotParams",
    "SISOResult",
    "SimulationResult",
    "SteadyRates",
    "loop_metrics",
    "motion_map",
    "motor_speed",
    "path_metrics",
    "period_average",
    "phase_map",
    "ripple",
    "run_closed_loop",
    "run_siso",
    "simulate",
    "steady_rates",
    "sweep",
    "tracking_metrics",
]


def __getattr__(name: str) -> Any:
    """Import the public name ``name`` from its module on first use (then it is a plain attribute)."""
    module = _EXPORTS.get(name)
    if module is None:
        raise AttributeError(f"module 'stickslip' has no attribute {name!r}")
    value = getattr(importlib.import_module(module), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted({*globals(), *__all__})
