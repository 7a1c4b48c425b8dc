"""A robot's limits from its phase map, and the limit response and IAE they set, against hand computations."""

import math

import numpy as np
import pytest
import xarray as xr

from stickslip import ParameterError
from stickslip.robot.limits import (
    goto_time_bound,
    limit_iae,
    limit_response,
    robot_limits,
    turn_drive_turn_time,
    turn_time,
)


def synthetic_map(forward, lateral, yaw) -> xr.Dataset:
    dims = ("spin", "voltage", "relation")
    shape = (1, 1, len(forward))
    return xr.Dataset({
        "forward_speed": (dims, np.reshape(forward, shape)),
        "lateral_speed": (dims, np.reshape(lateral, shape)),
        "yaw_rate": (dims, np.reshape(yaw, shape)),
    })  # fmt: skip


def test_limits_are_the_extremes_over_every_entry():
    lim = robot_limits(synthetic_map([5e-3, -2e-3, 1e-3, 4e-3], [0.0, 1e-3, -3e-3, 3e-3], [0.0, 0.01, -0.3, 0.2]))
    assert lim.forward == 5e-3 and lim.backward == 2e-3
    assert lim.yaw_ccw == 0.2 and lim.yaw_cw == 0.3
    assert lim.lateral == 3e-3
    assert lim.planar == pytest.approx(5e-3)  # 5 mm/s straight beats √(4² + 3²) = 5 mm/s only by rounding
    assert lim.forward_straight == 5e-3 and lim.backward_straight == 2e-3  # both within |yaw| ≤ 0.02
    assert lim.top_speed == 5e-3 and lim.top_yaw == 0.3


def test_a_robot_that_cannot_move_is_refused_with_the_reason():
    with pytest.raises(ParameterError, match="cannot move"):
        robot_limits(synthetic_map([0.0, 0.0], [1e-3, 0.0], [0.1, -0.1]))
    with pytest.raises(ParameterError, match="phase_map Dataset"):
        robot_limits(xr.Dataset({"forward_speed": ("x", [1.0])}))
    with pytest.raises(ParameterError, match="non-finite"):
        robot_limits(synthetic_map([1e-3, np.nan], [0.0, 0.0], [0.0, 0.0]))


def test_limit_iae_of_a_step_up_and_down_equals_the_hand_computation():
    # 10 mm up at 5 mm/s: arrives at 2.0 s exactly (on a sample); the error falls linearly, IAE = D²/(2 v_up)
    # = 10 mm s. Back to 0 at 5 s, down at 2 mm/s: 5 s to arrive, IAE = 100/(2·2) = 25 mm s; the trapezoid rule
    # sees the step between samples 499 and 500 as a one-sample ramp, D·ts/2 = 0.05 mm s. Total 35.05 mm s.
    ts = 0.01
    t = np.arange(0, 1201) * ts
    r = np.where(t < 5.0 - 1e-9, 10e-3, 0.0)
    y = limit_response(r, t, up=5e-3, down=2e-3)
    assert y[200] == pytest.approx(10e-3, abs=1e-15) and y[199] < 10e-3
    assert y[1000] == pytest.approx(0.0, abs=1e-15) and y[999] > 0.0
    assert limit_iae(r, t, up=5e-3, down=2e-3) == pytest.approx(35.05e-3, rel=1e-9)


def test_limit_response_follows_a_reference_it_can_keep_up_with():
    t = np.linspace(0.0, 10.0, 1001)
    r = 1e-3 * t  # a 1 mm/s ramp, slower than the 5 mm/s limit: tracked with one sample of lag from the start
    y = limit_response(r, t, up=5e-3, down=5e-3)
    assert np.allclose(y[1:], r[:-1], atol=1e-15)
    slower = limit_iae(np.full(t.size, 5e-3), t, up=1e-3, down=1e-3)
    faster = limit_iae(np.full(t.size, 5e-3), t, up=2e-3, down=2e-3)
    assert faster < slower  # a faster robot has a smaller bound


@pytest.mark.parametrize("bad", [dict(up=-1.0, down=1.0), dict(up=0.0, down=0.0), dict(up=math.inf, down=1.0)])
def test_bad_speeds_and_shapes_are_refused(bad):
    t = np.linspace(0, 1, 11)
    with pytest.raises(ParameterError, match="allowed"):
        limit_response(np.zeros(11), t, **bad)
    with pytest.raises(ParameterError, match="1-D of one length"):
        limit_response(np.zeros((11, 1)), t, 1.0, 1.0)
    with pytest.raises(ParameterError, match="strictly increasing"):
        limit_response(np.zeros(11), t[::-1], 1.0, 1.0)


def test_goto_bounds_and_the_turn_drive_turn_plan_by_hand():
    lim = robot_limits(synthetic_map([5e-3, -2e-3, 0.0], [0.0, 0.0, 0.0], [0.0, 0.0, 0.1]))  # turns ccw only
    assert turn_time(lim, math.pi / 2) == pytest.approx(math.pi / 2 / 0.1)
    assert turn_time(lim, -math.pi / 2) == pytest.approx(1.5 * math.pi / 0.1)  # the long way round
    # 15 mm ahead-left at 45°: the bound is the longer of the drive at top planar speed and the turn
    assert goto_time_bound(lim, 10e-3, 10e-3, 0.0) == pytest.approx(math.hypot(10e-3, 10e-3) / 5e-3)
    assert goto_time_bound(lim, 0.0, 0.0, math.pi) == pytest.approx(math.pi / 0.1)
    # turn-drive-turn forward: turn π/4 ccw, drive √2·10 mm at 5 mm/s, turn back -π/4 (ccw the long way, 7π/4)
    fwd = math.pi / 4 / 0.1 + math.hypot(10e-3, 10e-3) / 5e-3 + 7 * math.pi / 4 / 0.1
    assert turn_drive_turn_time(lim, 10e-3, 10e-3, 0.0, 0.0) == pytest.approx(fwd)
    assert turn_drive_turn_time(lim, 10e-3, 10e-3, 0.0, 0.0) >= goto_time_bound(lim, 10e-3, 10e-3, 0.0)
