"""RobotParams: Table 1 defaults and validation (name, value, range in every error)."""

import dataclasses
import math

import pytest
from hypothesis import given
from hypothesis import strategies as st

from stickslip import ParameterError, RobotParams

STRICTLY_POSITIVE = ["M", "I", "l", "k", "g"]
NON_NEGATIVE = ["d1", "h", "m_e", "m_d", "r_e", "r_d", "mu"]
MOTORS = ["tau_m", "mismatch", "motor_gain"]


def test_table1_defaults():
    p = RobotParams()
    assert (p.M, p.I, p.l, p.d1, p.h) == (7.2e-3, 9.2e-7, 0.04, 0.01, 5.7e-3)
    assert (p.m_e, p.m_d, p.r_e, p.r_d) == (9e-4, 9e-4, 1.061e-3, 1.061e-3)
    assert (p.mu, p.k, p.g) == (0.36, 72_509.185, 9.807)
    assert (p.tau_m, p.mismatch, p.motor_gain) == (0.0, 0.0, 1.0)  # the paper's ideal motors
    assert set(RobotParams.field_names()) == set(STRICTLY_POSITIVE + NON_NEGATIVE + MOTORS)


@pytest.mark.parametrize(
    ("name", "value", "message"),
    [
        ("tau_m", -0.01, "RobotParams.tau_m = -0.01 is out of range; allowed: a finite number >= 0 and <= 10"),
        ("mismatch", 0.5, "RobotParams.mismatch = 0.5 is out of range; allowed: a finite number > -0.5 and < 0.5"),
        ("mismatch", -0.5, "allowed: a finite number > -0.5 and < 0.5"),
        ("motor_gain", 0.0, "RobotParams.motor_gain = 0.0 is out of range; allowed: a finite number > 0"),
    ],
)
def test_motor_fields_rejected_out_of_range(name, value, message):
    with pytest.raises(ParameterError) as err:
        RobotParams(**{name: value})
    assert message in str(err.value)


def test_frozen_and_replace_revalidates():
    p = RobotParams()
    with pytest.raises(dataclasses.FrozenInstanceError):
        p.mu = 0.2  # type: ignore[misc]
    assert dataclasses.replace(p, mu=0.2).mu == 0.2
    with pytest.raises(ParameterError, match="mu"):
        dataclasses.replace(p, mu=-1.0)


def test_replace_unknown_name_lists_valid_names():
    with pytest.raises(ParameterError, match=r"unknown RobotParams field\(s\) muu.*valid names: M, I, l"):
        RobotParams().replace(muu=0.1)


@pytest.mark.parametrize("name", STRICTLY_POSITIVE)
def test_zero_rejected_where_meaningless(name):
    with pytest.raises(ParameterError) as err:
        RobotParams(**{name: 0.0})
    msg = str(err.value)
    assert f"RobotParams.{name} = 0.0" in msg and "> 0" in msg


@pytest.mark.parametrize("name", NON_NEGATIVE)
def test_zero_allowed_for_optional_quantities(name):
    assert getattr(RobotParams(**{name: 0.0}), name) == 0.0


@given(
    name=st.sampled_from(STRICTLY_POSITIVE + NON_NEGATIVE),
    value=st.one_of(
        st.floats(max_value=-1e-300, allow_nan=False, allow_infinity=True),
        st.just(math.nan),
        st.just(math.inf),
    ),
)
def test_negative_or_nonfinite_always_rejected(name, value):
    with pytest.raises(ParameterError) as err:
        RobotParams(**{name: value})
    assert f"RobotParams.{name} = " in str(err.value) and "allowed: a finite number" in str(err.value)


@given(name=st.sampled_from(STRICTLY_POSITIVE + NON_NEGATIVE), value=st.floats(min_value=1e-12, max_value=1e12))
def test_positive_finite_always_accepted(name, value):
    assert getattr(RobotParams(**{name: value}), name) == value


def test_non_number_rejected():
    with pytest.raises(ParameterError, match="not a number"):
        RobotParams(mu="0.3")  # type: ignore[arg-type]


def test_stability_limit_matches_spec():
    # plant.md §4: the legs ring at 875 Hz / 1.79 kHz and the limit is about 1.8e-4 s.
    assert RobotParams().max_stable_dt == pytest.approx(1.8e-4, rel=0.02)
