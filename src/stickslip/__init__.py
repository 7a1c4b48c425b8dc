"""stickslip: simulation and neural self-tuning control of a vibration-driven stick-slip micro-robot.

Open loop: :class:`RobotParams` (paper Table 1), :func:`motor_speed` (eq 20), :func:`simulate` (eqs 17–21 as
completed by spec plant.md), :func:`steady_rates`. Control: :class:`NeuralPID` (§2-2, eqs 1–16),
:class:`NeuralIdentifier`, :class:`FixedPID`, :func:`run_siso` (any SISO plant), :func:`run_closed_loop`
(the robot's two-loop closed loop of Fig. 11) and :func:`loop_metrics`. Sweeps: :func:`sweep` (any experiment
with a measure over grids, populations and seeds; local processes or Dask), imported on first use.
"""

from typing import Any

from stickslip.common.validation import ParameterError
from stickslip.common.version import __version__ as __version__
from stickslip.control.allocation import Mixer, PhaseAllocator, Primitive, Primitives
from stickslip.control.closed_loop import ClosedLoopResult, LoopSettings, run_closed_loop
from stickslip.control.controller import FixedPID, FixedPIDConfig, NeuralPID, NeuralPIDConfig
from stickslip.control.guidance import Path
from stickslip.control.identifier import NeuralIdentifier, NeuralIdentifierConfig, NotFittedError
from stickslip.control.measurement import Encoder, MeasurementFilter
from stickslip.control.metrics import loop_metrics, path_metrics, tracking_metrics
from stickslip.control.siso import LoopDivergedError, SISOResult, run_siso
from stickslip.robot.actuator import motor_speed
from stickslip.robot.analysis import SteadyRates, period_average, ripple, steady_rates
from stickslip.robot.maps import motion_map, phase_map
from stickslip.robot.params import RobotParams
from stickslip.robot.results import SimulationResult
from stickslip.robot.simulation import simulate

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
    """``stickslip.sweep`` and ``stickslip.SweepResult`` load the experiment registry on first use only."""
    if name in ("sweep", "SweepResult"):
        from stickslip.runs import sweep as _sweep_module

        return getattr(_sweep_module, name)
    raise AttributeError(f"module 'stickslip' has no attribute {name!r}")

