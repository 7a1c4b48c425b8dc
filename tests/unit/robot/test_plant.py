"""The plant against plant.md §3 (T1–T13), the analytic frictionless solution, convergence and symmetries."""

import math

import numpy as np
import pytest

from stickslip import ParameterError, RobotParams, motor_speed, ripple, simulate, steady_rates

P = RobotParams()
W3 = float(motor_speed(3.0))
T_RUN = 1.3  # 0.3 s settling + about one second of whole periods


def forward_speed(params=P, *, voltages=None, omegas=None, **kw):
    """Steady speed along body x [m/s] (plant.md §3: mean over whole motor periods after 0.3 s)."""
    r = simulate(params, voltages=voltages, omegas=omegas, t_end=T_RUN, **kw)
    return steady_rates(r).forward


def yaw_rate(params=P, *, voltages=None, omegas=None, t_end=T_RUN):
    return steady_rates(simulate(params, voltages=voltages, omegas=omegas, t_end=t_end)).phidot


def test_t1_statics():
    r = simulate(voltages=(0.0, 0.0), t_end=0.1)
    assert np.allclose(r.normal_forces, P.M * P.g / 3, rtol=1e-12)
    assert P.M * P.g / 3 == pytest.approx(0.02354, abs=1e-5)
    for sig in (r.X, r.Y, r.phi, r.Xdot, r.Ydot, r.phidot):
        assert np.all(sig == 0.0)


def test_t4_frictionless_translation_is_analytic():
    p = RobotParams(mu=0.0)
    w = 455.6
    r = simulate(p, omegas=(w, -w), t_end=0.2, dt=2.5e-6, record_every=40)
    F = p.m_e * p.r_e * w**2
    X_exact = 2 * F / (p.M * w**2) * np.sin(w * r.t) - 2 * F / (p.M * w) * r.t
    assert np.max(np.abs(r.X - X_exact)) <= 1e-3 * np.max(np.abs(X_exact))
    assert np.all(r.Y == 0.0) and np.all(r.phi == 0.0)


def test_t4_frictionless_rotation_rate():
    p = RobotParams(mu=0.0)
    w = 455.6
    F = p.m_e * p.r_e * w**2
    expected = -2 * p.d1 * F / (p.I * w)
    assert expected == pytest.approx(-9.46, abs=0.01)
    assert yaw_rate(p, omegas=(w, w)) == pytest.approx(expected, rel=1e-3)


def test_integrator_is_first_order_on_the_analytic_problem():
    p = RobotParams(mu=0.0)
    w = 455.6
    F = p.m_e * p.r_e * w**2
    errors = []
    for dt in (4e-5, 2e-5, 1e-5):
        r = simulate(p, omegas=(w, -w), t_end=0.1, dt=dt, record_every=int(round(1e-4 / dt)))
        X_exact = 2 * F / (p.M * w**2) * np.sin(w * r.t) - 2 * F / (p.M * w) * r.t
        errors.append(np.max(np.abs(r.X - X_exact)))
    orders = np.log2(np.array(errors[:-1]) / np.array(errors[1:]))
    # Semi-implicit Euler is first order in general; on this forced free-flight problem the error is the
    # quadrature error of the sampled forcing, which is second order.
    assert np.all(orders > 1.8) and np.all(orders < 2.2), orders


@pytest.mark.parametrize("v", [0.5, 1.0, 1.4])
def test_t5_no_motion_below_stick_threshold(v):
    r = simulate(voltages=(v, -v), t_end=1.0)
    assert abs(r.X[-1]) < 1e-6


def test_t6_translation_at_3v():
    r = simulate(voltages=(3.0, -3.0), t_end=T_RUN)
    rates = steady_rates(r)
    assert rates.forward == pytest.approx(3.42e-3, rel=0.10)
    X1 = np.interp(1.0, r.t, r.X)
    assert X1 == pytest.approx(3.0e-3, rel=0.10)
    assert np.max(np.abs(r.Y)) < 1e-9 and np.max(np.abs(r.phi)) < 1e-9
    assert forward_speed(voltages=(-3.0, 3.0)) == pytest.approx(-3.42e-3, rel=0.10)


T7 = {2.3: 1.16, 2.4: 1.69, 2.5: 2.10, 2.6: 2.58, 2.7: 2.94, 2.8: 3.19, 2.9: 3.34, 3.0: 3.42}


@pytest.mark.parametrize(("v", "mm_s"), sorted(T7.items()))
def test_t7_speed_map(v, mm_s):
    assert forward_speed(voltages=(v, -v)) * 1e3 == pytest.approx(mm_s, rel=0.15)


@pytest.mark.parametrize("v", [1.9, 2.0])
def test_t7_gain_changes_sign_near_2v(v):
    speed = forward_speed(voltages=(v, -v)) * 1e3
    assert abs(speed) < 0.5
    assert speed < 0.0  # the table's −0.23 / −0.18 mm/s: it runs backwards here


def test_t8_no_net_yaw_at_3v_rotation_mode():
    assert abs(yaw_rate(voltages=(3.0, 3.0))) < 1e-3


@pytest.mark.parametrize(("w", "rate"), [(180.0, 0.11), (190.0, 0.32), (200.0, 0.55)])
def test_t8_yaw_rate_above_slip_threshold(w, rate):
    assert yaw_rate(omegas=(w, w)) == pytest.approx(rate, rel=0.10)


def test_t8_yaw_onset():
    assert abs(yaw_rate(omegas=(160.0, 160.0))) < 0.01


def test_t8_low_friction_rotation():
    assert yaw_rate(RobotParams(mu=0.1), voltages=(3.0, 3.0)) == pytest.approx(0.82, rel=0.10)


def test_t8_unequal_pair_rotates_slowly():
    assert yaw_rate(voltages=(3.0, -1.5), t_end=3.0) == pytest.approx(0.0085, rel=0.10)


def test_t9_fast_motor_case():
    speed = forward_speed(omegas=(455.6, -455.6)) * 1e3
    assert 50.0 <= speed <= 100.0 and speed == pytest.approx(87.0, rel=0.10)
    rate = yaw_rate(omegas=(455.6, 455.6))
    assert 3.0 <= rate <= 7.0 and rate == pytest.approx(4.7, rel=0.10)


T10_MU = [0.05, 0.1, 0.2, 0.3, 0.36, 0.5, 0.7, 0.9]
T10_FAST = [101, 100, 97, 91, 87, 73, 67, 61]
T10_3V = [20.6, 19.5, 13.5, 6.0, 3.42, 0.22]


def test_t10_friction_sweep():
    fast = [forward_speed(RobotParams(mu=mu), omegas=(455.6, -455.6)) * 1e3 for mu in T10_MU]
    slow = [forward_speed(RobotParams(mu=mu), voltages=(3.0, -3.0)) * 1e3 for mu in T10_MU]
    assert fast == pytest.approx(T10_FAST, rel=0.10)
    assert slow[:6] == pytest.approx(T10_3V, rel=0.10)
    assert abs(slow[6]) < 0.05 and abs(slow[7]) < 1e-3  # "≈ 0" and "0"
    assert np.all(np.diff(fast) < 0) and np.all(np.diff(slow[:6]) < 0)


T11_K = [1e2, 1e3, 1e4, 7.25e4, 1e5, 1e6]
T11_3V = [25.1, 9.8, 3.91, 3.42, 3.39, 3.45]
T11_FAST = [70, 100, 98, 87, 86, 81]


def test_t11_leg_stiffness_sweep():
    slow = [forward_speed(RobotParams(k=k), voltages=(3.0, -3.0)) * 1e3 for k in T11_K]
    fast = [forward_speed(RobotParams(k=k), omegas=(455.6, -455.6)) * 1e3 for k in T11_K]
    assert slow == pytest.approx(T11_3V, rel=0.10)
    assert fast == pytest.approx(T11_FAST, rel=0.10)


def test_t12_convergence_in_dt():
    coarse = forward_speed(voltages=(3.0, -3.0), dt=2e-5)
    fine = forward_speed(voltages=(3.0, -3.0), dt=2.5e-6)
    assert coarse == pytest.approx(fine, rel=1e-3)


def test_t13_ripple_at_3v():
    r = simulate(voltages=(3.0, -3.0), t_end=T_RUN, record_every=1)
    p2p, freq = ripple(r, "x")
    assert p2p == pytest.approx(0.26e-3, rel=0.10)
    assert freq == pytest.approx(24.6, rel=0.01)
    assert steady_rates(r).forward / freq == pytest.approx(0.14e-3, rel=0.10)


def test_deterministic_bit_for_bit():
    a = simulate(voltages=(2.7, -1.1), t_end=0.3, phases=(0.0, 0.05))
    b = simulate(voltages=(2.7, -1.1), t_end=0.3, phases=(0.0, 0.05))
    for name in ("X", "Y", "phi", "N_a", "F_fy"):
        assert np.array_equal(getattr(a, name), getattr(b, name))


@pytest.mark.parametrize("voltages", [(3.0, -1.5), (2.5, 1.0), (3.0, 3.0), (2.9, -2.2)])
def test_motor_mirror_mirrors_y_and_phi(voltages):
    """Swapping the motors with negated voltages reflects the robot in its x–z plane: X stays, Y and φ flip."""
    ve, vd = voltages
    a = simulate(voltages=(ve, vd), t_end=1.0)
    b = simulate(voltages=(-vd, -ve), t_end=1.0)
    assert np.max(np.abs(a.phi)) > 1e-5 or ve == -vd
    assert np.allclose(b.X, a.X, rtol=1e-9, atol=1e-15)
    assert np.allclose(b.Y, -a.Y, rtol=1e-9, atol=1e-15)
    assert np.allclose(b.phi, -a.phi, rtol=1e-9, atol=1e-15)


@pytest.mark.parametrize("v", [2.5, 3.0])
def test_negating_translation_voltages_mirrors_x(v):
    """(V, −V) → (−V, V) reverses x. The leg triangle is not fore–aft symmetric (the pitch term of N_b), so
    the mirror is close but not exact."""
    a = simulate(voltages=(v, -v), t_end=1.0)
    b = simulate(voltages=(-v, v), t_end=1.0)
    assert np.max(np.abs(a.x + b.x)) <= 1e-4 * np.max(np.abs(a.x))


def test_phase_mismatch_makes_y_and_phi_drift():
    r = simulate(RobotParams(k=1e3), voltages=(3.0, -3.0), t_end=1.0, phases=(0.0, 0.05))
    assert np.max(np.abs(r.phi)) > 1e-4 and np.max(np.abs(r.Y)) > 1e-7


def test_sample_and_hold_input_matches_piecewise_runs():
    table = np.array([[3.0, -3.0], [2.5, -2.5], [0.0, 0.0]])
    held = simulate(voltages=table, sample_period=0.1, t_end=0.3, record_every=10)
    first = simulate(voltages=(3.0, -3.0), t_end=0.1, record_every=10)
    second = simulate(voltages=(2.5, -2.5), t_end=0.1, record_every=10, state=first.final_state)
    n = first.t.size
    assert np.array_equal(held.X[:n], first.X)
    assert np.array_equal(held.X[n - 1 : 2 * n - 1], second.X)
    assert np.all(held.omega_e[2 * n - 1 :] == 0.0)


def test_pair_of_sequences_equals_table():
    a = simulate(voltages=([3.0, 2.0], [-3.0, -2.0]), sample_period=0.05, t_end=0.1)
    b = simulate(voltages=np.array([[3.0, -3.0], [2.0, -2.0]]), sample_period=0.05, t_end=0.1)
    assert np.array_equal(a.X, b.X)


def test_recording_memory_follows_record_every():
    r = simulate(voltages=(3.0, -3.0), t_end=0.5, record_every=500)
    assert r.t.size == 101  # 50 000 steps / 500 + the initial sample
    assert r.t[-1] == pytest.approx(0.5)


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        (
            {"voltages": (3, -3), "t_end": 1.0, "dt": 2e-4},
            r"dt = 0.0002 s is beyond the stability limit 0.000178 s .*allowed: dt <= 0.000178",
        ),
        ({"voltages": (3, -3), "t_end": 0.0}, r"t_end = 0.0 is out of range; allowed: a finite number > 0"),
        ({"voltages": (3, -3), "t_end": -1.0}, "t_end"),
        ({"voltages": (3, -3), "omegas": (1, 1), "t_end": 1.0}, "exactly one of voltages"),
        ({"t_end": 1.0}, "exactly one of voltages"),
        ({"voltages": (3, float("nan")), "t_end": 1.0}, r"voltages\[0, d\] = nan"),
        ({"voltages": [[3, -3], [1, 1]], "t_end": 1.0}, "sample_period is required"),
        ({"voltages": [[3, -3], [1, 1]], "t_end": 1.0, "sample_period": 1.5e-5}, "whole multiple of dt"),
        ({"voltages": (3, -3), "t_end": 1.0, "record_every": 0}, "record_every = 0"),
        ({"voltages": (3, -3, 1), "t_end": 1.0}, r"shape \(3,\)"),
        (
            {"voltages": [[3, -3], [1, 1]], "t_end": 1.0, "sample_period": 0.1},
            r"voltages has 2 samples of sample_period = 0.1 s \(0.2 s\) but t_end = 1 s; allowed: at least 10 "
            r"samples, or t_end <= 0.2 s",
        ),
    ],
)
def test_bad_input_is_rejected_with_clear_error(kwargs, match):
    with pytest.raises(ParameterError, match=match):
        simulate(**kwargs)


def test_stability_limit_follows_stiffness():
    stiff = RobotParams(k=1e6)
    assert stiff.max_stable_dt < 5e-5
    with pytest.raises(ParameterError, match="dt"):
        simulate(stiff, voltages=(3, -3), t_end=0.1, dt=1e-4)
    assert math.isfinite(forward_speed(stiff, voltages=(3.0, -3.0)))
