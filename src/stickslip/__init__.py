"""stickslip: simulation and neural self-tuning control of a vibration-driven stick-slip micro-robot.

Open loop: :class:`RobotParams` (paper Table 1), :func:`motor_speed` (eq 20), :func:`simulate` (eqs 17–21 as
completed by spec plant.md), :func:`steady_rates`. Control: :class:`NeuralPID` (§2-2, eqs 1–16),
:class:`NeuralIdentifier`, :class:`FixedPID`, :func:`run_siso` (any SISO plant), :func:`run_closed_loop`
(the robot's two-loop closed loop of Fig. 11) and :func:`loop_metrics`. Sweeps: :func:`sweep` (any experiment
with a measure over grids, populations and seeds; local processes or Dask), imported on first use.
"""

from typing import Any

from .actuator import motor_speed
from .allocation import Mixer, PhaseAllocator, Primitive, Primitives
from .analysis import SteadyRates, period_average, ripple, steady_rates
from .closed_loop import ClosedLoopResult, LoopSettings, run_closed_loop
from .controller import FixedPID, FixedPIDConfig, NeuralPID, NeuralPIDConfig
from .guidance import Path
from .identifier import NeuralIdentifier, NeuralIdentifierConfig, NotFittedError
from .maps import motion_map, phase_map
from .measurement import Encoder, MeasurementFilter
from .metrics import loop_metrics, path_metrics, tracking_metrics
from .params import RobotParams
from .results import SimulationResult
from .simulation import simulate
from .siso import LoopDivergedError, SISOResult, run_siso
from .validation import ParameterError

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
        from .runs import sweep as _sweep_module

        return getattr(_sweep_module, name)
    raise AttributeError(f"module 'stickslip' has no attribute {name!r}")

__version__ = "0.4.0"
