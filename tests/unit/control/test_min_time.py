"""The min-time controller on the identified map (issue 16, item 4), and the loop gain kept as the speed is
followed."""

from __future__ import annotations

import numpy as np
import pytest

from stickslip.common.validation import ParameterError
from stickslip.control.allocation import Mixer
from stickslip.control.closed_loop import ClosedLoop
from stickslip.control.design import F_NOMINAL, HAND_T, default_design, make_identifiers
from stickslip.control.map_learning import MapLearning, speed_scale
from stickslip.control.min_time import MIN_TIME_LEARNING, MinTimeConfig, min_time_pair, min_time_settings
from stickslip.robot.params import RobotParams
from stickslip.studies import protocol as bm

NOMINAL = RobotParams()
FAST = NOMINAL.replace(mu=0.162, k=3.86e4, M=5.9e-3)  # 3.5x the nominal top speed (issue 16's example)


def test_the_law_asks_the_designed_speed_for_an_error() -> None:
    c = MinTimeConfig(t_brake=0.1)
    assert c.kp == pytest.approx(3.0 / (F_NOMINAL * 0.1))
    assert MinTimeConfig().kp == pytest.approx(4000.0)  # the default: chosen on the nominal robot
    trans, rot = min_time_pair(c, ts=0.01)
    assert trans.config.kp == pytest.approx(c.kp) and trans.config.ki == 0.0 and trans.config.kd == 0.0
    assert not trans.adaptive and not rot.adaptive


def test_the_controller_sees_the_error_over_the_identified_speed_scale() -> None:
    """``keep_loop_gain``: u = K e / ρ at every sample, ρ the scale identified up to that sample."""
    settings = min_time_settings(bm.settings_for(bm.nominal_map(NOMINAL), NOMINAL))
    x_d = bm._reference(8.0, settings.ts)
    run = ClosedLoop.start(FAST, x_d, np.zeros_like(x_d), min_time_pair(ts=settings.ts),
                           make_identifiers(default_design()), settings)  # fmt: skip
    checked = 0
    for k in (200, 500, 790):
        assert run.run(k) == 0
        rho = speed_scale(run.blocks["alloc"])
        assert run.run(k + 1) == 0
        res = run.result()
        u, e = res["u_t"][k], res["e_t"][k]
        assert u == pytest.approx(np.clip(MinTimeConfig().kp * e / rho, -3.0, 3.0), rel=1e-9, abs=1e-12)
        checked += rho > 1.5  # the fast robot's speed has been identified by the end
    assert checked >= 1


def test_min_time_beats_the_hand_pid_on_a_fast_robot_it_was_not_designed_on() -> None:
    settings = bm.settings_for(bm.nominal_map(NOMINAL), NOMINAL)
    bound, _ = bm.limit_score(0, FAST)
    mt = bm.run_condition(0, FAST, min_time_pair(ts=settings.ts), default_design(), min_time_settings(settings))
    hand = bm.run_condition(0, FAST, bm.fixed_pair(HAND_T), default_design(), settings)
    assert not mt.diverged and bound <= mt.iae < 0.25 * hand.iae  # measured 4.5x its limit against 40x


def test_min_time_refusals() -> None:
    with pytest.raises(ParameterError, match=r"MinTimeConfig\.t_brake"):
        MinTimeConfig(t_brake=0.0)
    with pytest.raises(ParameterError, match=r"MinTimeConfig\.reach"):
        MinTimeConfig(reach=float("nan"))
    with pytest.raises(ParameterError, match=r"MinTimeConfig\.u_limit"):
        MinTimeConfig(u_limit=5.0)
    settings = bm.settings_for(bm.nominal_map(NOMINAL), NOMINAL)
    with pytest.raises(ParameterError, match="allocates through the phase map; got allocation Mixer"):
        min_time_settings(type(settings)(ts=settings.ts, allocation=Mixer()))
    with pytest.raises(ParameterError, match=r"keep_loop_gain = True needs follow_speed = True"):
        MapLearning(keep_loop_gain=True)
    with pytest.raises(ParameterError, match=r"MapLearning\.keep_loop_gain = 1; allowed: True or False"):
        MapLearning(follow_speed=True, keep_loop_gain=1)  # type: ignore[arg-type]
    assert MIN_TIME_LEARNING.follow_speed and MIN_TIME_LEARNING.keep_loop_gain
