"""Our stepper against ``scipy.integrate.solve_ivp`` (RK45, LSODA) on the same equations, at equal accuracy.

    python benchmarks/bench_solve_ivp.py [--t-end 0.02] [--budget 60] [--methods RK45,LSODA] [--rhs python,numba]
                                         [--json out.json]

Needs scipy (not a dependency of stickslip: ``pip install scipy``).

The case: Table 1, 3 V translation (ω_e = −ω_d = Ω(3 V)), from rest, ``--t-end`` seconds. Accuracy is the
largest error of X over the run (sampled every 0.1 ms) against a reference, our stepper at dt = 1e-6 s (ten
times finer; plant.md T12: the scheme converges); our stepper's own figure is that error at its default
dt = 1e-5 s. Each solve_ivp method is run at rtol = 1e-3, 1e-4, … (atol = rtol × a scale per state) until its
error is at most ours; the wall time of that run against ours (best of 5) is the ratio. A method that does not
get there within ``--budget`` seconds of solving is reported with the ratio it had reached (a lower bound).

The right-hand side — what a user of solve_ivp would write for plant.md §1, friction as in the step: the
continuous states X, Y, φ, their rates, the motor angles, and the six leg deflections s_i as elastoplastic
states. The normal forces (§1.4) come from the motors' vertical forces and the friction totals of the
deflections clipped to their cones (once iterated: N → cone → clipped friction → N); each leg's force is
f_i = −k clip(s_i) with clip the projection onto the friction cone |s| ≤ μ N_i / k (§1.5, the step's
projection). Deflection rates: ṡ_i = v_i inside the cone (stick); on or beyond it, the outward radial part of
v_i is removed (slip along the cone) and a deflection beyond the cone (left there when N falls) relaxes onto it
with the time constant ``TAU_RELAX`` = 1 µs, the continuous form of the step's projection (a sweeping process,
regularised). The same function runs interpreted (``rhs.py_func``, plain Python: the user's version) and
compiled by Numba (a user who also compiles the RHS); both are reported.
"""

from __future__ import annotations

import argparse
import json
import math
import time

import numpy as np
from numba import njit
from scipy.integrate import solve_ivp

from stickslip import RobotParams, motor_speed, simulate
from stickslip.common.validation import short
from stickslip.robot.plant import PLANT_DT

TAU_RELAX = 1e-6
"""Relaxation time [s] of a deflection beyond its friction cone onto the cone."""
SCALES = np.array([1e-3, 1e-3, 1e-3, 1e-2, 1e-2, 1e-2, 100.0, 100.0] + [1e-7] * 6)
"""Typical magnitudes of the 14 states (m, m, rad, m/s, m/s, rad/s, rad, rad, six deflections [m]): atol =
rtol × these."""


def constants(params: RobotParams) -> np.ndarray:
    """The RHS's constants: M, I, d1, h, m_e r_e, m_d r_d, μ, k, g, 2h/(√3 l), 2/l, leg x (3), leg y (3)."""
    legs = params.leg_positions
    return np.array(
        [params.M, params.I, params.d1, params.h, params.m_e * params.r_e, params.m_d * params.r_d, params.mu,
         params.k, params.g, 2 * params.h / (math.sqrt(3) * params.l), 2 / params.l]
        + [leg[0] for leg in legs] + [leg[1] for leg in legs]
    )  # fmt: skip


@njit(cache=True)
def _normal(cst, fze, fzd, ffx, ffy):  # type: ignore[no-untyped-def]
    """plant.md §1.4 (N_a, N_b, N_c) [N], clipped at 0."""
    w = cst[0] * cst[8] - fze - fzd
    nb = w / 3.0 + cst[9] * ffx
    sac = w - nb
    dac = cst[10] * (cst[2] * (fze - fzd) - cst[3] * ffy)
    return max(0.5 * (sac + dac), 0.0), max(nb, 0.0), max(0.5 * (sac - dac), 0.0)


@njit(cache=True)
def rhs(t, y, w_e, w_d, cst, out):  # type: ignore[no-untyped-def]
    """dy/dt of the 14 states (module docstring) into ``out``; motor speeds ``w_e``, ``w_d`` [rad/s]."""
    phi, vx, vy, w, th_e, th_d = y[2], y[3], y[4], y[5], y[6], y[7]
    c = math.cos(phi)
    sn = math.sin(phi)
    M, inertia, d1, mu, k = cst[0], cst[1], cst[2], cst[6], cst[7]
    fe = cst[4] * w_e * w_e
    fd = cst[5] * w_d * w_d
    sin_e = math.sin(th_e)
    sin_d = math.sin(th_d)
    fze = fe * math.cos(th_e)
    fzd = fd * math.cos(th_d)
    fx_act = -fe * sin_e + fd * sin_d
    tau_act = -d1 * (fe * sin_e + fd * sin_d)
    # normal forces from the clipped deflections' friction (one fixed-point pass from the raw deflections)
    fwx = -k * (y[8] + y[10] + y[12])
    fwy = -k * (y[9] + y[11] + y[13])
    na, nb, nc = _normal(cst, fze, fzd, c * fwx + sn * fwy, -sn * fwx + c * fwy)
    for _ in range(2):
        cones = (mu * na / k, mu * nb / k, mu * nc / k)
        fx = 0.0
        fy = 0.0
        for i in range(3):
            sx = y[8 + 2 * i]
            sy = y[9 + 2 * i]
            r = math.sqrt(sx * sx + sy * sy)
            f = 1.0 if r <= cones[i] else cones[i] / r
            fx += sx * f
            fy += sy * f
        fwx = -k * fx
        fwy = -k * fy
        na, nb, nc = _normal(cst, fze, fzd, c * fwx + sn * fwy, -sn * fwx + c * fwy)
    cones = (mu * na / k, mu * nb / k, mu * nc / k)
    torque = 0.0
    fwx = 0.0
    fwy = 0.0
    for i in range(3):
        sx = y[8 + 2 * i]
        sy = y[9 + 2 * i]
        big_r = cones[i]
        r = math.sqrt(sx * sx + sy * sy)
        scale = 1.0 if r <= big_r else big_r / r
        ex = sx * scale
        ey = sy * scale
        rx = c * cst[11 + i] - sn * cst[14 + i]
        ry = sn * cst[11 + i] + c * cst[14 + i]
        fwx -= k * ex
        fwy -= k * ey
        torque += -k * (rx * ey - ry * ex)
        vix = vx - w * ry
        viy = vy + w * rx
        if r < big_r:  # stick
            out[8 + 2 * i] = vix
            out[9 + 2 * i] = viy
        else:  # slip along the cone; an excess beyond it relaxes onto it
            ux = sx / r
            uy = sy / r
            vr = vix * ux + viy * uy
            g = max(vr, 0.0) + (r - big_r) / TAU_RELAX
            out[8 + 2 * i] = vix - g * ux
            out[9 + 2 * i] = viy - g * uy
    out[0] = vx
    out[1] = vy
    out[2] = w
    out[3] = (fx_act * c + fwx) / M
    out[4] = (fx_act * sn + fwy) / M
    out[5] = (torque + tau_act) / inertia
    out[6] = w_e
    out[7] = w_d


class _OverBudgetError(Exception):
    pass


def solve(method: str, rtol: float, t_end: float, compiled: bool, budget: float, t_grid: np.ndarray):
    """One solve_ivp run; returns (X on t_grid or None if over budget, wall [s], RHS evaluations)."""
    w = float(motor_speed(3.0))
    cst = constants(RobotParams())
    f = rhs if compiled else rhs.py_func
    t0 = time.perf_counter()
    calls = [0]

    def fun(t: float, y: np.ndarray) -> np.ndarray:
        calls[0] += 1
        if calls[0] % 1000 == 0 and time.perf_counter() - t0 > budget:
            raise _OverBudgetError
        out = np.empty(14)
        f(t, y, w, -w, cst, out)
        return out

    try:
        sol = solve_ivp(fun, (0.0, t_end), np.zeros(14), method=method, rtol=rtol, atol=rtol * SCALES,
                        t_eval=t_grid)  # fmt: skip
    except _OverBudgetError:
        return None, time.perf_counter() - t0, calls[0]
    return sol.y[0], time.perf_counter() - t0, calls[0]


def ours(t_end: float, dt: float) -> np.ndarray:
    return simulate(omegas=(float(motor_speed(3.0)), -float(motor_speed(3.0))), t_end=t_end, dt=dt,
                    record_every=int(round(1e-4 / dt))).X  # fmt: skip


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--t-end", type=float, default=0.02, help="simulated time [s] (default 0.02)")
    parser.add_argument("--budget", type=float, default=60.0, help="wall seconds per method and RHS (default 60)")
    parser.add_argument("--methods", default="RK45,LSODA", help="solve_ivp methods (default RK45,LSODA)")
    parser.add_argument("--rhs", default="python,numba", help="RHS versions: python, numba (default both)")
    parser.add_argument("--json", help="also write the figures to this JSON file")
    args = parser.parse_args()
    t_end = args.t_end
    t_grid = np.arange(round(t_end / 1e-4) + 1) * 1e-4

    ref = ours(t_end, 1e-6)
    x = ours(t_end, PLANT_DT)
    err_ours = float(np.max(np.abs(x - ref)))
    ours(t_end, PLANT_DT)  # warm
    wall_ours = min(_timed(lambda: ours(t_end, PLANT_DT)) for _ in range(5))
    print(f"case: 3 V translation, {t_end:g} s; reference: our stepper at dt = 1e-6 s "
          f"(max |X| {np.max(np.abs(ref)):.3g} m)")  # fmt: skip
    print(f"our stepper, dt = {short(PLANT_DT)} s: max |X - X_ref| = {err_ours:.3g} m, "
          f"wall {wall_ours * 1e3:.3f} ms (simulate, best of 5)")  # fmt: skip
    results: dict = {"t_end_s": t_end, "ours": {"error_m": err_ours, "wall_s": wall_ours}, "solve_ivp": {}}
    rhs(0.0, np.zeros(14), 1.0, 1.0, constants(RobotParams()), np.empty(14))  # compile
    for compiled in [kind == "numba" for kind in args.rhs.split(",")]:
        for method in args.methods.split(","):
            label = f"{method}, {'Numba-compiled' if compiled else 'plain-Python'} RHS"
            runs = []
            spent = 0.0
            rtol = 1e-3
            reached = None
            while spent < args.budget and rtol >= 1e-12:
                X, wall, nfev = solve(method, rtol, t_end, compiled, args.budget - spent, t_grid)
                spent += wall
                if X is None:
                    runs.append({"rtol": rtol, "error_m": None, "wall_s": wall, "nfev": nfev, "finished": False})
                    print(f"  {label}: rtol {rtol:.0e}: unfinished at the budget ({wall:.1f} s, {nfev} RHS calls)")
                    break
                err = float(np.max(np.abs(X - ref)))
                runs.append({"rtol": rtol, "error_m": err, "wall_s": wall, "nfev": nfev, "finished": True})
                print(f"  {label}: rtol {rtol:.0e}: error {err:.3g} m, {wall:.2f} s wall, {nfev} RHS calls")
                if err <= err_ours:
                    reached = runs[-1]
                    break
                rtol /= 10.0
            if reached is not None:
                ratio = reached["wall_s"] / wall_ours
                print(f"{label}: equal accuracy at rtol {reached['rtol']:.0e}: {reached['wall_s']:.2f} s, "
                      f"{ratio:.0f}x our stepper")  # fmt: skip
                bound = False
            else:
                ratio = max(run["wall_s"] for run in runs) / wall_ours
                print(f"{label}: did not reach our accuracy within {args.budget:g} s; its longest run (less "
                      f"accurate, or unfinished) took {ratio:.0f}x our stepper's time: a lower bound")  # fmt: skip
                bound = True
            results["solve_ivp"][label] = {"runs": runs, "ratio": ratio, "ratio_is_lower_bound": bound}
    if args.json:
        with open(args.json, "w") as fh:
            json.dump(results, fh, indent=2)


def _timed(fn) -> float:  # type: ignore[no-untyped-def]
    t0 = time.perf_counter()
    fn()
    return time.perf_counter() - t0


if __name__ == "__main__":
    main()
