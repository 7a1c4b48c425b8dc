"""The premise of eq 16 (issue 9, item 2): the plant's one-sample gain has a sign at whole motor revolutions."""

import math

import numpy as np
import pytest

from stickslip import ParameterError
from stickslip.experiments.scenario_runs import period
from stickslip.robot.actuator import motor_speed_scalar
from stickslip.robot.params import RobotParams
from stickslip.runs.experiment import get
from stickslip.studies.premise import cycle_period, sign_premise


def test_cycle_period_is_whole_revolutions_at_the_voltage():
    assert cycle_period(3.0) == pytest.approx(2 * math.pi / motor_speed_scalar(3.0), abs=1e-5)
    assert cycle_period(3.0, 2) == pytest.approx(0.0812, abs=1e-5)
    assert cycle_period(2.2) > cycle_period(3.0)  # slower motors, longer revolutions
    with pytest.raises(ParameterError, match="does not turn the motors"):
        cycle_period(0.1)


def test_the_sign_is_consistent_at_two_revolutions_and_not_at_10_ms():
    """At μ = 0.36, 2.5 V: the 10 ms one-sample gain takes both signs over the motor phases; over two whole
    revolutions it has the steady gain's sign at every phase (the measured premise of the README)."""
    kw = {"voltages": (2.5,), "mus": (0.36,), "phases": 6}
    fast = sign_premise(RobotParams(), sampling="fixed", ts=1e-2, **kw)
    slow = sign_premise(RobotParams(), sampling="cycle", cycles=2, **kw)
    assert fast.steady_gain.item() > 0 and slow.steady_gain.item() > 0
    assert 0 < np.nanmean(fast.consistent.values) < 1
    assert np.nanmean(slow.consistent.values) == 1.0
    assert np.all(slow.J.values > 0)


def test_premise_inputs_are_refused_by_name():
    with pytest.raises(ParameterError, match="sampling = 'revolution'; allowed: fixed, cycle"):
        sign_premise(RobotParams(), sampling="revolution")
    with pytest.raises(ParameterError, match=r"voltage = 3\.0 is out of range"):
        sign_premise(RobotParams(), voltages=(3.0,))


def test_scenario_cycles_option_sets_the_period_and_refuses_a_second_period():
    exp = get("translate")
    o = exp.parse_options({"cycles": "2"})
    assert period(o) == pytest.approx(0.0812, abs=1e-5)
    assert period(exp.parse_options({})) == 1e-2
    exp.validate(RobotParams(), o)
    for ts in ("0.02", "0.01"):  # even the default period, written out, is a second period: refused
        with pytest.raises(ParameterError, match="cycles or --opt ts, not both"):
            exp.validate(RobotParams(), exp.parse_options({"cycles": "2", "ts": ts}))
    assert period(exp.parse_options({"ts": "0.02"})) == 0.02
