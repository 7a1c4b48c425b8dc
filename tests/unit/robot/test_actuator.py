"""Eq 20 actuator map (plant.md §1.2, reference T2–T3)."""

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from stickslip import RobotParams, motor_speed
from stickslip.robot.actuator import eccentric_force

volts = st.floats(min_value=-10.0, max_value=10.0, allow_nan=False)


@pytest.mark.parametrize(("v", "w"), [(1.0, 87.08), (2.0, 136.18), (3.0, 154.76)])
def test_t2_reference_speeds(v, w):
    assert motor_speed(v) == pytest.approx(w, abs=0.01)
    assert motor_speed(-v) == pytest.approx(-w, abs=0.01)


def test_t2_dead_zone():
    assert motor_speed(0.1) == 0.0
    assert motor_speed(-0.19999) == 0.0
    assert motor_speed(0.2) == pytest.approx(0.0, abs=0.01)  # continuous at the dead-zone edge


def test_array_in_array_out_shape():
    v = np.array([[0.0, 1.0], [2.0, -3.0]])
    w = motor_speed(v)
    assert isinstance(w, np.ndarray) and w.shape == (2, 2)
    assert w[1, 1] == pytest.approx(-154.76, abs=0.01)
    assert isinstance(motor_speed(1.0), float)


def test_nan_propagates():
    assert np.isnan(motor_speed(np.nan))


def test_t3_force_amplitude():
    p = RobotParams()
    assert eccentric_force(p.m_e, p.r_e, motor_speed(3.0)) == pytest.approx(0.0229, rel=0.01)
    assert eccentric_force(p.m_e, p.r_e, 455.6) == pytest.approx(0.198, rel=0.01)


@given(volts)
def test_odd(v):
    assert motor_speed(-v) == -motor_speed(v)


@given(volts)
def test_bounded_and_same_sign(v):
    w = motor_speed(v)
    assert abs(w) <= motor_speed(3.0) + 1e-12
    assert w == 0.0 or np.sign(w) == np.sign(v)


@given(st.floats(min_value=3.0, max_value=1e6))
def test_held_above_fit_range(v):
    assert motor_speed(v) == motor_speed(3.0)


@given(st.floats(min_value=0.2, max_value=3.0), st.floats(min_value=0.0, max_value=2.8))
def test_monotone_on_fit_range(v, dv):
    # p is nearly flat at 3 V (dp/dV = 2.0 rad/s/V); allow floating-point rounding of the polynomial only.
    assert motor_speed(min(v + dv, 3.0)) >= motor_speed(v) - 1e-9


@given(st.lists(volts, min_size=1, max_size=20))
def test_array_matches_scalar(vs):
    arr = motor_speed(np.array(vs))
    assert np.array_equal(arr, [motor_speed(v) for v in vs])
