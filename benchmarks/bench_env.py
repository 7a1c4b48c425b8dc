"""Speed of the Gymnasium environment (extra ``rl``): steps per second, and what of it is the plant.

    python benchmarks/bench_env.py [--steps 3000]

Measures on one core, after a warm-up episode: (1) ``StickSlipEnv.step`` with random actions, the environment
alone; (2) the same through ``gymnasium.make`` (its order-enforcing and passive-checker wrappers); (3) the
plant's share: ``loop.plant_advance`` alone, one controller period (1000 plant steps at the defaults) per call.
"""

from __future__ import annotations

import argparse
import time

import numpy as np


def steps_per_second(env, n: int, seed: int = 0) -> float:
    rng = np.random.default_rng(seed)
    actions = rng.uniform(-1, 1, (n, 2)).astype(np.float32)
    env.reset(seed=seed)
    t0 = time.perf_counter()
    for a in actions:
        _, _, term, trunc, _ = env.step(a)
        if term or trunc:
            env.reset()
    return n / (time.perf_counter() - t0)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=3000)
    args = ap.parse_args()
    import gymnasium as gym

    from stickslip.control.kernel import plant_advance
    from stickslip.envs import ENV_ID, StickSlipEnv

    raw = StickSlipEnv()
    steps_per_second(raw, 200)  # warm-up (compile or cache load)
    made = gym.make(ENV_ID)
    steps_per_second(made, 200)
    r_raw = max(steps_per_second(raw, args.steps, s) for s in range(3))
    r_made = max(steps_per_second(made, args.steps, s) for s in range(3))
    raw.reset(seed=0)
    pb, p, f, e = raw._plant, raw._p, raw._filt, raw._enc
    plant_advance(pb, p, f, e, 3.0, -3.0)
    r_plant = 0.0
    for _ in range(3):
        t0 = time.perf_counter()
        for _ in range(args.steps):
            plant_advance(pb, p, f, e, 3.0, -3.0)
        r_plant = max(r_plant, args.steps / (time.perf_counter() - t0))
    print(f"StickSlipEnv.step:           {r_raw:8.0f} steps/s ({raw.n_sub} plant steps each)")
    print(f"through gymnasium.make:      {r_made:8.0f} steps/s")
    ns = 1e9 / (r_plant * raw.n_sub)
    print(f"plant_advance alone:         {r_plant:8.0f} periods/s ({ns:.1f} ns per plant step, filter included)")


if __name__ == "__main__":
    main()
