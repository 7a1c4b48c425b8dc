"""What knowing a robot's own phase map is worth: one robot on the benchmark's held-out task, allocating from the
nominal robot's map and from its own, against its limit.

    python benchmarks/map_gap.py                          # the fast robot of issue 16: mu 0.162, k 3.86e4, M 5.9 g
    python benchmarks/map_gap.py --mu 0.3 --k 5e4 --M 7e-3

Prints the robot's top speeds (its own map and the nominal one), its limit IAE on the staircase, and per map and
design (maps: the nominal robot's; the robot's own; its own with the demand scaled as the nominal robot's, a full
output asking for the nominal top speed and yaw rate, ``own@F,R``; its own with the nominal yaw reach only,
``own@R``): the IAE [mm s], IAE / limit, x [mm] at a few instants, the largest |φ| [rad] and the mean |u_t| [V].
Designs: the hand PID (the fixed baseline at the tuning's start gains), ``neural`` (the default) and the
map-learning designs, which start from the nominal map and learn this robot's; ``+model`` rows are
safe-map-learning with the map model instead (``MapLearning(model="fourier", settle=0.3)``: a Kalman filter on a
smooth correction of the nominal map, fed by holds of 0.3 s and longer), ``+follow`` with the forward demand
scaled by the identified top speed too.
"""

from __future__ import annotations

import argparse
import dataclasses

import numpy as np

from stickslip.control.design import HAND_T, default_design
from stickslip.control.map_learning import MapLearning
from stickslip.robot.limits import robot_limits
from stickslip.robot.maps import cached_phase_map
from stickslip.robot.params import RobotParams
from stickslip.studies import protocol as bm

TS = 0.01
T_END = bm.TEST_T_END
DESIGNS = ("neural", "map-learning", "rls-map-learning", "safe-map-learning", "+model", "+model+follow")
MODELS = {"+model": MapLearning(model="fourier", settle=0.3),
          "+model+follow": MapLearning(model="fourier", settle=0.3, follow_speed=True)}  # fmt: skip


def _run(robot: RobotParams, settings, design_name: str) -> dict[str, float | np.ndarray]:  # type: ignore[no-untyped-def]
    if design_name == "hand PID":
        design, pair = default_design(), bm.fixed_pair(HAND_T, TS)
    elif design_name in MODELS:
        design, pair = bm.neural_pair("safe-map-learning", 0, TS)
        design = dataclasses.replace(design, map_learning=MODELS[design_name])
    else:
        design, pair = bm.neural_pair(design_name, 0, TS)
    x_d = bm._reference(T_END, TS)
    res, fault = bm.run_schedule(bm.schedule(0, robot, x_d.size), x_d, np.zeros_like(x_d), pair, design, settings)
    return {"iae": bm.score(res, fault, None).iae, "x": res["x"], "phi": float(np.max(np.abs(res["phi"]))),
            "u": float(np.mean(np.abs(res["u_t"]))), "fault": fault}  # fmt: skip


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--mu", type=float, default=0.162, help="Coulomb friction coefficient [-]")
    ap.add_argument("--k", type=float, default=3.86e4, help="leg stiffness [N/m]")
    ap.add_argument("--M", type=float, default=5.9e-3, help="total mass [kg]")
    a = ap.parse_args()
    nominal = RobotParams()
    robot = nominal.replace(mu=a.mu, k=a.k, M=a.M)  # checked by RobotParams
    own, nom = cached_phase_map(robot), bm.nominal_map(nominal)
    lim, lim_nom = robot_limits(own), robot_limits(nom)
    bound, _ = bm.limit_score(0, robot, T_END, TS)
    print(
        f"robot mu {a.mu:g}, k {a.k:g} N/m, M {a.M:g} kg: top speed forward / backward "
        f"{lim.forward * 1e3:.1f} / {lim.backward * 1e3:.1f} mm/s (the nominal robot's "
        f"{lim_nom.forward * 1e3:.1f} / {lim_nom.backward * 1e3:.1f}); limit IAE {bound * 1e3:.2f} mm s"
    )
    instants = (1.0, 2.0, 5.0, 10.0, 15.0, T_END - TS)
    print(
        f"{'map':8s} {'design':18s} {'IAE mm s':>9s} {'/ limit':>8s}   x [mm] at "
        + ", ".join(f"{t:g}" for t in instants)
        + " s   max|phi| [rad]   mean|u_t| [V]"
    )
    base = bm.settings_for(nom, nominal, TS)
    own_alloc = dataclasses.replace(base.allocation, phase_map=own)
    f_nom, r_nom = max(lim_nom.forward, lim_nom.backward), max(lim_nom.yaw_ccw, lim_nom.yaw_cw)
    maps = {"nominal": base, "own": dataclasses.replace(base, allocation=own_alloc),
            # the robot's own map, its demand scaled as the nominal robot's (a full output asks for the nominal
            # top speed and yaw rate), and with the nominal yaw reach only
            "own@F,R": dataclasses.replace(base, allocation=dataclasses.replace(
                own_alloc, max_forward=f_nom, max_yaw=r_nom)),
            "own@R": dataclasses.replace(base, allocation=dataclasses.replace(
                own_alloc, max_yaw=r_nom))}  # fmt: skip
    for map_name, settings in maps.items():
        for name in ("hand PID", *DESIGNS):
            if map_name != "nominal" and ("map-learning" in name or name in MODELS):
                continue  # they learn the map: from the nominal one is their point
            r = _run(robot, settings, name)
            x = r["x"]
            xs = ", ".join(f"{x[min(round(t / TS), x.size - 1)] * 1e3:.2f}" for t in instants)
            print(
                f"{map_name:8s} {name:18s} {r['iae'] * 1e3:9.1f} {r['iae'] / bound:8.1f}   {xs}   "
                f"{r['phi']:.3f}   {r['u']:.2f} {r['fault']}"
            )


if __name__ == "__main__":
    main()
