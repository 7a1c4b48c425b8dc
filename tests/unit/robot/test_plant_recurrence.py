"""The step's cos/sin recurrence (plant.py datasheet): it tracks the exact cos/sin of the stored angles, the fast
step matches the step that called sin/cos every step, and states of every layout continue correctly."""

import math

import numpy as np
import pytest
from numba import njit

from stickslip import RobotParams, motor_speed, simulate
from stickslip.robot import plant

W3 = float(motor_speed(3.0))

# ---------------------------------------------------------------------------------------------------------------
# The step as it was before the recurrence (main at a3bad28: plant.md §1.2–1.5, sin/cos every step, friction
# rotated leg by leg into the body frame), kept verbatim as the reference. It uses state entries 0–15 only.

_M, _I, _D1, _H, _L, _MRE, _MRD, _MU, _K, _G = range(10)
_LEGX, _LEGY = 10, 13
_INV_M, _INV_I, _NB_COEF, _DIFF_COEF = range(16, 20)


@njit(cache=True)
def _old_normal_forces(p, fze, fzd, ffx, ffy, aux):  # type: ignore[no-untyped-def]
    w = p[_M] * p[_G] - fze - fzd
    nb = w * (1.0 / 3.0) + p[_NB_COEF] * ffx
    sum_ac = w - nb
    diff_ac = p[_DIFF_COEF] * (p[_D1] * (fze - fzd) - p[_H] * ffy)
    na = 0.5 * (sum_ac + diff_ac)
    nc = 0.5 * (sum_ac - diff_ac)
    aux[0] = na if na > 0.0 else 0.0
    aux[1] = nb if nb > 0.0 else 0.0
    aux[2] = nc if nc > 0.0 else 0.0
    aux[3] = ffx
    aux[4] = ffy


@njit(cache=True)
def _old_step(s, p, w_e, w_d, dt, aux):  # type: ignore[no-untyped-def]
    fe = p[_MRE] * w_e * w_e
    fd = p[_MRD] * w_d * w_d
    sin_e = math.sin(s[6])
    sin_d = math.sin(s[7])
    fx_act = -fe * sin_e + fd * sin_d
    tau_act = -p[_D1] * (fe * sin_e + fd * sin_d)
    c = s[14]
    sn = s[15]
    k = p[_K]
    ffx = 0.0
    ffy = 0.0
    tau_f = 0.0
    for i in range(3):
        fwx = -k * s[8 + 2 * i]
        fwy = -k * s[9 + 2 * i]
        fbx = c * fwx + sn * fwy
        fby = -sn * fwx + c * fwy
        ffx += fbx
        ffy += fby
        tau_f += p[_LEGX + i] * fby - p[_LEGY + i] * fbx
    fbx_total = fx_act + ffx
    s[3] += (fbx_total * c - ffy * sn) * p[_INV_M] * dt
    s[4] += (fbx_total * sn + ffy * c) * p[_INV_M] * dt
    s[5] += (tau_f + tau_act) * p[_INV_I] * dt
    s[0] += s[3] * dt
    s[1] += s[4] * dt
    s[2] += s[5] * dt
    s[6] += w_e * dt
    s[7] += w_d * dt
    _old_normal_forces(p, fe * math.cos(s[6]), fd * math.cos(s[7]), ffx, ffy, aux)
    c = math.cos(s[2])
    sn = math.sin(s[2])
    s[14] = c
    s[15] = sn
    mu = p[_MU]
    for i in range(3):
        rho_x = c * p[_LEGX + i] - sn * p[_LEGY + i]
        rho_y = sn * p[_LEGX + i] + c * p[_LEGY + i]
        sx = s[8 + 2 * i] + (s[3] - s[5] * rho_y) * dt
        sy = s[9 + 2 * i] + (s[4] + s[5] * rho_x) * dt
        limit = mu * aux[i]
        spring = k * math.sqrt(sx * sx + sy * sy)
        if spring > limit:
            scale = limit / spring
            sx *= scale
            sy *= scale
        s[8 + 2 * i] = sx
        s[9 + 2 * i] = sy


# ---------------------------------------------------------------------------------------------------------------


@njit(cache=True)
def _run(which, s, p, targets, steps_per_target, dt, every, out):  # type: ignore[no-untyped-def]
    """Drive ``s`` through the (n, 2) target speeds [rad/s] with the motors' lag; record X, Y, φ into ``out``
    every ``every`` steps; ``which``: 0 the fast step, 1 step_exact, 2 the old step. Returns the largest
    deviation of the cached cos/sin from cos/sin of the stored angles seen after any step (fast step)."""
    aux = np.zeros(plant.N_AUX)
    lag = plant.lag_factor(p, dt)
    worst = 0.0
    n = 0
    for j in range(targets.shape[0]):
        t_e, t_d = plant.motor_targets(p, targets[j, 0], targets[j, 1])
        for _ in range(steps_per_target):
            plant.motors_follow(s, t_e, t_d, lag)
            if which == 0:
                plant.step(s, p, s[16], s[17], dt, aux)
            elif which == 1:
                plant.step_exact(s, p, s[16], s[17], dt, aux)
            else:
                _old_step(s, p, s[16], s[17], dt, aux)
            n += 1
            if which == 0:
                e = max(abs(s[14] - math.cos(s[2])), abs(s[15] - math.sin(s[2])))
                e = max(e, abs(s[18] - math.cos(s[6])), abs(s[19] - math.sin(s[6])))
                e = max(e, abs(s[20] - math.cos(s[7])), abs(s[21] - math.sin(s[7])))
                worst = max(worst, e)
            if n % every == 0:
                out[n // every - 1, 0] = s[0]
                out[n // every - 1, 1] = s[1]
                out[n // every - 1, 2] = s[2]
    return worst


def _trace(which, params, targets, steps_per_target, phases=(0.0, 0.0), dt=1e-5, every=100):
    p = plant.pack_params(params)
    s = plant.initial_state(phases)
    n = len(targets) * steps_per_target
    out = np.zeros((n // every, 3))
    worst = _run(which, s, p, np.asarray(targets, dtype=np.float64), steps_per_target, dt, every, out)
    return out, worst, s


@pytest.mark.parametrize(
    ("params", "targets", "steps"),
    [
        (RobotParams(), [(455.6, 455.6)], 1_000_000),  # the highest speed of the spec (§3-1), turning at 4.7 rad/s
        (RobotParams(mu=0.0), [(1000.0, -1000.0)], 1_000_000),  # ω dt = MAX_ROTATION, frictionless
        # lagging motors whose targets change every 0.05 s: speeds vary on every step
        (RobotParams(tau_m=0.03, mismatch=0.01), [(455.6, 455.6), (-200.0, 300.0), (W3, -W3), (0.0, 455.6)] * 50,
         5_000),
    ],
)  # fmt: skip
def test_recurrence_stays_within_1e_12_of_exact_trig(params, targets, steps):
    _, worst, s = _trace(0, params, targets, steps, phases=(0.3, 1.1))
    assert len(targets) * steps >= 1_000_000
    assert worst <= 1e-12
    assert abs(s[6]) > 40.0  # the motors turned many times


CASES = [
    (RobotParams(), (W3, -W3), (0.0, 0.0)),
    (RobotParams(), (W3, W3), (0.0, math.pi)),
    (RobotParams(), (455.6, 455.6), (0.0, 0.0)),
    (RobotParams(mu=0.1), (W3, W3), (0.0, 0.0)),
    (RobotParams(k=1e3), (W3, -W3), (0.0, 0.05)),
    (RobotParams(tau_m=0.03, mismatch=0.01), (W3, -float(motor_speed(1.5))), (0.4, 2.0)),
]


@pytest.mark.parametrize(("params", "omegas", "phases"), CASES)
def test_fast_step_matches_the_sin_cos_step_over_seconds(params, omegas, phases):
    """3 s (3·10⁵ steps) of the fast step against the step before the recurrence and against step_exact."""
    fast, _, _ = _trace(0, params, [omegas], 300_000, phases)
    old, _, _ = _trace(2, params, [omegas], 300_000, phases)
    exact, _, _ = _trace(1, params, [omegas], 300_000, phases)
    for ref in (old, exact):
        assert np.max(np.abs(fast[:, :2] - ref[:, :2])) <= 1e-12  # m (the robot moves mm to cm)
        assert np.max(np.abs(fast[:, 2] - ref[:, 2])) <= 1e-10  # rad (up to 14 rad of yaw)
    assert np.max(np.abs(old)) > 1e-4


def test_resync_and_large_increments_take_the_exact_branch():
    p = plant.pack_params(RobotParams())
    aux = np.zeros(plant.N_AUX)
    s = plant.initial_state((0.2, 0.7))
    for n in range(1, plant.RESYNC_STEPS + 1):
        plant.step(s, p, 455.6, -455.6, 1e-5, aux)
        assert s[22] == n % plant.RESYNC_STEPS
    assert s[18] == math.cos(s[6]) and s[21] == math.sin(s[7])  # just recomputed
    plant.step(s, p, 2000.0, 455.6, 1e-5, aux)  # ω dt = 0.02 rad > MAX_ROTATION
    assert s[22] == 0.0 and s[19] == math.sin(s[6])


def test_interpreted_step_is_the_compiled_algorithm():
    """``step.py_func`` (the benchmark's plain-Python step) gives the compiled step's numbers bit for bit."""
    p = plant.pack_params(RobotParams(k=1e3))
    a = plant.initial_state((0.0, 0.05))
    b = a.copy()
    aux_a, aux_b = np.zeros(plant.N_AUX), np.zeros(plant.N_AUX)
    for _ in range(3000):
        plant.step(a, p, W3, -W3, 1e-5, aux_a)
        plant.step.py_func(b, p, W3, -W3, 1e-5, aux_b)
    assert np.array_equal(a, b) and np.array_equal(aux_a, aux_b)


def test_a_continued_run_is_the_uninterrupted_run_bit_for_bit():
    one = simulate(voltages=(3.0, 3.0), t_end=0.2, phases=(0.0, 2.0), record_every=10)
    first = simulate(voltages=(3.0, 3.0), t_end=0.1234, phases=(0.0, 2.0), record_every=10)
    second = simulate(voltages=(3.0, 3.0), t_end=0.0766, record_every=10, state=first.final_state)
    assert first.final_state.shape == (plant.N_STATE,) and 0 < first.final_state[22] < plant.RESYNC_STEPS
    n = first.t.size
    assert np.array_equal(one.phi[n - 1 :], second.phi) and np.array_equal(one.X[n - 1 :], second.X)


@pytest.mark.parametrize("length", [14, 16, 18])
def test_states_of_the_earlier_layouts_continue_the_run(length):
    """An 18-entry state (the layout before the recurrence; 14 and 16 before that) gets its cos/sin from the
    angles: the run continues to within rounding of the uninterrupted one."""
    p = RobotParams(tau_m=0.03)
    one = simulate(p, voltages=(3.0, 2.0), t_end=0.2, record_every=10)
    first = simulate(p, voltages=(3.0, 2.0), t_end=0.1, record_every=10)
    old = first.final_state[:length]
    if length < 18:
        old = old.copy()
        old[14:] = [math.cos(old[2]), math.sin(old[2])][: length - 14]
    second = simulate(p, voltages=(3.0, 2.0), t_end=0.1, record_every=10, state=old)
    n = first.t.size
    if length >= 18:  # motor speeds carried over
        assert np.max(np.abs(one.phi[n - 1 :] - second.phi)) <= 1e-12
        assert np.max(np.abs(one.X[n - 1 :] - second.X)) <= 1e-12
    assert np.all(np.isfinite(second.X))


def test_an_edited_state_gets_its_cos_sin_recomputed():
    s = simulate(voltages=(3.0, -3.0), t_end=0.0123).final_state.copy()
    s[6] += 1.0  # move motor e's angle; its cached cos/sin are now stale
    c = plant.complete_state(s)
    assert c[18] == math.cos(c[6]) and c[19] == math.sin(c[6]) and c[22] == 0.0
    kept = plant.complete_state(simulate(voltages=(3.0, -3.0), t_end=0.0123).final_state)
    assert kept[22] != 0.0  # a genuine final state keeps its count (bit-for-bit continuation)
