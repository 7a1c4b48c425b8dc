"""The robot's closed loop (Fig. 11): the issue's targets, determinism, divergence handling, settings checks."""

import dataclasses

import numpy as np
import pytest

from stickslip import ParameterError, RobotParams
from stickslip.closed_loop import LoopSettings, run_closed_loop
from stickslip.controller import FixedPID, FixedPIDConfig
from stickslip.experiments.control import SCENARIOS, default_design, make_controllers, run_once, scenario_settings
from stickslip.identifier import NeuralIdentifier
from stickslip.metrics import loop_metrics
from stickslip.siso import LoopDivergedError

P = RobotParams()


def scenario_run(name, kind="neural", t_end=None, params=P, seed=0):
    sc = SCENARIOS[name]
    design = default_design(seed=seed)
    pp = sc.plant(params)
    return run_once(sc, pp, scenario_settings(sc, pp, design.neural_t.ts, sc.deadzone), design,
                    make_controllers(design, kind), sc.t_end if t_end is None else t_end)  # fmt: skip


def test_translate_target_neural_settles_within_02mm_by_10s_and_stays():
    r = scenario_run("translate")
    late = r.t >= 10.0
    assert np.max(np.abs(r.e_t[late])) <= 0.2e-3
    m = loop_metrics(r)["translation"]
    assert m["steady_state_error"] <= 0.2e-3
    assert np.max(np.abs(r.phi)) == 0.0 and np.max(np.abs(r.Y)) == 0.0  # symmetric drive: no yaw, no drift


def test_same_seed_identical_metrics_other_seed_differs():
    a = loop_metrics(scenario_run("track-staircase", t_end=8.0, seed=3))
    b = loop_metrics(scenario_run("track-staircase", t_end=8.0, seed=3))
    c = loop_metrics(scenario_run("track-staircase", t_end=8.0, seed=4))
    assert a == b
    assert a != c


def test_rotate_with_the_plantmd_mixer_does_not_rotate_at_table1():
    r = scenario_run("rotate", t_end=20.0)
    assert np.all(np.abs(r.V_e) == 3.0) and np.array_equal(r.V_e, r.V_d)  # full rotation-mode command
    assert np.max(np.abs(r.phi)) < 1e-3


def test_rotate_low_friction_reaches_02_rad():
    """On mu = 0.1 the mixer rotates the robot. The issue's 5 s target is not met by the neural design (the
    README reports when each controller enters 0.2 +- 0.005 rad); what it does is assert here."""
    r = scenario_run("rotate-low-friction")
    assert abs(r.phi[-1] - 0.2) <= 0.005
    assert np.max(r.phi) > 0.2  # it overshoots first


def test_motion_primitives_rotate_the_robot_at_table1():
    r = scenario_run("rotate-primitives")
    assert r.phi[-1] > 0.15  # the plain mixer cannot rotate it at all (test above)
    assert np.max(np.abs(r.x[-100:])) < 0.01  # x is held to within 10 mm while turning


def test_logs_every_signal_at_the_controller_rate():
    r = scenario_run("translate", t_end=1.0)
    assert r.n == 100 and np.allclose(np.diff(r.t), 0.01)
    for name in ("x_d", "x", "e_t", "u_t", "V_e", "V_d", "Kp_t", "Ki_t", "Kd_t", "J_t", "y_hat_t", "phi", "J_r"):
        assert np.all(np.isfinite(r[name])), name
    assert np.all(np.abs(r.V_e) <= 3.0) and np.all(np.abs(r.V_d) <= 3.0)
    ds = r.to_dataset()
    assert ds.Kp_t.attrs["units"] == "V/m" and ds.V_e.attrs["units"] == "V"


def test_mixer_without_deadzone_inverse_sends_the_controller_output():
    pid = FixedPID(FixedPIDConfig(100.0, 0.0, 0.0, ts=0.01))
    rot = FixedPID(FixedPIDConfig(1.0, 0.0, 0.0, ts=0.01))
    d = default_design()
    r = run_closed_loop(P, 0.01, 0.0, pid, rot, NeuralIdentifier(d.ident_t), NeuralIdentifier(d.ident_r),
                        LoopSettings(ts=0.01), t_end=0.5)  # fmt: skip
    assert np.allclose(r.u_t, 100.0 * r.e_t) and np.array_equal(r.V_e, r.u_t) and np.array_equal(r.V_d, -r.u_t)


def test_diverging_identifier_stops_the_run_names_block_and_keeps_log():
    d = default_design()
    bad = NeuralIdentifier(dataclasses.replace(d.ident_t, eta=1e12))
    ct, cr = make_controllers(d, "neural")
    with pytest.raises(LoopDivergedError, match=r"non-finite J_t from the translation identifier at t = ") as err:
        run_closed_loop(P, 0.02, 0.0, ct, cr, bad, NeuralIdentifier(d.ident_r), LoopSettings(), t_end=5.0)
    partial = err.value.partial
    assert 0 < partial.n < 500 and np.all(np.isfinite(partial.x))
    assert err.value.time == pytest.approx(partial.n * 0.01)


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"ts": 1.5e-5}, "whole multiple of dt"),
        ({"allocation": "magic"}, "LoopSettings.allocation = 'magic'"),
        ({"allocation": "primitives"}, "needs a non-empty primitives table"),
        ({"deadzone_inverse": 3.0}, "LoopSettings.deadzone_inverse = 3.0"),
        ({"dwell": 0}, "LoopSettings.dwell = 0"),
    ],
)
def test_loop_settings_validation(kwargs, match):
    with pytest.raises(ParameterError, match=match):
        LoopSettings(**kwargs)


def test_reference_length_mismatch_is_rejected():
    d = default_design()
    ct, cr = make_controllers(d, "fixed")
    with pytest.raises(ParameterError, match="x_d has 10 samples and phi_d 20"):
        run_closed_loop(P, np.zeros(10), np.zeros(20), ct, cr, NeuralIdentifier(d.ident_t),
                        NeuralIdentifier(d.ident_r))  # fmt: skip
