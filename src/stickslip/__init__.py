"""stickslip: simulation and neural self-tuning control of a vibration-driven stick-slip micro-robot.

The public surface: :class:`RobotParams` (paper Table 1), :func:`motor_speed` (eq 20), :func:`simulate`
(the plant of eqs 17–21 completed by spec plant.md), :class:`SimulationResult`, and :func:`steady_rates`.
"""

from .actuator import motor_speed
from .analysis import SteadyRates, period_average, ripple, steady_rates
from .params import RobotParams
from .results import SimulationResult
from .simulation import simulate
from .validation import ParameterError

__all__ = [
    "ParameterError",
    "RobotParams",
    "SimulationResult",
    "SteadyRates",
    "motor_speed",
    "period_average",
    "ripple",
    "simulate",
    "steady_rates",
]

__version__ = "0.1.0"
