"""Unit tests of the closed loop's blocks: the measurement filter, the encoder, each allocation, guidance."""

import math

import numpy as np
import pytest

from stickslip import (
    Encoder,
    MeasurementFilter,
    Mixer,
    ParameterError,
    Path,
    PhaseAllocator,
    Primitives,
    RobotParams,
)
from stickslip.control.allocation import (
    Primitive,
    allocate,
    choose_primitive,
    phase_choose,
    phase_steer,
    wrap,
)
from stickslip.control.guidance import circle, goto, guide, polyline_distance, square
from stickslip.control.measurement import (
    PHI,
    X_BODY,
    encoder_update,
    filter_output,
    filter_push,
    filter_window,
)
from stickslip.robot.actuator import motor_speed
from stickslip.robot.plant import N_STATE

P = RobotParams()


def _state(x: float, phi: float = 0.0) -> np.ndarray:
    s = np.zeros(N_STATE)
    s[0], s[2], s[14], s[15] = x, phi, math.cos(phi), math.sin(phi)
    return s


def test_filter_is_the_mean_over_its_window():
    f = MeasurementFilter(period=5e-5, adaptive=False).block(1e-5)  # 5 steps
    xs = np.arange(1.0, 13.0)
    for x in xs:
        filter_push(f, _state(x, 0.1 * x))
    assert filter_output(f, X_BODY) == pytest.approx(np.mean(xs[-5:] * np.cos(0.1 * xs[-5:])))  # eq 21
    assert filter_output(f, PHI) == pytest.approx(0.1 * xs[-5:].mean())
    g = MeasurementFilter(period=5e-5, adaptive=False).block(1e-5)
    assert math.isnan(filter_output(g, X_BODY))  # nothing measured yet
    filter_push(g, _state(2.0))
    filter_push(g, _state(4.0))
    assert filter_output(g, X_BODY) == 3.0  # fewer steps than the window: all of them


def test_filter_window_is_one_motor_period_only_at_one_speed():
    w = motor_speed(3.0)
    assert filter_window(w, -w, 1e-5, 4060.0, 10000) == round(2 * math.pi / (w * 1e-5))
    assert filter_window(w, 0.9 * w, 1e-5, 4060.0, 10000) == 4060.0
    assert filter_window(0.0, 0.0, 1e-5, 4060.0, 10000) == 4060.0


def test_encoder_reads_angles_or_integrates_the_commanded_speeds():
    s = _state(0.0)
    s[6], s[7], s[16], s[17] = 1.0, 2.0, 100.0, -90.0
    enc = Encoder("angles").block(s)
    encoder_update(enc, s, 150.0, 150.0, 0.01)
    assert list(enc.mem[:4]) == [1.0, 2.0, 100.0, -90.0]
    blind = Encoder("commanded").block(np.zeros(N_STATE))
    encoder_update(blind, s, 150.0, -150.0, 0.01)
    assert list(blind.mem[:4]) == pytest.approx([1.5, -1.5, 150.0, -150.0])
    s[0], s[1], s[2] = 0.003, -0.002, 0.25  # either way the pose at the sample is read (map learning)
    encoder_update(blind, s, 150.0, -150.0, 0.01)
    assert list(blind.mem[4:]) == [0.003, -0.002, 0.25]
    with pytest.raises(ParameterError, match=r"Encoder\.source = 'gps'; allowed: angles, commanded"):
        Encoder("gps")


def test_mixer_and_deadzone_inverse():
    enc = Encoder().block(np.zeros(N_STATE))
    plain = Mixer().block(P, 3.0)
    assert allocate(plain, 1.0, 0.5, 3.0, 3.0, enc, 0.01) == (1.5, -0.5)
    assert allocate(plain, 3.0, 3.0, 3.0, 3.0, enc, 0.01) == (3.0, 0.0)
    dz = Mixer(2.05).block(P, 3.0)
    v_e, v_d = allocate(dz, 0.3, 0.0, 3.0, 3.0, enc, 0.01)
    assert v_e == pytest.approx(2.05 + 0.95 * 0.1) and v_d == pytest.approx(-v_e)


def test_primitive_choice_is_nearest_in_normalised_rates_and_held():
    table = (Primitive(0, 0, 0, 0), Primitive(3, -3, 3e-3, 0), Primitive(-3, 3, -3e-3, 0),
             Primitive(-3, -2.5, 0, 0.01), Primitive(2.5, 3, 0, -0.01))  # fmt: skip
    blk = Primitives(table, dwell=3).block(P, 3.0)
    assert choose_primitive(blk.prims, 0.9, 0.1) == 1 and choose_primitive(blk.prims, 0.1, -0.8) == 4
    enc = Encoder().block(np.zeros(N_STATE))
    first = allocate(blk, 3.0, 0.0, 3.0, 3.0, enc, 0.01)
    held = [allocate(blk, -3.0, 0.0, 3.0, 3.0, enc, 0.01) for _ in range(2)]
    assert first == (3.0, -3.0) and held == [(3.0, -3.0)] * 2  # held for the dwell
    assert allocate(blk, -3.0, 0.0, 3.0, 3.0, enc, 0.01) == (-3.0, 3.0)


def test_phase_allocator_picks_the_map_entry_of_the_demand():
    blk = PhaseAllocator().block(P, 3.0)
    t = blk.table
    # full forward with no yaw: a fast entry whose yaw is small
    i = phase_choose(blk, 1.0, 0.0, math.nan, 0.0, 0.0)
    assert t[i, 5] > 0.75 and abs(t[i, 6]) < 0.2
    # full positive yaw: equal spin near the relation pi (plant.md §1.7: 0.146 rad/s at (3, 3) V, Δ = π)
    j = phase_choose(blk, 0.0, 1.0, math.nan, 0.0, 0.0)
    assert t[j, 6] > 0.95 and abs(t[j, 4] - math.pi) < 0.5 and t[j, 0] == t[j, 1]
    # a tiny demand switches the motors off
    assert phase_choose(blk, 1e-4, -1e-4, math.nan, 0.0, 0.0) == -1
    enc = PhaseAllocator().block(P, 3.0)
    assert allocate(enc, 1e-4, 0.0, 3.0, 3.0, Encoder().block(np.zeros(N_STATE)), 0.01) == (0.0, 0.0)


def test_motors_off_is_a_candidate_of_the_choice_only_when_asked():
    """With ``off_choice``, a demand that every entry would meet worse than standing still switches the motors
    off; without it the nearest entry drives on (the motors are off only below the stop fraction)."""
    for off in (False, True):
        blk = PhaseAllocator(off_choice=off).block(P, 3.0)
        blk.table[:, 5], blk.table[:, 6], blk.table[:, 7] = 0.5, 0.0, 0.0  # every entry: half speed forward
        i = phase_choose(blk, -0.05, 0.0, math.nan, 0.0, 0.0)  # a little backwards
        assert (i == -1) if off else (i >= 0)
        assert phase_choose(blk, 0.4, 0.0, math.nan, 0.0, 0.0) >= 0  # a demand an entry meets better drives
    blk = PhaseAllocator(off_choice=True).block(P, 3.0)
    assert blk.table[phase_choose(blk, 1.0, 0.0, math.nan, 0.0, 0.0), 5] > 0.75
    with pytest.raises(ParameterError, match=r"PhaseAllocator\.off_choice = 1; allowed: True or False"):
        PhaseAllocator(off_choice=1)


@pytest.mark.parametrize("tau", [0.0, 0.03])
def test_phase_steering_reaches_the_relation_as_computed(tau):
    """Commanding u for one period, then none, ends at ψ + u T + ψ̇₀ τ; the steering picks u to land on ψ*."""
    blk = PhaseAllocator(tau_model=tau).block(P, 3.0)
    i = phase_choose(blk, 0.0, 1.0, math.nan, 0.0, 0.0)  # ++ near pi
    th_e, th_d, w0 = 0.2, 0.5, motor_speed(3.0)
    v_e, v_d = phase_steer(blk, i, th_e, th_d, w0, w0 + 10.0, 0.01)
    target = blk.table[i, 4]
    u = blk.mem[5]
    expected = wrap(target - (th_d - th_e) - 10.0 * tau) / 0.01
    assert u == pytest.approx(max(-60.0, min(60.0, expected)))
    assert motor_speed(abs(v_d)) - motor_speed(abs(v_e)) == pytest.approx(u, abs=1e-6)
    assert max(abs(v_e), abs(v_d)) <= 3.0


def test_phase_allocator_refuses_a_reach_the_map_cannot_give():
    with pytest.raises(ParameterError, match=r"PhaseAllocator.max_yaw = 0.5 rad/s cannot be reached"):
        PhaseAllocator(max_yaw=0.5).block(P, 3.0)
    with pytest.raises(ParameterError, match=r"PhaseAllocator\.n_relation = 2 is out of range"):
        PhaseAllocator(n_relation=2)


def test_guidance_on_a_straight_path():
    path = Path(((0.0, 0.0), (0.01, 0.0)), lookahead=1e-3)
    g = path.block()
    x_d, phi_d = guide(g, 0.0, 0.0, 0.0, 0.0)
    assert x_d == pytest.approx(path.cap) and phi_d == 0.0  # full speed ahead, no turn
    x_d, phi_d = guide(g, 0.002, 0.0005, 0.0, 0.002)
    assert phi_d < 0.0 and 0.0 < x_d - 0.002 < path.cap  # steer back to the line, slower while turning
    g2 = Path(((0.0, 0.0), (0.0, 0.01)), lookahead=1e-3).block()  # the path is to the left: a quarter turn
    x_d, phi_d = guide(g2, 0.0, 0.0, 0.0, 0.0)
    assert abs(abs(phi_d) - math.pi / 2) < 1e-9 and x_d == pytest.approx(0.0, abs=1e-12)  # turn in place


def test_goto_arrives_along_the_final_heading_and_paths_validate():
    p = goto(0.015, 0.01, 0.0, approach=3e-3)
    assert p.vertices().tolist() == [[0.0, 0.0], [0.012, 0.01], [0.015, 0.01]]
    g = p.block()
    _, phi_d = guide(g, 0.015, 0.01, 0.3, 0.0)
    assert phi_d == pytest.approx(0.0)  # arrived: the final heading
    assert square(0.01).length == pytest.approx(0.04) and circle(0.01).length == pytest.approx(0.0628, rel=1e-3)
    assert polyline_distance(square(0.01), [0.005, 0.005], [0.001, 0.005]).tolist() == pytest.approx([1e-3, 5e-3])
    with pytest.raises(ParameterError, match=r"Path.points has shape \(1, 2\); allowed: at least two"):
        Path(((0.0, 0.0),))
    with pytest.raises(ParameterError, match=r"radius = 0\.0 is out of range"):
        circle(0.0)


def test_inputs_the_blocks_would_ignore_are_refused():
    from stickslip.control.design import default_design, make_controllers, make_identifiers

    with pytest.raises(ParameterError, match=r"Path\.heading with closed = True"):
        Path(((0.0, 0.0), (0.01, 0.0)), closed=True, heading=1.0)
    with pytest.raises(ParameterError, match=r"Path\.reverse = 'no'; allowed: True or False"):
        Path(((0.0, 0.0), (0.01, 0.0)), reverse="no")  # type: ignore[arg-type]
    with pytest.raises(ParameterError, match=r"approach = 1\.0 is out of range"):
        goto(0.01, 0.0, approach=1.0)
    with pytest.raises(ParameterError, match=r"circle n = 0 is out of range"):
        circle(0.01, n=0)
    with pytest.raises(ParameterError, match=r"must be a stickslip\.robot\.maps\.phase_map Dataset"):
        PhaseAllocator(phase_map=5)  # type: ignore[arg-type]
    from stickslip.robot.maps import phase_map

    bad = phase_map(P, voltages=(3.0,), n_relation=8, spins=("++",))
    bad["forward_speed"][0, 0, 1] = math.nan
    with pytest.raises(ParameterError, match="forward_speed has NaN or inf"):
        PhaseAllocator(phase_map=bad)
    with pytest.raises(ParameterError, match=r"gives no forward motion \(largest .*allowed: a robot that moves"):
        PhaseAllocator().block(RobotParams(mu=5.0), 3.0)
    d = default_design()
    ct, cr = make_controllers(d, "fixed")
    from stickslip import run_closed_loop

    with pytest.raises(ParameterError, match="x_d and phi_d with a path"):
        run_closed_loop(P, 0.02, None, ct, cr, *make_identifiers(d), path=square(0.01), t_end=1.0)
    with pytest.raises(ParameterError, match=r"t_end = 1\.0 s is 100 samples at ts = 0\.01 s but the references"):
        run_closed_loop(P, np.zeros(50), np.zeros(50), ct, cr, *make_identifiers(d), t_end=1.0)
    with pytest.raises(ParameterError, match=r"t_change = 99\.0 is out of range"):
        run_closed_loop(P, 0.0, 0.0, ct, cr, *make_identifiers(d), t_end=1.0, params_after=P, t_change=99.0)


def test_the_phase_map_applies_the_motor_gain():
    from stickslip.robot.maps import phase_map

    a = phase_map(P, voltages=(3.0,), relations=(math.pi,), spins=("++",))
    b = phase_map(RobotParams(motor_gain=0.9), voltages=(3.0,), relations=(math.pi,), spins=("++",))
    # 0.9 of the speed is 0.81 of the force: much less yaw
    assert float(b.yaw_rate.squeeze()) < 0.6 * float(a.yaw_rate.squeeze())


def test_a_stuck_robot_has_not_run_a_closed_path():
    from stickslip.control.metrics import path_metrics
    from tests.helpers import closed_loop_log

    path = circle(0.01)
    stuck = closed_loop_log()  # at the origin, the start (and end) of the circle, for 10 s
    m = path_metrics(stuck, path)
    assert m["progress"] == 0.0 and m["cross_track_rms"] < 1e-12 and math.isnan(m["time_within_0.5mm"])
