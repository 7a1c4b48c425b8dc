"""Where a controller that knows the robot's own map loses against the robot's limit: the excess IAE of each
step of the held-out staircase over the limit response's, divided by the step's size, an equivalent dead time.

    python benchmarks/limit_dead_time.py                  # the 16 robots the min-time settings were chosen on
    python benchmarks/limit_dead_time.py --seed 0 --robots 64   # the benchmark's test robots

For each robot (population seed ``--seed``): the min-time law (:mod:`stickslip.control.min_time`) allocating
from the robot's own phase map with its own top speed and the motors' lag identified (the ceiling row of
``min_time_population.py``), on the benchmark's held-out 20 s staircase. Printed per robot, sorted by top speed:
the IAE over the limit IAE, and the median over the staircase's steps of (IAE of the step − limit IAE of the
step) / |step|: the time the robot would have to stand still at each step, moving at its top speed otherwise,
to lose as much. A dead time d costs d·E per step of size E, while the limit IAE of that step is E² / (2 v̂):
the same dead time weighs more on a faster robot.
"""

from __future__ import annotations

import argparse
import dataclasses
import itertools
from concurrent.futures import ProcessPoolExecutor

import numpy as np
from scipy.integrate import trapezoid

from stickslip.control.min_time import MinTimeConfig, min_time_pair
from stickslip.robot.limits import limit_response, robot_limits
from stickslip.robot.maps import cached_phase_map
from stickslip.robot.params import RobotParams
from stickslip.studies import protocol as bm

TS = 0.01


def _one(robot: RobotParams) -> tuple[float, float, float]:
    """(top speed [m/s], IAE / limit IAE, median equivalent dead time [s]) of ``robot``."""
    nominal = RobotParams()
    nom_map = bm.nominal_map(nominal)
    base = bm.settings_for(nom_map, nominal, TS)
    own = cached_phase_map(robot)
    lim, lim_nom = robot_limits(own), robot_limits(nom_map)
    alloc = dataclasses.replace(base.allocation, phase_map=own, max_yaw=min(lim_nom.top_yaw, lim.top_yaw),
                                identify_motors=True)  # fmt: skip
    settings = dataclasses.replace(base, allocation=alloc)
    pair = min_time_pair(MinTimeConfig(reach=lim.top_speed), ts=TS)
    x_d = bm._reference(bm.TEST_T_END, TS)
    res, _ = bm.run_schedule(bm.schedule(0, robot, x_d.size), x_d, np.zeros_like(x_d), pair, bm.default_design(),
                             settings)  # fmt: skip
    t = np.arange(x_d.size) * TS
    limit = limit_response(x_d, t, lim.forward, lim.backward, 0.0)
    n = min(res.n, x_d.size)
    err, err_lim = np.abs(x_d[:n] - res["x"][:n]), np.abs(x_d[:n] - limit[:n])
    ratio = trapezoid(err, t[:n]) / trapezoid(err_lim, t[:n])
    edges = [0, *(np.flatnonzero(np.diff(x_d[:n]) != 0) + 1), n]
    dead = []
    for a, b in itertools.pairwise(edges):
        step = abs(x_d[a] - (x_d[a - 1] if a else 0.0))
        dead.append((trapezoid(err[a:b], t[a:b]) - trapezoid(err_lim[a:b], t[a:b])) / step)
    return lim.top_speed, float(ratio), float(np.median(dead))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--robots", type=int, default=16, help="robots drawn (1-256)")
    ap.add_argument(
        "--seed", type=int, default=1, help="population seed (1: the training robots; 0: the test robots)"
    )
    ap.add_argument("--workers", type=int, default=2, help="processes")
    a = ap.parse_args()
    if not 1 <= a.robots <= 256:
        ap.error(f"--robots {a.robots}: allowed 1 … 256")
    robots = bm.Population().draw(a.robots, a.seed, RobotParams())
    with ProcessPoolExecutor(a.workers) as ex:
        rows = sorted(ex.map(_one, robots))
    print(f"{a.robots} robots, population seed {a.seed}: min-time law on the robot's own map")
    print(f"{'top speed [mm/s]':>17s} {'IAE / limit':>12s} {'dead time [s]':>14s}")
    for speed, ratio, dead in rows:
        print(f"{speed * 1e3:17.2f} {ratio:12.2f} {dead:14.3f}")
    d = np.array([r[2] for r in rows])
    print(f"dead time median {np.median(d):.3f} s, range {d.min():.3f} … {d.max():.3f} s")


if __name__ == "__main__":
    main()
