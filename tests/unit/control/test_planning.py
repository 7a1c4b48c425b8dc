"""Motion planning on the robot's rates: the hull's gauge against hand computations, the lateral slice against a
linear program, plans of a square and of a goto against their hand-computed times, and the refusals."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.optimize import linprog

from stickslip.common.validation import ParameterError
from stickslip.control.capabilities import _lateral_slice
from stickslip.control.guidance import Path, polyline_distance, square
from stickslip.control.planning import Capabilities, Piece, Plan, plan_goto, plan_path
from stickslip.robot.limits import RobotLimits, turn_drive_turn_time

V, W = 0.007, 0.1  # [m/s], [rad/s]


def _diamond(v: float = V, w: float = W, back: float | None = None) -> Capabilities:
    """A robot that drives straight at ±v or turns on the spot at ±w (and mixes them)."""
    b = v if back is None else back
    return Capabilities.from_rates(np.array([v, -b, 0.0, 0.0]), np.array([0.0, 0.0, w, -w]))


def test_the_gauge_of_a_diamond_is_the_sum_of_driving_and_turning() -> None:
    caps = _diamond()
    for ds, dphi in ((0.01, 0.0), (-0.004, 0.3), (0.002, -1.0), (0.0, 0.5)):
        assert caps.time(ds, dphi) == pytest.approx(abs(ds) / V + abs(dphi) / W, rel=1e-9)
    assert caps.forward == pytest.approx(V) and caps.turn_rate == pytest.approx((W, W))
    v, w = caps.rates(0.01, 1.0)  # on the hull's edge: v/V + w/W = 1
    assert v / V + abs(w) / W == pytest.approx(1.0)


def test_a_bulging_hull_drives_faster_while_turning() -> None:
    caps = Capabilities.from_rates(np.array([V, -V, 0.0, 0.0, V]), np.array([0.0, 0.0, W, -W, W]))
    assert caps.time(V, W) == pytest.approx(1.0)  # the entry (V, W) itself: 1 s for V metres and W radians
    assert caps.time(-1e-3, 0.0) == pytest.approx(1e-3 / V)


def test_the_lateral_slice_matches_a_linear_program() -> None:
    rng = np.random.default_rng(3)
    f, lat, w = rng.normal(size=(3, 40)) * np.array([[5e-3], [3e-4], [0.1]])
    caps = Capabilities.from_rates(*_lateral_slice(f, lat, w))
    # the fastest turn on the spot with no lateral speed: max Σλω with Σλf = 0, Σλl = 0, Σλ ≤ 1, λ ≥ 0
    lp = linprog(-w, A_ub=np.ones((1, 40)), b_ub=[1.0], A_eq=np.vstack([f, lat]), b_eq=[0.0, 0.0])
    assert caps.turn_rate[0] == pytest.approx(-lp.fun, rel=1e-6)
    lp = linprog(-f, A_ub=np.ones((1, 40)), b_ub=[1.0], A_eq=np.vstack([w, lat]), b_eq=[0.0, 0.0])
    assert caps.forward == pytest.approx(-lp.fun, rel=1e-6)


def test_a_square_takes_its_sides_and_three_turns() -> None:
    caps = _diamond()
    plan = plan_path(square(0.01), caps, tolerance=1e-9)
    hand = 0.04 / V + 3 * (math.pi / 2) / W
    assert plan.duration == pytest.approx(hand, rel=1e-6)
    assert plan.direction == 1
    x, y, phi = plan.end
    assert (x, y) == pytest.approx((0.0, 0.0), abs=1e-12) and phi == pytest.approx(1.5 * math.pi)
    t = np.linspace(0.0, plan.duration, 2001)
    s = plan.sample(t)
    assert np.max(polyline_distance(square(0.01), s["x"], s["y"])) < 1e-8


def test_rounded_corners_stay_within_the_tolerance_and_save_time() -> None:
    caps = _diamond()
    sharp = plan_path(square(0.01), caps, tolerance=1e-9)
    round_ = plan_path(square(0.01), caps, tolerance=2e-4)
    assert round_.duration < sharp.duration
    s = round_.sample(np.linspace(0.0, round_.duration, 5001))
    assert np.max(polyline_distance(square(0.01), s["x"], s["y"])) <= 2e-4 * (1 + 1e-6)


def test_a_faster_backward_drive_is_chosen() -> None:
    caps = _diamond(back=2 * V)
    facing_back = plan_path(square(0.01), caps, tolerance=1e-9, start_heading=math.pi)
    assert facing_back.direction == -1
    assert facing_back.duration == pytest.approx(0.04 / (2 * V) + 3 * (math.pi / 2) / W, rel=1e-6)
    # facing forwards, turning round first (π / W) costs more than backing saves
    assert plan_path(square(0.01), caps, tolerance=1e-9).direction == 1


@pytest.mark.parametrize(("x", "y", "heading"), [(0.015, 0.01, 0.0), (-0.01, 0.002, 0.0), (0.0, 0.01, 3.0)])
def test_goto_lands_on_the_goal_no_slower_than_turn_drive_turn(x: float, y: float, heading: float) -> None:
    caps = _diamond()
    plan = plan_goto(x, y, heading, caps)
    ex, ey, ephi = plan.end
    assert (ex, ey) == pytest.approx((x, y), abs=1e-9)
    assert math.remainder(ephi - heading, 2 * math.pi) == pytest.approx(0.0, abs=1e-7)
    lim = RobotLimits(forward=V, backward=V, yaw_ccw=W, yaw_cw=W, lateral=0.0, planar=V)
    assert plan.duration <= turn_drive_turn_time(lim, x, y, 0.0, heading) * (1 + 1e-9)


def test_goto_drives_while_turning_when_the_hull_bulges() -> None:
    caps = Capabilities.from_rates(np.array([V, -V, 0.0, 0.0, V, V]), np.array([0.0, 0.0, W, -W, W, -W]))
    plan = plan_goto(0.05, 0.002, 0.0, caps)  # a small side step far ahead: two gentle arcs at full speed
    lim = RobotLimits(forward=V, backward=V, yaw_ccw=W, yaw_cw=W, lateral=0.0, planar=V)
    assert plan.duration < 0.95 * turn_drive_turn_time(lim, 0.05, 0.002, 0.0, 0.0)
    assert any(p.kind == "arc" for p in plan.pieces)


@pytest.mark.parametrize(
    ("call", "words"),
    [
        (lambda: Capabilities.from_rates(np.array([V, -V]), np.array([0.0, 0.0])), "both drives and turns"),
        (lambda: Capabilities.from_rates(np.array([V, -V, 0.0]), np.array([W, -W, 0.0])), "one line"),
        (lambda: Capabilities.from_map("map"), "phase_map Dataset"),  # type: ignore[arg-type]
        (lambda: plan_path(square(0.01), _diamond(), tolerance=0.0), "tolerance"),
        (lambda: plan_path(square(0.01), "caps"), "Capabilities"),  # type: ignore[arg-type]
        (lambda: plan_path(square(0.01), _diamond(), direction=2), "direction = 2"),
        (lambda: plan_goto(0.0, 0.0, 0.0, _diamond()), "goal = (0, 0)"),
        (lambda: plan_goto(0.01, 0.0, math.nan, _diamond()), "heading"),
    ],
)
def test_bad_input_is_refused_by_name(call: object, words: str) -> None:
    with pytest.raises(ParameterError, match=words.replace("(", r"\(").replace(")", r"\)")):
        call()  # type: ignore[operator]


def test_a_robot_that_cannot_drive_backwards_drives_forwards() -> None:
    caps = Capabilities.from_rates(np.array([V, 0.0, 0.0]), np.array([0.0, W, -W]))
    assert caps.backward == 0.0
    assert plan_path(square(0.01), caps).direction == 1
    with pytest.raises(ParameterError, match="backwards"):
        plan_path(square(0.01), caps, direction=-1)


def test_a_plan_says_what_it_is() -> None:
    line = plan_path(square(0.01), _diamond(), tolerance=1e-9).describe()
    assert line.startswith("plan: 52.8 s at the robot's rates, forwards: 4 straights, 3 arcs")
    assert "2 turns on the spot" in plan_goto(0.015, 0.01, 0.0, _diamond()).describe()


def test_a_path_that_doubles_back_is_driven_back_without_turning() -> None:
    caps = _diamond(back=0.5 * V)
    plan = plan_path(Path(((0.0, 0.0), (0.01, 0.0), (0.0, 0.0))), caps)
    assert plan.reversals == 1 and [p.kind for p in plan.pieces] == ["straight", "straight"]
    assert plan.duration == pytest.approx(0.01 / V + 0.01 / (0.5 * V))
    assert "changing direction 1 time" in plan.describe()
    # all the way forwards it turns round on the spot: slower
    assert plan_path(Path(((0.0, 0.0), (0.01, 0.0), (0.0, 0.0))), caps, direction=1).duration > plan.duration


@pytest.mark.parametrize("turn", [0.3, 1.5, 2.0, 2.5, 3.0, 3.14])
def test_every_corner_is_passed_within_the_tolerance(turn: float) -> None:
    pts = ((0.0, 0.0), (0.01, 0.0), (0.01 + 0.01 * math.cos(turn), 0.01 * math.sin(turn)))
    plan = plan_path(Path(pts), _diamond(), tolerance=5e-5)
    s = plan.sample(np.linspace(0.0, plan.duration, 40001))
    assert np.min(np.hypot(s["x"] - 0.01, s["y"])) <= 5e-5 * (1 + 1e-6)


def test_a_plan_refuses_what_would_not_fit_or_means_nothing() -> None:
    caps = _diamond()
    with pytest.raises(ParameterError, match=r"no segment longer than 1 nm"):
        plan_path(Path(((0.0, 0.0), (1e-12, 0.0), (1e-12, 1e-12))), caps)
    long = plan_path(Path(((0.0, 0.0), (1e3, 0.0))), caps)
    with pytest.raises(ParameterError, match=r"rows; allowed: at most"):
        long.table(1e-3)
    with pytest.raises(ParameterError, match=r"Plan.geometry ds"):
        plan_goto(0.01, 0.01, 0.0, caps, radii=(1e-3,)).geometry(0.0)
    with pytest.raises(ParameterError, match=r"Plan.sample t"):
        long.sample(np.zeros((2, 2)))
    with pytest.raises(ParameterError, match=r"Piece.duration"):
        Piece("turn", (0.0, 0.0, 0.0), 0.0, 0.1, -5.0)
    with pytest.raises(ParameterError, match=r"an arc needs"):
        Piece("arc", (0.0, 0.0, 0.0), 0.001, 0.0, 1.0)
    with pytest.raises(ParameterError, match=r"Plan.direction"):
        Plan(long.pieces, True)  # type: ignore[arg-type]
    with pytest.raises(ParameterError, match=r"radii"):
        plan_goto(0.01, 0.0, 0.0, caps, radii=0.0)  # type: ignore[arg-type]
    assert plan_goto(0.01, 0.0, 0.0, caps, radii=np.array([0.0, 1e-3])).duration > 0.0
    before = long.sample(-1.0)
    assert before["v"][0] == 0.0 and before["omega"][0] == 0.0


def test_a_goto_plan_keeps_its_heading_for_scoring() -> None:
    plan = plan_goto(0.004, 0.002, 1.0, _diamond())
    assert plan.heading == 1.0 and plan.geometry().heading == 1.0
