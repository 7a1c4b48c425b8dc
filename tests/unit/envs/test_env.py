"""The Gymnasium environment (extra ``rl``): API checker, seeded determinism, the plant it runs, its episode
ends and the refusal of bad arguments."""

import re
import warnings

import numpy as np
import pytest

gym = pytest.importorskip("gymnasium")

from gymnasium.utils.env_checker import check_env  # noqa: E402

from stickslip import ParameterError, RobotParams, simulate  # noqa: E402
from stickslip.envs import ENV_ID, StickSlipEnv  # noqa: E402


def rollout(env, seed, n=60, action_seed=7):
    """Observations, rewards and flags of ``n`` random-action steps after ``reset(seed=seed)``."""
    rng = np.random.default_rng(action_seed)
    obs, _ = env.reset(seed=seed)
    out = [obs]
    rewards = []
    for _ in range(n):
        obs, r, term, trunc, _ = env.step(rng.uniform(-1, 1, 2).astype(np.float32))
        out.append(obs)
        rewards.append((r, term, trunc))
        if term or trunc:
            break
    return np.array(out), rewards


def test_check_env_passes_without_warnings():
    env = gym.make(ENV_ID)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        check_env(env.unwrapped)
    assert env.observation_space.dtype == np.float32 and env.action_space.dtype == np.float32
    assert env.observation_space.shape == (14,) and env.action_space.shape == (2,)


def test_rgb_array_frames_show_the_robot_moving_and_pass_the_checker():
    env = gym.make(ENV_ID, render_mode="rgb_array")  # as Stable-Baselines3 and RecordVideo ask for it
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        check_env(env.unwrapped)
    env.reset(seed=0, options={"goal": (0.01, 0.0)})
    first = env.render()
    for _ in range(100):
        env.step(np.array([1.0, -1.0], dtype=np.float32))
    later = env.render()
    assert first.shape == later.shape == (240, 320, 3) and first.dtype == np.uint8
    assert np.count_nonzero(np.any(first != later, axis=2)) > 50  # the robot (and the clock) moved
    assert StickSlipEnv().render() is None  # no render mode: no frames
    assert "rgb_array" in StickSlipEnv.metadata["render_modes"] and StickSlipEnv.metadata["render_fps"] > 0


@pytest.mark.parametrize(
    "kwargs",
    [
        {"params": RobotParams(tau_m=0.02, mismatch=0.05, motor_gain=1.2)},
        {"randomize": {"mu": (0.1, 0.5), "M": (6e-3, 9e-3)}, "ts": 5e-3, "random_phases": False},
    ],
)
def test_check_env_passes_for_other_robots_and_randomisation(kwargs):
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        check_env(StickSlipEnv(**kwargs), skip_render_check=True)


def test_make_by_module_path_and_kwargs():
    env = gym.make("stickslip.envs:stickslip/StickSlip-v0", horizon=0.05)
    env.reset(seed=0)
    steps = 0
    while True:
        _, _, term, trunc, _ = env.step(env.action_space.sample())
        steps += 1
        if term or trunc:
            break
    assert trunc and not term and steps == 5


def test_same_seed_same_rollout_bit_for_bit_and_different_seeds_differ():
    a_obs, a_rew = rollout(StickSlipEnv(randomize={"mu": (0.25, 0.45)}), seed=3)
    b_obs, b_rew = rollout(StickSlipEnv(randomize={"mu": (0.25, 0.45)}), seed=3)
    assert np.array_equal(a_obs, b_obs) and a_rew == b_rew
    c_obs, _ = rollout(StickSlipEnv(randomize={"mu": (0.25, 0.45)}), seed=4)
    assert not np.array_equal(a_obs[0], c_obs[0])  # another goal, other motor angles
    assert not np.array_equal(a_obs[-1], c_obs[-1])


def test_reset_reseeds_and_randomises_mu_within_its_range():
    env = StickSlipEnv(randomize={"mu": (0.25, 0.45)})
    mus = []
    for seed in range(6):
        _, info = env.reset(seed=seed)
        mus.append(env.episode_params.mu)
        assert info["params"]["mu"] == env.episode_params.mu
    assert all(0.25 <= m <= 0.45 for m in mus) and len(set(mus)) == 6
    env.reset(seed=2)
    assert env.episode_params.mu == mus[2]


def test_the_env_runs_the_compiled_plant_bit_for_bit():
    """100 steps of (1, -1) from angles (0, 0) are 1 s of simulate(voltages=(3, -3)): the same plant code."""
    env = StickSlipEnv(random_phases=False)
    env.reset(seed=0)
    for _ in range(100):
        obs, *_ = env.step(np.array([1.0, -1.0], dtype=np.float32))
    ref = simulate(RobotParams(), voltages=(3.0, -3.0), t_end=1.0)
    assert np.array_equal(env.state[:14], ref.final_state[:14])
    # and the filtered x moves at the plant's 3.42 mm/s (plant.md T6) after the start-up
    assert 3.42e-3 * 0.9 < obs[4] < 3.42e-3 * 1.1


def test_action_is_clipped_to_the_unit_box():
    e1, e2 = StickSlipEnv(), StickSlipEnv()
    e1.reset(seed=5)
    e2.reset(seed=5)
    for _ in range(10):
        o1, r1, *_, i1 = e1.step([7.0, -2.5])
        o2, r2, *_ = e2.step([1.0, -1.0])
    assert np.array_equal(o1, o2) and r1 == r2
    assert (i1["V_e"], i1["V_d"]) == (3.0, -3.0)
    with pytest.raises(ParameterError, match="action"):
        e1.step([np.nan, 0.0])
    with pytest.raises(ParameterError, match="action"):
        e1.step([1.0, 0.0, 0.0])


@pytest.mark.parametrize(
    ("action", "what"),
    [(np.zeros((2, 1)), "shape (2, 1)"), (np.zeros((1, 2)), "shape (1, 2)"), (["1", "0"], "dtype <U1"),
     ("ab", "dtype <U2"), ([True, False], "dtype bool"), (0.5, "shape ()"), ([[0.1, 0.2]], "shape (1, 2)"),
     ({"a": 1}, "dtype object")],
)  # fmt: skip
def test_an_action_of_another_shape_or_kind_is_refused_not_reshaped_or_converted(action, what):
    env = StickSlipEnv()
    env.reset(seed=0)
    pattern = rf"StickSlipEnv action = .*\({re.escape(what)}\); allowed: 2 finite"
    with pytest.raises(ParameterError, match=pattern) as err:
        env.step(action)
    assert "\n" not in str(err.value)
    env.step(np.array([0.5, -0.5], dtype=np.float32))  # SB3's kind of action
    env.step((1, -1))


def test_stepping_after_the_episode_ended_warns_and_reset_clears_it():
    env = StickSlipEnv()
    env.reset(seed=0, options={"goal": (0.0, 0.0)})
    assert env.step([0.0, 0.0])[2]  # terminated
    with pytest.warns(UserWarning, match="after the episode ended"):
        env.step([0.0, 0.0])
    env.reset(seed=0)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        env.step([0.0, 0.0])


def test_goal_reached_at_rest_terminates_with_success():
    env = StickSlipEnv()
    env.reset(seed=0, options={"goal": (0.0, 0.0)})
    _, r, term, trunc, info = env.step([0.0, 0.0])
    assert term and not trunc and info["is_success"] and r == 0.0
    # a goal away from the robot: not reached while the motors are off
    env.reset(seed=0, options={"goal": (0.01, 0.0)})
    _, r, term, _, info = env.step([0.0, 0.0])
    assert not term and r == pytest.approx(-1.0) and info["e_x"] == pytest.approx(0.01)


def test_reward_penalises_effort():
    env = StickSlipEnv(effort_weight=0.5)
    env.reset(seed=0, options={"goal": (0.0, 0.0), "phases": (0.0, np.pi)})
    _, r, *_ = env.step([1.0, 1.0])  # equal spin at relation pi: hardly moves in one period
    assert -0.5 * 1.01 < r < -0.5 * 0.5 * 2  # the effort, 0.5 (1 + 1) / 2, and a small distance


def test_observation_lies_in_its_space_over_an_episode():
    env = StickSlipEnv(params=RobotParams(mu=0.1), horizon=2.0)
    obs_all, _ = rollout(env, seed=11, n=200)
    assert all(env.observation_space.contains(o) for o in obs_all)


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"ts": 1.5e-5}, r"ts = 1.5e-05; allowed: a whole multiple of dt"),
        ({"dt": -1.0}, r"dt = -1.0 is out of range"),
        ({"horizon": 0.0}, r"horizon = 0.0 is out of range"),
        ({"v_limit": 5.0}, r"v_limit = 5.0 is out of range; allowed: a finite number > 0 and <= 3"),
        ({"goal_x": (0.02, -0.02)}, r"goal_x = \(0.02, -0.02\); allowed: low <= high"),
        ({"goal_x": 0.02}, r"goal_x = 0.02; allowed: a pair"),
        ({"x_tol": 0.0}, r"x_tol = 0.0 is out of range"),
        ({"randomize": {"friction": (0.1, 0.2)}}, r"unknown RobotParams field 'friction'"),
        ({"randomize": {"mu": (-0.1, 0.2)}}, r"randomize\['mu'\] = \(-0.1, 0.2\): RobotParams.mu = -0.1"),
        ({"randomize": {"k": (1e4, 1e9)}}, r"k = 1e9 makes the plant step"),
        ({"params": {"mu": 0.2}}, r"params must be a RobotParams"),
        ({"render_mode": "human"}, r"render_mode = 'human'; allowed: None or 'rgb_array'"),
        ({"random_phases": 1}, r"random_phases = 1; allowed: True or False"),
    ],
)
def test_bad_constructor_arguments_are_refused_in_one_line(kwargs, match):
    with pytest.raises(ParameterError, match=match) as err:
        StickSlipEnv(**kwargs)
    assert "\n" not in str(err.value)


def test_bad_reset_options_are_refused():
    env = StickSlipEnv()
    with pytest.raises(ParameterError, match="allowed: 'goal', 'phases'"):
        env.reset(seed=0, options={"gaol": (0.0, 0.0)})
    with pytest.raises(ParameterError, match=r"goal x_d = 0\.5 is out of range"):
        env.reset(seed=0, options={"goal": (0.5, 0.0)})
    with pytest.raises(RuntimeError, match="before reset"):
        StickSlipEnv().step([0.0, 0.0])


def test_a_scripted_translation_policy_solves_the_task():
    """Full ±3 V translation (plant.md §1.6) until within 0.2 mm, then motors off: 5 mm at 3.42 mm/s (T6) is
    1.46 s; the episode ends with success once the filtered robot is at rest (measured 1.57 s)."""
    env = StickSlipEnv(random_phases=False)
    obs, _ = env.reset(seed=0, options={"goal": (0.005, 0.0)})
    for _ in range(env.max_steps):
        e_x = obs[12] - obs[0]
        action = np.sign(e_x) * np.array([1.0, -1.0]) if abs(e_x) > 2e-4 else np.zeros(2)
        obs, _, term, trunc, info = env.step(action)
        if term or trunc:
            break
    assert term and info["is_success"] and 1.46 < info["t"] < 1.8
    assert abs(info["e_x"]) <= env.x_tol
