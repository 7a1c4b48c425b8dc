"""Reinforcement-learning environments of the robot (extra ``stickslip[rl]``: Gymnasium).

Importing this package registers :data:`ENV_ID` with Gymnasium, so either of these works::

    import gymnasium as gym
    env = gym.make("stickslip.envs:stickslip/StickSlip-v0")     # imports this package first

    import stickslip.envs
    env = gym.make(stickslip.envs.ENV_ID, horizon=10.0)

The environment itself is :class:`stickslip.envs.robot_env.StickSlipEnv` (its docstring is the datasheet).
"""

from __future__ import annotations

try:
    import gymnasium
except ImportError as err:  # pragma: no cover - exercised only without the extra
    raise ImportError(
        "stickslip.envs needs Gymnasium, which is not installed; install the extra: pip install 'stickslip[rl]'"
    ) from err

from stickslip.envs.robot_env import StickSlipEnv

__all__ = ["ENV_ID", "StickSlipEnv"]

ENV_ID = "stickslip/StickSlip-v0"
"""The Gymnasium id of :class:`StickSlipEnv` (keyword arguments of ``gymnasium.make`` go to its constructor)."""

if ENV_ID not in gymnasium.registry:
    gymnasium.register(id=ENV_ID, entry_point="stickslip.envs.robot_env:StickSlipEnv")
