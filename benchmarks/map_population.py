"""What a robot's own phase map, and the allocator's spin-switch cost, are worth over a population: each robot on
the benchmark's held-out task, against its limit.

    python benchmarks/map_population.py                     # 16 robots of population seed 7 (not the test seed 0)
    python benchmarks/map_population.py --robots 8 --seed 3

Rows per robot, IAE over the limit IAE: the default design (``neural``) and the hand PID allocating from the
nominal map (the benchmark's setting); ``neural`` and fixed P-only controllers (K_p 600 and 2000 V/m) allocating
from the robot's own map with the nominal yaw reach (a perfect map identification with the forward speed scale
found); ``neural`` from the nominal map with a higher spin-switch cost (``switch_weight`` 0.1). Then the median,
mean and worst over the robots and how many are over 2×. Computes each robot's map once (the map cache).
"""

from __future__ import annotations

import argparse
import dataclasses

import numpy as np

from stickslip.control.design import HAND_T, default_design
from stickslip.robot.limits import robot_limits
from stickslip.robot.maps import cached_phase_map
from stickslip.robot.params import RobotParams
from stickslip.studies import protocol as bm

TS = 0.01


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--robots", type=int, default=16, help="robots drawn from the benchmark's population (1-64)")
    ap.add_argument("--seed", type=int, default=7, help="population seed (the benchmark's test robots are seed 0)")
    a = ap.parse_args()
    if not 1 <= a.robots <= 64:
        ap.error(f"--robots {a.robots}: allowed 1 … 64")
    nominal = RobotParams()
    robots = bm.Population().draw(a.robots, a.seed, nominal)
    x_d = bm._reference(bm.TEST_T_END, TS)
    lim_nom = robot_limits(bm.nominal_map(nominal))
    r_nom = max(lim_nom.yaw_ccw, lim_nom.yaw_cw)
    base = bm.settings_for(bm.nominal_map(nominal), nominal, TS)

    def neural():  # type: ignore[no-untyped-def]
        return bm.neural_pair("neural", 0, TS)  # fresh controllers for every run: they learn

    def fixed(gains):  # type: ignore[no-untyped-def]
        return lambda: (default_design(), bm.fixed_pair(gains, TS))

    rows: dict[str, list[float]] = {}
    print(f"{'robot':>5s} {'mu':>5s} {'k N/m':>7s} {'M g':>5s} {'top mm/s':>8s}  IAE / limit IAE")
    for i, robot in enumerate(robots):
        bound, _ = bm.limit_score(0, robot, bm.TEST_T_END, TS)
        own = cached_phase_map(robot)
        lim = robot_limits(own)
        r_own = min(r_nom, max(lim.yaw_ccw, lim.yaw_cw))  # the nominal yaw reach, or all this robot has
        own_alloc = dataclasses.replace(base.allocation, phase_map=own, max_yaw=r_own)
        own_set = dataclasses.replace(base, allocation=own_alloc)
        switch = dataclasses.replace(base, allocation=dataclasses.replace(base.allocation, switch_weight=0.1))
        runs = {
            "neural, nominal map": (neural, base),
            "hand PID, nominal map": (fixed(HAND_T), base),
            "neural, own map": (neural, own_set),
            "P 600, own map": (fixed((600.0, 0.0, 0.0)), own_set),
            "P 2000, own map": (fixed((2000.0, 0.0, 0.0)), own_set),
            "neural, switch 0.1": (neural, switch),
        }
        line = []
        for label, (make, settings) in runs.items():
            design, pair = make()
            res, fault = bm.run_schedule(bm.schedule(0, robot, x_d.size), x_d, np.zeros_like(x_d), pair, design,
                                         settings)  # fmt: skip
            ratio = bm.score(res, fault, None).iae / bound
            rows.setdefault(label, []).append(ratio)
            line.append(f"{ratio:.2f}")
        head = f"{i:5d} {robot.mu:5.2f} {robot.k:7.0f} {robot.M * 1e3:5.1f} {lim.forward * 1e3:8.1f}  "
        print(head + " ".join(line), flush=True)
    print()
    for label, values in rows.items():
        v = np.asarray(values)
        print(f"{label:24s} median {np.median(v):.2f}  mean {v.mean():.2f}  worst {v.max():.2f}  "
              f"over 2x {(v > 2).sum()} of {v.size}")  # fmt: skip


if __name__ == "__main__":
    main()
