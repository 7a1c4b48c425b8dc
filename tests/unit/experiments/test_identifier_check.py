"""The identifier diagnostic replays the closed loop exactly and differentiates the plant numerically."""

import numpy as np

from stickslip import RobotParams
from stickslip.control.design import default_design, make_controllers
from stickslip.experiments.identifier_check import jacobian_check, steps_for
from stickslip.studies.scenarios import SCENARIOS, run_once, scenario_settings, start_loop


def test_a_copy_of_the_loop_continues_it_bit_for_bit():
    sc = SCENARIOS["track-sine"]
    p = RobotParams()
    d = default_design()
    st = scenario_settings(sc, p, d.ts)
    full = run_once(sc, p, st, d, make_controllers(d, "neural"), 4.0)
    loop = start_loop(sc, p, st, d, make_controllers(d, "neural"), 4.0)
    for k in (3, 250):
        loop.run(k)
        replay = loop.copy()
        replay.run(k + 2)
        assert np.array_equal(replay.result().x, full.x[: k + 2])
        assert replay.measured()[0] == full.x[k + 2]
    assert loop.k == 250  # the copies did not advance the original


def test_one_sided_steps_near_the_allocation_jumps():
    assert steps_for(1.0, 0.05, 3.0) == (0.05, -0.05)
    assert steps_for(0.01, 0.05, 3.0) == (0.05, 0.0)  # u = 0 switches the motors off: do not step across
    assert steps_for(-0.01, 0.05, 3.0) == (0.0, -0.05)
    assert steps_for(2.99, 0.05, 3.0) == (0.0, -0.05)  # saturation
    assert steps_for(-2.99, 0.05, 3.0) == (0.05, 0.0)


def test_jacobian_check_dataset():
    ds = jacobian_check(RobotParams(), "translate", n_checks=3)
    assert ds.J_fd_t.attrs["units"] == "m/V" and ds.t.size == 3
    assert np.all(np.isfinite(ds.J_fd_t.values)) and np.all(np.isfinite(ds.J_m_t.values))
    assert ds.attrs["allocation"] == "phase"
