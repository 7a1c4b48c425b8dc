"""The fastest goto plans of three constant-rate arcs on Table 1's phase map, against turn–drive–turn.

    python benchmarks/goto_plans.py                    # goal (15 mm, 10 mm, heading 0), about 7 min on 2 cores
    python benchmarks/goto_plans.py --x 10 --y 0 --heading 1.57

A plan holds one phase-map entry (its steady forward, lateral and yaw rates) for t1, another for t2, a third
for t3: three arcs (or lines, or turns in place) from (0, 0, 0). The search: the first and last entry among
the entries not dominated in (|forward|, |yaw|) in each quadrant, the middle one among those of them faster
than 0.8 × the top speed; the three times solved by least squares from two starts, kept when the goal pose is
reached within 0.1 µm and 0.1 µrad. Printed: the turn–drive–turn plan's time
(:func:`stickslip.robot.limits.turn_drive_turn_time`), the fastest three-arc plan and its arcs. Steady rates
from the start of each arc: the accelerations are left out, as in the limit IAE.
"""

from __future__ import annotations

import argparse
import math
from concurrent.futures import ProcessPoolExecutor

import numpy as np
from scipy.optimize import least_squares

from stickslip.robot.limits import robot_limits, turn_drive_turn_time
from stickslip.robot.params import RobotParams
from stickslip.studies import protocol as bm


def _modes() -> tuple[np.ndarray, list[int], list[int]]:
    """Every entry's (forward [m/s], lateral [m/s], yaw [rad/s]); the turning and the straight candidates."""
    ds = bm.nominal_map(RobotParams())
    f, l, w = (ds[v].values.ravel() for v in ("forward_speed", "lateral_speed", "yaw_rate"))  # noqa: E741
    top = robot_limits(ds).top_speed
    cand: list[int] = []
    for sf in (1, -1):
        for sw in (1, -1):
            idx = np.flatnonzero((np.sign(f) == sf) & (np.sign(w) == sw))
            for i in idx:
                dom = (np.abs(f[idx]) >= abs(f[i])) & (np.abs(w[idx]) >= abs(w[i]))
                dom &= (np.abs(f[idx]) > abs(f[i])) | (np.abs(w[idx]) > abs(w[i]))
                if not dom.any():
                    cand.append(int(i))
    cand = sorted(set(cand))
    return np.column_stack([f, l, w]), cand, [i for i in cand if abs(f[i]) > 0.8 * top]


def _advance(p: tuple[float, float, float], m: np.ndarray, t: float) -> tuple[float, float, float]:
    """The pose after holding body rates ``m`` for ``t`` [s] from pose ``p``."""
    x, y, ph = p
    vf, vl, om = m
    if abs(om) < 1e-12:
        return (x + (vf * math.cos(ph) - vl * math.sin(ph)) * t, y + (vf * math.sin(ph) + vl * math.cos(ph)) * t,
                ph)  # fmt: skip
    ph2 = ph + om * t
    x2 = x + (vf * (math.sin(ph2) - math.sin(ph)) + vl * (math.cos(ph2) - math.cos(ph))) / om
    y2 = y + (-vf * (math.cos(ph2) - math.cos(ph)) + vl * (math.sin(ph2) - math.sin(ph))) / om
    return x2, y2, ph2


def _residual(ts: np.ndarray, ms: list[np.ndarray], goal: np.ndarray) -> np.ndarray:
    p = (0.0, 0.0, 0.0)
    for m, t in zip(ms, ts, strict=True):
        p = _advance(p, m, float(t))
    e = np.array(p) - goal
    e[2] = math.remainder(e[2], 2 * math.pi)
    return e * np.array([1e3, 1e3, 1.0])


def _best_for(job: tuple[int, np.ndarray, list[int], list[int], np.ndarray]) -> tuple[float, tuple]:
    a, modes, straight, cand, goal = job
    best: tuple[float, tuple] = (math.inf, ())
    for b in straight:
        for c in cand:
            ms = [modes[a], modes[b], modes[c]]
            for x0 in ([4.0, 3.0, 4.0], [8.0, 1.0, 8.0]):
                r = least_squares(_residual, x0, args=(ms, goal), bounds=(0.0, 60.0), xtol=1e-10, ftol=1e-12)
                if np.max(np.abs(r.fun)) < 1e-4 and r.x.sum() < best[0]:
                    best = (float(r.x.sum()), (a, b, c, r.x.copy()))
    return best


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--x", type=float, default=15.0, help="goal x [mm]")
    ap.add_argument("--y", type=float, default=10.0, help="goal y [mm]")
    ap.add_argument("--heading", type=float, default=0.0, help="final heading [rad]")
    ap.add_argument("--workers", type=int, default=2, help="processes")
    a = ap.parse_args()
    if math.hypot(a.x, a.y) <= 0.0 or max(abs(a.x), abs(a.y)) > 1000.0:
        ap.error("--x, --y: a goal away from (0, 0), within 1000 mm")
    goal = np.array([a.x * 1e-3, a.y * 1e-3, a.heading])
    modes, cand, straight = _modes()
    lim = robot_limits(bm.nominal_map(RobotParams()))
    tdt = turn_drive_turn_time(lim, goal[0], goal[1], 0.0, a.heading)
    print(
        f"goal ({a.x:g} mm, {a.y:g} mm, {a.heading:g} rad) at Table 1: turn-drive-turn {tdt:.2f} s; "
        f"{len(cand)} turning and {len(straight)} straight candidates"
    )
    with ProcessPoolExecutor(a.workers) as ex:
        results = list(ex.map(_best_for, [(i, modes, straight, cand, goal) for i in cand]))
    t, plan = min(results, key=lambda r: r[0])
    if not plan:
        print("no three-arc plan reaches the goal")
        return
    print(f"fastest three-arc plan {t:.2f} s ({t / tdt:.3f} x turn-drive-turn):")
    for i, dt in zip(plan[:3], plan[3], strict=True):
        f, l, w = modes[i]  # noqa: E741
        print(f"  forward {f * 1e3:6.2f} mm/s, lateral {l * 1e3:5.2f} mm/s, yaw {w:7.4f} rad/s for {dt:5.2f} s")


if __name__ == "__main__":
    main()
