"""Motors that are not ideal: first-order lag tau_m, speed mismatch of motor d, motor gain (RobotParams)."""

import math

import numpy as np
import pytest

from stickslip import RobotParams, motor_speed, simulate
from stickslip.robot.actuator import voltage_for_speed


def test_ideal_motors_are_eq20_as_is():
    r = simulate(RobotParams(), voltages=(3.0, -3.0), t_end=0.01)
    assert np.all(r.omega_e == motor_speed(3.0)) and np.all(r.omega_d == -motor_speed(3.0))


def test_lag_follows_the_first_order_step_response():
    tau = 0.03
    r = simulate(RobotParams(tau_m=tau), voltages=(3.0, 3.0), t_end=0.1, record_every=100)
    expected = motor_speed(3.0) * (1.0 - np.exp(-r.t / tau))
    assert np.allclose(r.omega_e, expected, rtol=1e-9, atol=1e-9)


def test_mismatch_scales_motor_d_and_drifts_the_relation():
    eps = 0.01
    p = RobotParams(mismatch=eps)
    r = simulate(p, voltages=(3.0, 3.0), t_end=0.5)
    w = motor_speed(3.0)
    assert r.omega_d[-1] == pytest.approx((1 + eps) * w, rel=1e-12) and r.omega_e[-1] == w
    drift = (r.theta_d[-1] - r.theta_e[-1]) / r.t[-1]
    assert drift == pytest.approx(eps * w, rel=1e-6)  # 1.5 rad/s: the relation walks through the map


def test_motor_gain_scales_both_motors_and_applies_to_omegas_too():
    r = simulate(RobotParams(motor_gain=0.9), omegas=(100.0, -100.0), t_end=0.01)
    assert r.omega_e[-1] == pytest.approx(90.0) and r.omega_d[-1] == pytest.approx(-90.0)


def test_a_lagging_run_continues_from_its_final_state():
    p = RobotParams(tau_m=0.02)
    whole = simulate(p, voltages=(3.0, -3.0), t_end=0.2)
    first = simulate(p, voltages=(3.0, -3.0), t_end=0.1)
    second = simulate(p, voltages=(3.0, -3.0), t_end=0.1, state=first.final_state)
    assert second.omega_e[0] == first.omega_e[-1] != motor_speed(3.0)  # the motor speed is state
    assert second.X[-1] == pytest.approx(whole.X[-1], rel=1e-9, abs=1e-12)


def test_voltage_for_speed_inverts_eq20():
    v = np.linspace(0.21, 3.0, 50)
    assert np.allclose(voltage_for_speed(motor_speed(v)), v, atol=1e-9)
    assert voltage_for_speed(0.0) == 0.0 and voltage_for_speed(1e3) == 3.0 and voltage_for_speed(-1e3) == -3.0
    assert math.isclose(voltage_for_speed(-motor_speed(2.0)), -2.0, abs_tol=1e-9)


def test_plausibility_counts_the_gain_and_the_mismatch():
    from stickslip.robot.plausibility import PlausibilityWarning

    with pytest.warns(PlausibilityWarning, match="motor speed"):
        simulate(RobotParams(motor_gain=2.0), voltages=(3.0, -3.0), t_end=0.01)


def test_phases_with_a_state_are_refused():
    from stickslip import ParameterError

    first = simulate(RobotParams(), voltages=(3.0, -3.0), t_end=0.01)
    with pytest.raises(ParameterError, match=r"phases = \(0, 2\.0\) with a state"):
        simulate(RobotParams(), voltages=(3.0, -3.0), t_end=0.01, state=first.final_state, phases=(0, 2.0))
