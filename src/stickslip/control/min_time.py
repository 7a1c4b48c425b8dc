"""A minimum-time reference controller on the identified map (issue 16, item 4): a competitor, not an oracle.

It knows the nominal robot and learns the rest online. The translation law is the minimum-time law of a plant
whose speed follows its demand after a short latency T_b and is bounded by a top speed v̂:

    v*(e) = clip(e / T_b, −v̂, v̂)          e = x_d − x [m], v* the demanded forward speed [m/s]

full speed towards the reference while it is further than v̂ T_b, then a braking ramp that reaches it without
overshoot. The phase allocator turns v* into the entry of the robot's map that gives it; the map is *identified*
online from the nominal one as its prior (:class:`~stickslip.control.map_learning.MapLearning`, ``model =
"fourier"``), and so is the top speed v̂ = ρ F (``follow_speed``): the translation controller is the fixed P law
u = K e with K = u_limit / (F T_b), F the nominal reach, fed e / ρ (``keep_loop_gain``), so that its demanded
speed for an error is the designed one on a robot 0.05–5× as fast while a saturated output asks for the
identified top speed. Rotation keeps the hand PID of the fixed baselines (``HAND_R``): the benchmark scores x.

T_b was chosen on the nominal robot alone (translate, held-out staircase, with its own map: K of 1000, 2000,
4000, 8000, 16000 V/m gave 1.37, 1.29, 1.17, 1.27, 1.31 times its limit IAE; 4000 V/m is T_b = 0.107 s); the map
learning's settings on the training population (population seed 1, 16 robots), never on the test robots.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

from stickslip.common.validation import ParameterError, check_real
from stickslip.control.allocation import PhaseAllocator
from stickslip.control.closed_loop import LoopSettings
from stickslip.control.controller import FixedPID, FixedPIDConfig
from stickslip.control.design import F_NOMINAL, HAND_R
from stickslip.control.map_learning import MapLearning

__all__ = ["MIN_TIME_LEARNING", "MinTimeConfig", "min_time_pair", "min_time_settings"]

MIN_TIME_LEARNING = MapLearning(model="fourier", settle=0.3, follow_speed=True, keep_loop_gain=True, explore=1.0)
"""The map identification of the min-time controller: the map model from the nominal prior, entries learned from
holds of ≥ 0.3 s, the top speed followed with the loop gain kept, and a spin family that might be twice as fast
as the best known probed once in each direction."""


@dataclass(frozen=True)
class MinTimeConfig:
    """Settings of the min-time controller (module docstring).

    Attributes:
        t_brake: latency T_b of the braking ramp [s]: the demanded speed is e / T_b below the top speed.
        reach: the nominal robot's top forward speed F [m/s] that a full output asks for before identification.
        u_limit: output saturation of the translation law [V].
        ts: controller period [s]; None: the loop's.
    """

    t_brake: float = 3.0 / (4000.0 * F_NOMINAL)
    reach: float = F_NOMINAL
    u_limit: float = 3.0
    ts: float | None = None

    def __post_init__(self) -> None:
        check_real("MinTimeConfig.t_brake", self.t_brake, low=1e-3, high=10.0)
        check_real("MinTimeConfig.reach", self.reach, low=1e-6, high=1.0)
        check_real("MinTimeConfig.u_limit", self.u_limit, low=0.0, high=3.0, low_open=True)
        if self.ts is not None:
            check_real("MinTimeConfig.ts", self.ts, low=1e-4, high=1.0)

    @property
    def kp(self) -> float:
        """The translation gain K = u_limit / (F T_b) [V/m]."""
        return self.u_limit / (self.reach * self.t_brake)


def min_time_pair(config: MinTimeConfig | None = None, ts: float | None = None) -> tuple[FixedPID, FixedPID]:
    """The controllers of both loops: the translation law of ``config`` and the hand rotation PID, at period
    ``ts`` [s] (None: the config's)."""
    c = MinTimeConfig() if config is None else config
    period = c.ts if ts is None else ts
    return (FixedPID(FixedPIDConfig(c.kp, 0.0, 0.0, ts=period, u_limit=c.u_limit)),
            FixedPID(FixedPIDConfig(*HAND_R, ts=period)))  # fmt: skip


def min_time_settings(settings: LoopSettings, learning: MapLearning = MIN_TIME_LEARNING) -> LoopSettings:
    """``settings`` with its phase allocator identifying the map (``learning``) and the motors' lag
    (``identify_motors``); the min-time law needs a phase allocator."""
    if not isinstance(settings.allocation, PhaseAllocator):
        raise ParameterError(
            f"the min-time controller allocates through the phase map; got allocation "
            f"{type(settings.allocation).__name__}; allowed: PhaseAllocator"
        )
    alloc = dataclasses.replace(settings.allocation, learning=learning, identify_motors=True)
    return dataclasses.replace(settings, allocation=alloc)
