"""The real client: Stable-Baselines3's quick start on the environment, with no workaround (it asks for
render_mode="rgb_array" and vectorises the environment by its registered id)."""

import os

import pytest

pytestmark = pytest.mark.integration

if os.environ.get("STICKSLIP_REQUIRE_SB3"):
    import stable_baselines3  # noqa: F401  (CI installs it: a missing one is a failure there, not a skip)
sb3 = pytest.importorskip("stable_baselines3")


def test_ppo_learns_a_few_hundred_steps_on_the_registered_environment():
    from stable_baselines3 import PPO
    from stable_baselines3.common.env_util import make_vec_env

    import stickslip.envs  # noqa: F401  (registers stickslip/StickSlip-v0)

    venv = make_vec_env("stickslip/StickSlip-v0", n_envs=2, seed=0)
    model = PPO("MlpPolicy", venv, n_steps=128, batch_size=64, n_epochs=2, seed=0, verbose=0)
    model.learn(512)
    assert model.num_timesteps >= 512
    obs = venv.reset()
    action, _ = model.predict(obs, deterministic=True)
    assert action.shape == (2, 2)
    frames = venv.get_images()  # what SB3's video recorder reads
    assert len(frames) == 2 and frames[0].shape == (240, 320, 3)
    venv.close()
    PPO("MlpPolicy", "stickslip/StickSlip-v0", n_steps=64, batch_size=32, n_epochs=1, verbose=0).learn(64)
