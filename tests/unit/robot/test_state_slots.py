"""The plant's state slots have one name each (robot/plant.py datasheet), and the names index the right entries."""

import math
import re

import numpy as np

from stickslip import RobotParams, simulate
from stickslip.robot import plant

SLOTS = {name: getattr(plant, name) for name in plant.__all__ if name.startswith("S_")}


def test_every_slot_has_one_name_and_the_names_are_the_datasheets():
    assert sorted(SLOTS.values()) == list(range(plant.N_STATE))  # each of the 23 entries named once
    rows = re.findall(r"^(\d+)(?:–(\d+))?\s+(\w+)", plant.__doc__, flags=re.M)
    table = {}
    for first, last, name in rows:
        if last:  # 8–13: the legs' deflections, x and y of a, b, c
            for i, leg in enumerate(("SA_X", "SA_Y", "SB_X", "SB_Y", "SC_X", "SC_Y")):
                table[f"S_{leg}"] = int(first) + i
            assert int(last) == int(first) + 5
        else:
            table[f"S_{name.upper()}"] = int(first)
    assert table == SLOTS


def test_the_names_index_what_a_simulation_records():
    params = RobotParams(tau_m=0.01, mismatch=0.05)  # lagging motors: the speeds are state, not inputs
    r = simulate(params, voltages=(2.8, -2.5), t_end=0.0123, record_every=1, phases=(0.4, 1.1))
    s = r.final_state
    for slot, signal in ((plant.S_X, r.X), (plant.S_Y, r.Y), (plant.S_PHI, r.phi), (plant.S_XDOT, r.Xdot),
                         (plant.S_YDOT, r.Ydot), (plant.S_PHIDOT, r.phidot), (plant.S_THETA_E, r.theta_e),
                         (plant.S_THETA_D, r.theta_d), (plant.S_OMEGA_E, r.omega_e),
                         (plant.S_OMEGA_D, r.omega_d)):  # fmt: skip
        assert s[slot] == signal[-1]
    for c, sn, angle in ((plant.S_COS_PHI, plant.S_SIN_PHI, plant.S_PHI), (plant.S_COS_E, plant.S_SIN_E,
                         plant.S_THETA_E), (plant.S_COS_D, plant.S_SIN_D, plant.S_THETA_D)):  # fmt: skip
        assert math.isclose(s[c], math.cos(s[angle]), abs_tol=1e-12)
        assert math.isclose(s[sn], math.sin(s[angle]), abs_tol=1e-12)
    assert s[plant.S_N_SYNC] == 1230 % plant.RESYNC_STEPS  # steps since the last exact recomputation
    assert plant.body_x(s) == s[plant.S_X] * s[plant.S_COS_PHI] + s[plant.S_Y] * s[plant.S_SIN_PHI]


def test_the_leg_slots_hold_the_deflections_the_friction_acts_on():
    """A robot at rest under gravity alone keeps its legs relaxed; pushed, the world-x deflections of all three
    legs (and only those of x) take up the push."""
    s = plant.initial_state()
    p = plant.pack_params(RobotParams())
    aux = np.zeros(plant.N_AUX)
    s[plant.S_XDOT] = 1e-4  # a small push along world x: every leg sticks and deflects by v dt along x
    plant.step(s, p, 0.0, 0.0, plant.PLANT_DT, aux)
    legs_x = s[[plant.S_SA_X, plant.S_SB_X, plant.S_SC_X]]
    legs_y = s[[plant.S_SA_Y, plant.S_SB_Y, plant.S_SC_Y]]
    assert np.all(legs_x > 0) and np.allclose(legs_x, legs_x[0], rtol=1e-9)
    assert np.all(np.abs(legs_y) < 1e-3 * legs_x[0])
