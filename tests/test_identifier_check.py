"""The identifier diagnostic replays the closed loop exactly and differentiates the plant numerically."""

import numpy as np

from stickslip import RobotParams
from stickslip.experiments.control import SCENARIOS, default_design, make_controllers, run_once, scenario_settings
from stickslip.experiments.identifier_check import _next_measurement, jacobian_check
from stickslip.plant import pack_params


def test_replay_from_a_truncated_run_reproduces_the_next_measurement_bit_for_bit():
    sc = SCENARIOS["track-sine"]
    p = RobotParams()
    d = default_design()
    st = scenario_settings(sc, p, d.neural_t.ts, sc.deadzone)
    full = run_once(sc, p, st, d, make_controllers(d, "neural"), 4.0)
    for k in (3, 250):
        part = run_once(sc, p, st, d, make_controllers(d, "neural"), k * st.ts)
        assert np.array_equal(part.x, full.x[:k])
        m = part.meta
        x_next, _ = _next_measurement(m["final_state"], m["filter_ring"], m["filter_state"], pack_params(p), st,
                                      full.V_e[k], full.V_d[k])  # fmt: skip
        assert x_next == full.x[k + 1]


def test_jacobian_check_dataset():
    ds = jacobian_check(RobotParams(), "translate", n_checks=3)
    assert ds.J_fd_t.attrs["units"] == "m/V" and ds.t.size == 3
    assert np.all(np.isfinite(ds.J_fd_t.values)) and np.all(np.isfinite(ds.J_m_t.values))
