"""The environment's task-scaled observation and its baseline policy (MapPolicy): the default task is solved,
on the robot the policy knows, from the observation alone."""

import warnings

import numpy as np
import pytest

gym = pytest.importorskip("gymnasium")

from gymnasium.utils.env_checker import check_env  # noqa: E402

from stickslip import ParameterError  # noqa: E402
from stickslip.envs import ENV_ID, StickSlipEnv  # noqa: E402
from stickslip.envs.baseline import MapPolicy  # noqa: E402


def _episode(env, policy, seed):  # type: ignore[no-untyped-def]
    obs, info = env.reset(seed=seed)
    policy.reset()
    while True:
        obs, _, terminated, truncated, info = env.step(policy(obs))
        if terminated or truncated:
            return info


@pytest.mark.parametrize("observation", ["si", "task"])
def test_the_baseline_solves_the_default_task(observation: str) -> None:
    """Random goals (±20 mm, ±0.1 rad) and random motor angles, 10 seeded episodes: at least 9 reach the goal
    at rest (measured: 50 of 50 in either unit, within 0.6-3.7 s)."""
    env = gym.make(ENV_ID, observation=observation)
    policy = MapPolicy(env)
    ends = [_episode(env, policy, seed) for seed in range(10)]
    assert sum(e["is_success"] for e in ends) >= 9, [(e["t"], e["e_x"], e["e_phi"]) for e in ends]
    assert max(e["t"] for e in ends if e["is_success"]) < 10.0


def test_task_units_are_the_si_observation_over_the_tasks_scale() -> None:
    si, task = StickSlipEnv(), StickSlipEnv(observation="task")
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        check_env(gym.make(ENV_ID, observation="task").unwrapped)
    a, _ = si.reset(seed=3)
    b, _ = task.reset(seed=3)
    rng = np.random.default_rng(0)
    for _ in range(40):
        act = rng.uniform(-1, 1, 2).astype(np.float32)
        a, *_ = si.step(act)
        b, *_ = task.step(act)
    np.testing.assert_allclose(task.to_si(b), a, rtol=1e-6, atol=1e-12)
    assert np.all(np.abs(b[[0, 1, 2, 3, 12, 13]]) <= 1.0)  # positions and goals within the goal ranges' scale
    assert task.obs_scale[0] == 0.02 and task.obs_scale[1] == 0.1
    assert task.obs_scale[6] == pytest.approx(154.76, abs=0.01)
    np.testing.assert_allclose(task.observation_space.high * task.obs_scale, si.observation_space.high, rtol=1e-6)


def test_bad_observation_and_policy_arguments_are_refused() -> None:
    with pytest.raises(ParameterError, match=r"StickSlipEnv observation = 'mm'; allowed: 'si' .* or 'task'"):
        StickSlipEnv(observation="mm")
    with pytest.raises(ParameterError, match="MapPolicy env = 3; allowed: a StickSlipEnv"):
        MapPolicy(3)
    with pytest.raises(ParameterError, match="MapPolicy reach_x = 0"):
        MapPolicy(StickSlipEnv(), reach_x=0)
