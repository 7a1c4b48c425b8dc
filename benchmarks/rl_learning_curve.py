"""A learning curve on the Gymnasium environment: PPO (Stable-Baselines3, default settings) on the default task,
with the task-scaled observation, against the baseline policy (stickslip.envs.baseline.MapPolicy) and a random
policy. Needs the ``sb3`` extra (and PyTorch; on a CPU-only machine its CPU build first).

    python benchmarks/rl_learning_curve.py                      # 200 000 steps, evaluated every 20 000
    python benchmarks/rl_learning_curve.py --steps 50000 --every 10000 --episodes 10 --seed 1

Each evaluation runs ``--episodes`` episodes of a separate environment seeded 10 000, 10 001, … (random goals
and motor angles, deterministic actions) and prints the success rate, the mean return and the mean episode
length [s]. The training environment is seeded with ``--seed``; PPO's own seed too.
"""

from __future__ import annotations

import argparse
import time

import gymnasium as gym
import numpy as np

import stickslip.envs  # noqa: F401  (registers the environment)
from stickslip.envs import ENV_ID
from stickslip.envs.baseline import MapPolicy


def evaluate(env: gym.Env, act, episodes: int, reset=None) -> tuple[float, float, float]:  # type: ignore[no-untyped-def]
    """Success rate, mean return and mean length [s] of ``episodes`` episodes of ``act(obs)``."""
    wins, returns, lengths = 0, [], []
    for i in range(episodes):
        obs, info = env.reset(seed=10_000 + i)
        if reset is not None:
            reset()
        total = 0.0
        while True:
            obs, reward, terminated, truncated, info = env.step(act(obs))
            total += float(reward)
            if terminated or truncated:
                break
        wins += bool(info["is_success"])
        returns.append(total)
        lengths.append(info["t"])
    return wins / episodes, float(np.mean(returns)), float(np.mean(lengths))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=200_000)
    ap.add_argument("--every", type=int, default=20_000)
    ap.add_argument("--episodes", type=int, default=20)
    ap.add_argument("--seed", type=int, default=0)
    a = ap.parse_args()
    from stable_baselines3 import PPO

    evaluation = gym.make(ENV_ID, observation="task")
    baseline = MapPolicy(evaluation)
    rate, ret, length = evaluate(evaluation, baseline, a.episodes, baseline.reset)
    print(f"baseline MapPolicy: success {rate:.0%}, return {ret:.1f}, length {length:.2f} s", flush=True)
    rng = np.random.default_rng(a.seed)
    rate, ret, length = evaluate(evaluation, lambda obs: rng.uniform(-1, 1, 2).astype(np.float32), a.episodes)
    print(f"random actions:     success {rate:.0%}, return {ret:.1f}, length {length:.2f} s", flush=True)
    train = gym.make(ENV_ID, observation="task")
    train.reset(seed=a.seed)
    model = PPO("MlpPolicy", train, seed=a.seed, verbose=0, device="cpu")
    t0 = time.perf_counter()
    for done in range(a.every, a.steps + 1, a.every):
        model.learn(a.every, reset_num_timesteps=False)
        rate, ret, length = evaluate(evaluation, lambda obs: model.predict(obs, deterministic=True)[0],
                                     a.episodes)  # fmt: skip
        print(f"PPO after {done:>7} steps: success {rate:.0%}, return {ret:.1f}, length {length:.2f} s "
              f"({time.perf_counter() - t0:.0f} s of training)", flush=True)  # fmt: skip


if __name__ == "__main__":
    main()
