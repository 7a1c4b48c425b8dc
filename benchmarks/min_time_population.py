"""The min-time controller and the identified design over a population: each robot on the benchmark's held-out
task, against its limit.

    python benchmarks/min_time_population.py                        # the benchmark's 64 test robots (seed 0)
    python benchmarks/min_time_population.py --seed 1 --robots 16   # the population the settings were chosen on
    python benchmarks/min_time_population.py --seed 5 --robots 32 --wide   # wider ranges, never seen

Rows, IAE over the limit IAE (one run per robot; the neural designs with seed 0):
- ``neural``: the default design allocating from the nominal map (the benchmark's setting);
- ``identified``: the neural design on the allocator that identifies the map, the speed and the motors' lag
  (:func:`stickslip.control.design.identified_design`);
- ``min-time``: the min-time controller (:mod:`stickslip.control.min_time`) from the nominal map, identified
  online, with exploration;
- ``... + off``: the same with motors off a candidate of the allocator's choice (``off_choice``);
- ``min-time, own map``: the same law allocating from the robot's own map with its own reach (the gain scaled by
  its true top speed) and the motors' lag identified: what a perfect map identification would give (a ceiling,
  not a competitor).
Then the median, mean and worst over the robots, how many are over 2× and how many diverged. The robots' maps
come from the map cache (computed once, ~6 s each on one core).
"""

from __future__ import annotations

import argparse
import dataclasses
from concurrent.futures import ProcessPoolExecutor
from typing import Any

import numpy as np

from stickslip.control.min_time import MinTimeConfig, min_time_pair, min_time_settings
from stickslip.robot.limits import robot_limits
from stickslip.robot.maps import cached_phase_map
from stickslip.robot.params import RobotParams
from stickslip.studies import protocol as bm

TS = 0.01
WIDE = {"mu": (0.1, 0.5), "mass": (0.6, 1.4), "k": (8e3, 1.5e5)}
ROWS = ("neural", "identified", "min-time", "min-time + off", "min-time, own map", "min-time, own map + off")


def _one(job: tuple[str, RobotParams]) -> tuple[float, bool]:
    row, robot = job
    nominal = RobotParams()
    nom_map = bm.nominal_map(nominal)
    base = bm.settings_for(nom_map, nominal, TS)
    design = bm.default_design()
    if row in ("neural", "identified"):
        design, pair = bm.neural_pair(row, 0, TS)
        settings = base
    elif "own map" in row:  # the robot's own map and reach, the law's gain scaled by its true top speed
        own = cached_phase_map(robot)
        lim, lim_nom = robot_limits(own), robot_limits(nom_map)
        alloc = dataclasses.replace(base.allocation, phase_map=own, max_yaw=min(lim_nom.top_yaw, lim.top_yaw),
                                    off_choice=row.endswith("off"), identify_motors=True)  # fmt: skip
        settings = dataclasses.replace(base, allocation=alloc)
        pair = min_time_pair(MinTimeConfig(reach=lim.top_speed), ts=TS)
    else:
        alloc = dataclasses.replace(base.allocation, off_choice=row.endswith("off"))
        settings = min_time_settings(dataclasses.replace(base, allocation=alloc))
        pair = min_time_pair(ts=TS)
    s = bm.run_condition(0, robot, pair, design, settings)
    bound, _ = bm.limit_score(0, robot, bm.TEST_T_END, TS)
    return s.iae / bound, s.diverged


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--robots", type=int, default=64, help="robots drawn (1-256)")
    ap.add_argument("--seed", type=int, default=0, help="population seed (0: the benchmark's test robots)")
    ap.add_argument("--wide", action="store_true", help=f"wider ranges than the benchmark's: {WIDE}")
    ap.add_argument("--workers", type=int, default=2, help="processes")
    a = ap.parse_args()
    if not 1 <= a.robots <= 256:
        ap.error(f"--robots {a.robots}: allowed 1 … 256")
    pop = bm.Population(**WIDE) if a.wide else bm.Population()  # type: ignore[arg-type]
    robots = pop.draw(a.robots, a.seed, RobotParams())
    jobs = [(row, r) for row in ROWS for r in robots]
    with ProcessPoolExecutor(a.workers) as ex:
        out: list[Any] = list(ex.map(_one, jobs, chunksize=4))
    print(f"{a.robots} robots, population seed {a.seed}{' (wide ranges)' if a.wide else ''}: IAE / limit IAE")
    print(f"{'row':26s} {'median':>7s} {'mean':>6s} {'worst':>6s} {'over 2x':>8s} {'diverged':>9s}")
    for i, row in enumerate(ROWS):
        part = out[i * len(robots) : (i + 1) * len(robots)]
        r = np.array([p[0] for p in part])
        fin = r[np.isfinite(r)]
        print(
            f"{row:26s} {np.median(r):7.2f} {np.mean(fin):6.2f} {np.max(fin):6.2f} {int((r > 2).sum()):8d} "
            f"{sum(p[1] for p in part):9d}"
        )


if __name__ == "__main__":
    main()
