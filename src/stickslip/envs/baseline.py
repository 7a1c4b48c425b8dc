"""A baseline policy for :class:`~stickslip.envs.robot_env.StickSlipEnv`: the project's phase allocation driven by
two saturated proportional laws, from the nominal robot's phase map. What a learned policy has to beat.

    import gymnasium as gym
    import stickslip.envs
    from stickslip.envs.baseline import MapPolicy

    env = gym.make("stickslip/StickSlip-v0")
    policy = MapPolicy(env)
    obs, info = env.reset(seed=0)
    policy.reset()
    while True:
        obs, reward, terminated, truncated, info = env.step(policy(obs))
        if terminated or truncated:
            break

Each step, from the observation alone: the errors e_x = x_d − x and e_φ = φ_d − φ give the demands
u_t = clip(e_x / ``reach_x``, ±1) and u_r = clip(e_φ / ``reach_phi``, ±1) (full speed beyond ``reach_x`` =
2 mm and ``reach_phi`` = 0.03 rad); :func:`stickslip.control.allocation.allocate` turns them into the two
voltages with the phase map: it picks the (spin, |V|, ψ) entry nearest to the demands, steers the motors'
relation to its ψ with a small speed difference, and stops the motors when both demands are small. The motors'
angles come from the observed cos/sin of the two relations (θ_d = (ψ₊ + ψ₋)/2, θ_e = (ψ₋ − ψ₊)/2: the
allocation uses only ψ₊ = θ_d − θ_e and ψ₋ = θ_d + θ_e, so the ambiguity of π in each angle does not matter).
It knows the nominal robot only (``params``, by default the environment's), like the benchmark's controllers.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from numpy.typing import NDArray

from stickslip.common.validation import ParameterError, check_real
from stickslip.control.allocation import PhaseAllocator, allocate
from stickslip.control.measurement import EncoderBlock
from stickslip.robot.params import RobotParams

__all__ = ["MapPolicy"]


class MapPolicy:
    """The phase allocation with saturated proportional demands (module docstring) for a ``StickSlipEnv``.

    Args:
        env: the environment (or a Gymnasium wrapper of it): its controller period, voltage limit, observation
            units and, unless ``params`` is given, its nominal robot.
        params: the robot whose phase map the allocation uses (default: the environment's ``params``, before any
            randomisation).
        reach_x: translation error [m] from which the policy asks for full speed; reach_phi: the same for the
            yaw error [rad].
        allocator: the allocation's settings (default ``PhaseAllocator()``, the closed loop's).

    Call :meth:`reset` at the start of each episode (the allocation remembers the entry it holds).
    """

    def __init__(self, env: Any, *, params: RobotParams | None = None, reach_x: float = 2e-3,
                 reach_phi: float = 0.03, allocator: PhaseAllocator | None = None) -> None:  # fmt: skip
        base = getattr(env, "unwrapped", env)
        if not hasattr(base, "to_si") or not hasattr(base, "ts"):
            raise ParameterError(f"MapPolicy env = {env!r}; allowed: a StickSlipEnv or a wrapper of one")
        self.env = base
        self.params = base.params if params is None else params
        if not isinstance(self.params, RobotParams):
            raise ParameterError(f"MapPolicy params must be a RobotParams, got {type(self.params).__name__}")
        self.reach_x = check_real("MapPolicy reach_x", reach_x, low=0.0, low_open=True, high=1.0)
        self.reach_phi = check_real("MapPolicy reach_phi", reach_phi, low=0.0, low_open=True, high=10.0)
        self.allocator = PhaseAllocator() if allocator is None else allocator
        if not isinstance(self.allocator, PhaseAllocator):
            raise ParameterError(f"MapPolicy allocator = {allocator!r}; allowed: a PhaseAllocator")
        self.reset()

    def reset(self) -> None:
        """Forget the previous episode (a fresh allocation and motor estimate)."""
        self._block = self.allocator.block(self.params, self.env.v_limit)
        self._enc = EncoderBlock(0, np.zeros(7))

    def __call__(self, obs: Any) -> NDArray[np.float32]:
        """The action (V_e, V_d as fractions of the environment's ``v_limit``) for observation ``obs``."""
        o = self.env.to_si(obs)
        psi_equal, psi_opposite = math.atan2(o[9], o[8]), math.atan2(o[11], o[10])
        m = self._enc.mem
        m[0], m[1] = 0.5 * (psi_opposite - psi_equal), 0.5 * (psi_equal + psi_opposite)  # θ_e, θ_d
        m[2], m[3], m[4], m[5], m[6] = o[6], o[7], o[2], o[3], o[1]  # ω_e, ω_d, X, Y, φ
        u_t = min(1.0, max(-1.0, (o[12] - o[0]) / self.reach_x))
        u_r = min(1.0, max(-1.0, (o[13] - o[1]) / self.reach_phi))
        v_e, v_d = allocate(self._block, u_t, u_r, 1.0, 1.0, self._enc, self.env.ts)
        return np.array([v_e, v_d], dtype=np.float32) / np.float32(self.env.v_limit)
