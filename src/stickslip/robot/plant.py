"""The robot's dynamics: one compiled step of plant.md §1.3–1.5 (the loops built on it are in
:mod:`stickslip.robot.loops`).

Datasheet
---------
State vector ``s`` (float64, length :data:`N_STATE`):

=====  ========  ======  ==============================================================
index  name      unit    meaning
=====  ========  ======  ==============================================================
0      X         m       world position of the centre of mass
1      Y         m       world position of the centre of mass
2      phi       rad     yaw φ
3      Xdot      m/s     world velocity
4      Ydot      m/s     world velocity
5      phidot    rad/s   yaw rate
6      theta_e   rad     angle of motor e's eccentric (0 = mass at the top)
7      theta_d   rad     angle of motor d's eccentric
8–13   s_a…s_c   m       tangential deflection of legs a, b, c (world x, y pairs)
14     cos_phi   –       cos φ, derived: kept within ~1e-14 of cos(s[2]) by every step (see below)
15     sin_phi   –       sin φ, derived, likewise
16     omega_e   rad/s   speed of motor e (follows its commanded speed with the lag tau_m)
17     omega_d   rad/s   speed of motor d
18     cos_e     –       cos θ_e, derived (like 19–21): advanced by a rotation recurrence, see below
19     sin_e     –       sin θ_e
20     cos_d     –       cos θ_d
21     sin_d     –       sin θ_d
22     n_sync    –       steps since 14–15 and 18–21 were last recomputed from the angles (0 … RESYNC_STEPS − 1)
=====  ========  ======  ==============================================================

Each slot has a named integer constant, ``S_`` and its name in capitals (:data:`S_PHI`, :data:`S_OMEGA_E`,
:data:`S_N_SYNC`; the legs' deflections :data:`S_SA_X`, :data:`S_SA_Y` … :data:`S_SC_Y`): index a state with
those, in compiled code too, never with the numbers.

Trigonometry by rotation: the angles θ_e, θ_d, φ (entries 6, 7, 2) are integrated as always, and their cosines
and sines (14–15, 18–21) are carried along: each step rotates them by the angle's actual increment δ (the
difference of the stored angles, so they follow the stored angle, rounding included), with cos δ and sin δ from
their Taylor series (|δ| ≤ :data:`MAX_ROTATION`, :data:`MAX_ROTATION_PHI` for yaw; the truncation is below
1e-17). Every :data:`RESYNC_STEPS`
steps, and on any step with a larger increment, they are recomputed exactly from the angles, so rounding cannot
accumulate: between two recomputations they stay within ~1e-14 of cos/sin of the stored angles. This replaces
six calls of sin/cos a step by a few multiplications. :func:`step_exact` is the same step with sin/cos called
every step (the reference the tests compare against). A state of full length carries the cached values and the
count, so a continued run is bit for bit the uninterrupted one; shorter (older) layouts get them from the angles
(:func:`complete_state`).

Inputs: commanded motor speeds ω_e, ω_d [rad/s] (from voltages by eq 20, :mod:`stickslip.robot.actuator`). The
motors that are not ideal (``RobotParams.tau_m``, ``mismatch``, ``motor_gain``) act before each step
(:func:`motor_targets`, :func:`motors_follow`; :func:`stickslip.robot.loops.drive`): the target speed
is motor_gain · (1, 1 + ε) · ω_cmd, and each motor's speed follows it with the exact first-order-lag update
ω ← ω + (1 − e^(−Δt/τ_m)) (target − ω) (τ_m = 0: ω = target, eq 20 as is). :func:`step` takes the speeds.
Outputs: x = X cos φ + Y sin φ (eq 21) and φ; also the normal forces N_a, N_b, N_c [N].

Equations: rigid body eqs 17–19 with the friction forces of the legs in the body frame (evaluated as their
world-frame sum and moment, the same equations); quasi-static normal forces (§1.4) from the previous step's
friction; Coulomb friction with elastic legs (§1.5). Integrator: fixed-step
semi-implicit Euler (§4): velocities from forces, then positions and motor angles from the new velocities, then
the friction update.

The step is written once, :func:`step`; the batch loops of :mod:`stickslip.robot.loops` call it, and
``step.py_func`` is the same
algorithm run by the Python interpreter (used by the benchmark, with its helpers' ``py_func``).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit
from numpy.typing import NDArray

from stickslip.robot.params import RobotParams

__all__ = [
    "MAX_ROTATION",
    "MAX_ROTATION_PHI",
    "N_AUX",
    "N_STATE",
    "N_STATE_ACCEPTED",
    "PLANT_DT",
    "RESYNC_STEPS",
    "S_COS_D",
    "S_COS_E",
    "S_COS_PHI",
    "S_N_SYNC",
    "S_OMEGA_D",
    "S_OMEGA_E",
    "S_PHI",
    "S_PHIDOT",
    "S_SA_X",
    "S_SA_Y",
    "S_SB_X",
    "S_SB_Y",
    "S_SC_X",
    "S_SC_Y",
    "S_SIN_D",
    "S_SIN_E",
    "S_SIN_PHI",
    "S_THETA_D",
    "S_THETA_E",
    "S_X",
    "S_XDOT",
    "S_Y",
    "S_YDOT",
    "body_x",
    "complete_state",
    "initial_aux",
    "initial_state",
    "lag_factor",
    "motor_targets",
    "motors_follow",
    "normal_forces",
    "pack_params",
    "step",
    "step_exact",
    "sync_trig",
]

PLANT_DT = 1e-5
"""The plant step Δt [s] (plant.md §4): the default step of every simulation, map and closed loop, and the one
place its value is written."""
N_STATE = 23
"""Length of the state vector (see the module datasheet)."""

# Slots of the state vector, by the names of the module datasheet: plain integers, so compiled code indexes with
# them at no cost (``s[S_PHI]``).
S_X, S_Y, S_PHI = 0, 1, 2
"""World position X, Y of the centre of mass [m] and yaw φ [rad]."""
S_XDOT, S_YDOT, S_PHIDOT = 3, 4, 5
"""World velocity Ẋ, Ẏ [m/s] and yaw rate φ̇ [rad/s]."""
S_THETA_E, S_THETA_D = 6, 7
"""Angles θ_e, θ_d of the motors' eccentrics [rad] (0 = mass at the top)."""
S_SA_X, S_SA_Y, S_SB_X, S_SB_Y, S_SC_X, S_SC_Y = range(8, 14)
"""Tangential deflections of legs a, b, c [m], world x and y."""
S_COS_PHI, S_SIN_PHI = 14, 15
"""cos φ, sin φ (derived, advanced by the rotation recurrence)."""
S_OMEGA_E, S_OMEGA_D = 16, 17
"""Speeds ω_e, ω_d of the motors [rad/s]."""
S_COS_E, S_SIN_E, S_COS_D, S_SIN_D = 18, 19, 20, 21
"""cos θ_e, sin θ_e, cos θ_d, sin θ_d (derived, like cos φ)."""
S_N_SYNC = 22
"""Steps since the derived cos/sin were last recomputed from the angles (0 … RESYNC_STEPS − 1)."""
_TRIG_SLOTS = (S_COS_PHI, S_SIN_PHI, S_COS_E, S_SIN_E, S_COS_D, S_SIN_D)

N_STATE_MIN = 14
"""Entries a user-given state needs: the rest (cos/sin, motor speeds) is derived or starts at 0."""
N_STATE_ACCEPTED = (14, 16, 18, N_STATE)
"""Lengths of a user-given state (:func:`complete_state`): 16 and 18 are the layouts of earlier versions."""
RESYNC_STEPS = 1000
"""Steps between exact recomputations of the cached cos/sin (entries 14–15, 18–21) from the angles."""
MAX_ROTATION = 0.01
"""Largest angle increment per step [rad] that the cos/sin recurrence takes (its Taylor truncation is below
1e-17 there); a step with a larger one recomputes them exactly. At dt = :data:`PLANT_DT` that is
|ω| ≤ 1000 rad/s."""
MAX_ROTATION_PHI = 1e-3
"""The same for yaw [rad], whose shorter series (:func:`_rotate_small`) holds to 1e-17 up to here: |φ̇| ≤ 100
rad/s at dt = :data:`PLANT_DT`."""
_SYNC_TOL = 1e-9
"""A full state whose cached cos/sin differ from the angles' by more than this is recomputed (an edited state)."""
N_AUX = 5
"""Length of the auxiliary output of :func:`step`: N_a, N_b, N_c [N], body-frame friction F_fx, F_fy [N]."""

# Indices into the packed parameter vector.
_M, _I, _D1, _H, _L, _MRE, _MRD, _MU, _K, _G = range(10)
_LEGX = 10  # x_a, x_b, x_c at 10..12
_LEGY = 13  # y_a, y_b, y_c at 13..15
_INV_M, _INV_I, _NB_COEF, _DIFF_COEF = range(16, 20)  # 1/M, 1/I, 2h/(√3 l), 2/l (precomputed)
_TAU, _GAIN, _MIS = range(20, 23)  # motor lag tau_m [s], motor_gain, mismatch of motor d
N_PARAMS = 23

_SQRT3 = math.sqrt(3.0)
_divide = np.true_divide
"""Division in the step: as a ufunc it compiles without the zero-divisor check and exception path of ``/``,
which would keep the loops from inlining the step without reference counting (the step's divisors are > 0).
Plain Python may use ``operator.truediv`` for it (the benchmark does): the same IEEE division."""


def pack_params(params: RobotParams) -> NDArray[np.float64]:
    """Pack ``params`` into the flat float64 vector the compiled loops read."""
    legs = params.leg_positions
    return np.array(
        [
            params.M,
            params.I,
            params.d1,
            params.h,
            params.l,
            params.m_e * params.r_e,
            params.m_d * params.r_d,
            params.mu,
            params.k,
            params.g,
            legs[0][0],
            legs[1][0],
            legs[2][0],
            legs[0][1],
            legs[1][1],
            legs[2][1],
            1.0 / params.M,
            1.0 / params.I,
            2.0 * params.h / (_SQRT3 * params.l),
            2.0 / params.l,
            params.tau_m,
            params.motor_gain,
            params.mismatch,
        ],
        dtype=np.float64,
    )


@njit(cache=True)
def sync_trig(s):  # type: ignore[no-untyped-def]
    """Recompute the derived cos/sin of φ, θ_e, θ_d (entries 14–15, 18–21) from the angles, in place, and restart
    the recurrence's step count (entry 22)."""
    s[S_COS_PHI] = math.cos(s[S_PHI])
    s[S_SIN_PHI] = math.sin(s[S_PHI])
    s[S_COS_E] = math.cos(s[S_THETA_E])
    s[S_SIN_E] = math.sin(s[S_THETA_E])
    s[S_COS_D] = math.cos(s[S_THETA_D])
    s[S_SIN_D] = math.sin(s[S_THETA_D])
    s[S_N_SYNC] = 0.0


def initial_state(phases: tuple[float, float] = (0.0, 0.0)) -> NDArray[np.float64]:
    """Zero state (at rest, legs relaxed) with motor angles θ_e, θ_d = ``phases`` [rad]."""
    s = np.zeros(N_STATE)
    s[S_THETA_E], s[S_THETA_D] = phases
    sync_trig(s)
    return s


def _trig_in_sync(a: NDArray[np.float64]) -> bool:
    n = a[S_N_SYNC]
    if not (0.0 <= n < RESYNC_STEPS and n == math.floor(n)):
        return False
    angles = (a[S_PHI], a[S_THETA_E], a[S_THETA_D])
    exact = np.array([f(angle) for angle in angles for f in (math.cos, math.sin)])
    return bool(np.all(np.abs(a[list(_TRIG_SLOTS)] - exact) <= _SYNC_TOL))


def complete_state(state: NDArray[np.float64]) -> NDArray[np.float64]:
    """Copy of a state vector of one of the :data:`N_STATE_ACCEPTED` lengths, with the derived entries filled in.

    Motor speeds (entries 16–17) are kept when given, else start at 0 (motors at rest). A full state (a result's
    ``final_state``) keeps its cached cos/sin and step count, so that a continued run is bit for bit the run
    that was not interrupted, unless they disagree with its angles (an edited state); shorter ones, and those,
    have them recomputed from the angles (:func:`sync_trig`).
    """
    a = np.asarray(state, dtype=np.float64)
    s = np.zeros(N_STATE)
    s[:N_STATE_MIN] = a[:N_STATE_MIN]
    if a.size >= S_OMEGA_D + 1:
        s[S_OMEGA_E : S_OMEGA_D + 1] = a[S_OMEGA_E : S_OMEGA_D + 1]
    if a.size == N_STATE and _trig_in_sync(a):
        s[S_COS_PHI : S_SIN_PHI + 1] = a[S_COS_PHI : S_SIN_PHI + 1]
        s[S_COS_E:] = a[S_COS_E:]
    else:
        sync_trig(s)
    return s


@njit(cache=True, inline="always")
def lag_factor(p, dt):  # type: ignore[no-untyped-def]
    """Per-step factor 1 − e^(−Δt/τ_m) of the motors' first-order lag (1 for ideal motors, τ_m = 0)."""
    tau = p[_TAU]
    return 1.0 if tau <= 0.0 else 1.0 - math.exp(-dt / tau)


@njit(cache=True, inline="always")
def motor_targets(p, cmd_e, cmd_d):  # type: ignore[no-untyped-def]
    """Target speeds [rad/s] of the motors for commanded speeds ``cmd_e``, ``cmd_d`` [rad/s]:
    motor_gain · (1, 1 + ε) · cmd."""
    return p[_GAIN] * cmd_e, p[_GAIN] * (1.0 + p[_MIS]) * cmd_d


@njit(cache=True, inline="always")
def motors_follow(s, t_e, t_d, lag):  # type: ignore[no-untyped-def]
    """One step of the motors' lag toward ``t_e``, ``t_d`` [rad/s] (ideal motors, ``lag`` = 1: set at once)."""
    if lag >= 1.0:
        s[S_OMEGA_E] = t_e
        s[S_OMEGA_D] = t_d
    else:
        s[S_OMEGA_E] += lag * (t_e - s[S_OMEGA_E])
        s[S_OMEGA_D] += lag * (t_d - s[S_OMEGA_D])


@njit(cache=True, inline="always")
def _normal(mg, nb_coef, diff_coef, d1, h, fze, fzd, ffx, ffy):  # type: ignore[no-untyped-def]
    """Quasi-static normal forces N_a, N_b, N_c [N] (plant.md §1.4), clipped at zero (no adhesion).

    ``mg`` = M g [N]; ``nb_coef`` = 2h/(√3 l), ``diff_coef`` = 2/l [1/m]; ``d1``, ``h`` [m]; ``fze``, ``fzd``:
    upward motor forces [N]; ``ffx``, ``ffy``: body-frame friction totals [N]. Scalars only, so that the
    compiled step inlines it without reference counting.
    """
    w = mg - fze - fzd
    nb = w * (1.0 / 3.0) + nb_coef * ffx
    sum_ac = w - nb
    diff_ac = diff_coef * (d1 * (fze - fzd) - h * ffy)
    na = 0.5 * (sum_ac + diff_ac)
    nc = 0.5 * (sum_ac - diff_ac)
    return (na if na > 0.0 else 0.0), (nb if nb > 0.0 else 0.0), (nc if nc > 0.0 else 0.0)


@njit(cache=True, inline="always")
def normal_forces(p, fze, fzd, ffx, ffy, aux):  # type: ignore[no-untyped-def]
    """:func:`_normal`'s N_a, N_b, N_c [N] for parameters ``p`` into ``aux[0:3]``, and ``ffx``, ``ffy`` [N]
    into ``aux[3:5]``."""
    aux[0], aux[1], aux[2] = _normal(p[_M] * p[_G], p[_NB_COEF], p[_DIFF_COEF], p[_D1], p[_H], fze, fzd, ffx, ffy)
    aux[3] = ffx
    aux[4] = ffy


@njit(cache=True, inline="always")
def _rotate(c, sn, d):  # type: ignore[no-untyped-def]
    """(cos, sin) of θ + ``d`` [rad] from ``c`` = cos θ, ``sn`` = sin θ, for |d| ≤ :data:`MAX_ROTATION`.

    cos d = 1 − h and sin d from their Taylor series (h to d⁶, sin d to d⁵: truncation < 1e-17 at |d| = 0.01);
    the update is written as small corrections to c and sn so that the rounding is that of one addition.
    """
    d2 = d * d
    h = d2 * (0.5 - d2 * (1.0 / 24.0 - d2 * (1.0 / 720.0)))
    sd = d * (1.0 - d2 * (1.0 / 6.0 - d2 * (1.0 / 120.0)))
    return c - (c * h + sn * sd), sn - (sn * h - c * sd)


@njit(cache=True, inline="always")
def _rotate_small(c, sn, d):  # type: ignore[no-untyped-def]
    """:func:`_rotate` for |d| ≤ :data:`MAX_ROTATION_PHI` [rad], with two terms fewer (h to d⁴, sin d to d³:
    truncation < 1e-17): yaw's rotation is on the step's longest dependency chain, so it is kept short."""
    d2 = d * d
    h = d2 * (0.5 - d2 * (1.0 / 24.0))
    sd = d * (1.0 - d2 * (1.0 / 6.0))
    return c - (c * h + sn * sd), sn - (sn * h - c * sd)


@njit(cache=True, inline="always")
def _arm(c, sn, x, y):  # type: ignore[no-untyped-def]
    """ρ = R(φ)(``x``, ``y``) [m]: a body point's offset from the CM in world axes, for c, sn = cos φ, sin φ."""
    return c * x - sn * y, sn * x + c * y


@njit(cache=True, inline="always")
def _slide(k, limit, mu_k_n, sx, sy):  # type: ignore[no-untyped-def]
    """The friction law of plant.md §1.5 on a leg's trial deflection (``sx``, ``sy``) = s* [m]: kept if
    k|s*| ≤ ``limit`` = μ N [N] (stick), else scaled back onto the friction cone by ``mu_k_n`` = μ N / k [m]
    over |s*| (slip)."""
    r = math.sqrt(sx * sx + sy * sy)
    if k * r > limit:  # slip
        scale = _divide(mu_k_n, r)  # r > 0 here
        return sx * scale, sy * scale
    return sx, sy


@njit(cache=True, inline="always")
def step(s, p, w_e, w_d, dt, aux):  # type: ignore[no-untyped-def]
    """Advance state ``s`` in place by one step ``dt`` [s] at motor speeds ``w_e``, ``w_d`` [rad/s].

    ``p`` is :func:`pack_params`'s vector; ``aux`` (length :data:`N_AUX`) receives the normal forces used for
    this step's friction update and the body-frame friction totals. No allocation. The cos/sin of the angles
    come from the state and are advanced by the rotation recurrence (module datasheet); :func:`step_exact`
    computes them with sin/cos.

    The step is latency-bound (each step needs the last one's leg deflections), so the equations are arranged
    for a short dependency chain; they are those of plant.md §1.2–1.5 and §4, regrouped.
    """
    # Actuator forces in the body frame (plant.md §1.2).
    fe = p[_MRE] * w_e * w_e
    fd = p[_MRD] * w_d * w_d
    sin_e = s[S_SIN_E]
    sin_d = s[S_SIN_D]
    fx_act = -fe * sin_e + fd * sin_d
    tau_act = -p[_D1] * (fe * sin_e + fd * sin_d)

    # Leg forces f_i = -k s_i (world frame, plant.md §1.5). Eqs 17-18 rotate the body-frame friction back into
    # the world, so they take the world sum -k Σ s_i as it is; eq 19's moment Σ (x_i f_iy - y_i f_ix) of the
    # body-frame forces is the world one Σ ρ_i × f_i with the arms ρ_i = R(φ)(x_i, y_i). The body-frame totals
    # F_fx, F_fy are for the normal forces (§1.4).
    c = s[S_COS_PHI]
    sn = s[S_SIN_PHI]
    k = p[_K]
    sax, say, sbx, sby, scx, scy = s[S_SA_X], s[S_SA_Y], s[S_SB_X], s[S_SB_Y], s[S_SC_X], s[S_SC_Y]
    rax, ray = _arm(c, sn, p[_LEGX], p[_LEGY])
    rbx, rby = _arm(c, sn, p[_LEGX + 1], p[_LEGY + 1])
    rcx, rcy = _arm(c, sn, p[_LEGX + 2], p[_LEGY + 2])
    fwx = -k * (sax + sbx + scx)
    fwy = -k * (say + sby + scy)
    ffx = c * fwx + sn * fwy
    ffy = -sn * fwx + c * fwy
    # ρ × f = k (ρ_y s_x - ρ_x s_y), with k folded into the arms (off the chain)
    ta = (k * ray) * sax - (k * rax) * say
    tb = (k * rby) * sbx - (k * rbx) * sby
    tc = (k * rcy) * scx - (k * rcx) * scy
    tau_f = ta + tb + tc

    # Eqs 17-19, then semi-implicit Euler: velocities first, positions from the new velocities.
    m_dt = p[_INV_M] * dt
    vx = s[S_XDOT] + (fx_act * c + fwx) * m_dt
    vy = s[S_YDOT] + (fx_act * sn + fwy) * m_dt
    w = s[S_PHIDOT] + (tau_f + tau_act) * (p[_INV_I] * dt)
    s[S_XDOT] = vx
    s[S_YDOT] = vy
    s[S_PHIDOT] = w
    s[S_X] += vx * dt
    s[S_Y] += vy * dt
    phi0 = s[S_PHI]
    th_e = s[S_THETA_E]
    th_d = s[S_THETA_D]
    dphi = w * dt
    s[S_PHI] = phi0 + dphi
    s[S_THETA_E] = th_e + w_e * dt
    s[S_THETA_D] = th_d + w_d * dt

    # cos/sin at the new angles: rotated by the stored angles' increments, or recomputed (module datasheet).
    # The legs' arms at the new yaw are the old ones rotated by φ̇Δt (which the stored increment equals up to
    # the rounding of φ); they are on the chain, the cached cos/sin are not.
    d_phi = s[S_PHI] - phi0
    d_e = s[S_THETA_E] - th_e
    d_d = s[S_THETA_D] - th_d
    n_sync = s[S_N_SYNC] + 1.0
    if n_sync < RESYNC_STEPS and abs(d_phi) <= MAX_ROTATION_PHI and max(abs(d_e), abs(d_d)) <= MAX_ROTATION:
        rax, ray = _rotate_small(rax, ray, dphi)
        rbx, rby = _rotate_small(rbx, rby, dphi)
        rcx, rcy = _rotate_small(rcx, rcy, dphi)
        c, sn = _rotate_small(c, sn, d_phi)
        cos_e, sin_e = _rotate(s[S_COS_E], sin_e, d_e)
        cos_d, sin_d = _rotate(s[S_COS_D], sin_d, d_d)
    else:
        c = math.cos(s[S_PHI])
        sn = math.sin(s[S_PHI])
        cos_e = math.cos(s[S_THETA_E])
        sin_e = math.sin(s[S_THETA_E])
        cos_d = math.cos(s[S_THETA_D])
        sin_d = math.sin(s[S_THETA_D])
        n_sync = 0.0
        rax, ray = _arm(c, sn, p[_LEGX], p[_LEGY])
        rbx, rby = _arm(c, sn, p[_LEGX + 1], p[_LEGY + 1])
        rcx, rcy = _arm(c, sn, p[_LEGX + 2], p[_LEGY + 2])
    s[S_COS_PHI] = c
    s[S_SIN_PHI] = sn
    s[S_COS_E] = cos_e
    s[S_SIN_E] = sin_e
    s[S_COS_D] = cos_d
    s[S_SIN_D] = sin_d
    s[S_N_SYNC] = n_sync

    # Friction update (plant.md §1.5) at the new time: N (§1.4) from the motors' vertical forces at the new
    # angles and the friction totals of the step just taken (the "previous step's friction"). Evaluating the
    # vertical forces at the new angles keeps the scheme consistent: the speed at 3 V then changes by < 0.01 %
    # from dt = 2e-5 to 2.5e-6 s (plant.md T12), against 1.3 % with the old angles.
    # Trial deflection s* = s + v Δt with the contact velocity v = (Ẋ - φ̇ ρ_y, Ẏ + φ̇ ρ_x).
    mg = p[_M] * p[_G]
    na, nb, nc = _normal(mg, p[_NB_COEF], p[_DIFF_COEF], p[_D1], p[_H], fe * cos_e, fd * cos_d, ffx, ffy)
    mu = p[_MU]
    mu_k = _divide(mu, k)
    xdt = vx * dt
    ydt = vy * dt
    sax, say = _slide(k, mu * na, mu_k * na, (sax + xdt) - dphi * ray, (say + ydt) + dphi * rax)
    sbx, sby = _slide(k, mu * nb, mu_k * nb, (sbx + xdt) - dphi * rby, (sby + ydt) + dphi * rbx)
    scx, scy = _slide(k, mu * nc, mu_k * nc, (scx + xdt) - dphi * rcy, (scy + ydt) + dphi * rcx)
    s[S_SA_X], s[S_SA_Y], s[S_SB_X], s[S_SB_Y], s[S_SC_X], s[S_SC_Y] = sax, say, sbx, sby, scx, scy
    aux[0] = na
    aux[1] = nb
    aux[2] = nc
    aux[3] = ffx
    aux[4] = ffy


@njit(cache=True)
def step_exact(s, p, w_e, w_d, dt, aux):  # type: ignore[no-untyped-def]
    """:func:`step` with every cos/sin computed by sin/cos from the angles, as the step was before the
    recurrence: the reference :func:`step` is tested against. It makes the state's cached cos/sin exact and
    sets the step count so that :func:`step` takes its recomputing branch."""
    sync_trig(s)
    s[S_N_SYNC] = RESYNC_STEPS - 1.0
    step(s, p, w_e, w_d, dt, aux)


@njit(cache=True, inline="always")
def body_x(s):  # type: ignore[no-untyped-def]
    """x = X cos φ + Y sin φ (eq 21) [m] of state ``s``: the one place eq 21 is computed."""
    return s[S_X] * s[S_COS_PHI] + s[S_Y] * s[S_SIN_PHI]


@njit(cache=True)
def initial_aux(s, p, aux):  # type: ignore[no-untyped-def]
    """:func:`step`'s ``aux`` for state ``s`` before any step: the normal forces N_a, N_b, N_c [N] (§1.4) with the
    motors' upward forces m r ω² cos θ at the state's speeds and angles and no friction yet (aux[3:5] = 0)."""
    w_e = s[S_OMEGA_E]
    w_d = s[S_OMEGA_D]
    fze = p[_MRE] * w_e * w_e * s[S_COS_E]
    fzd = p[_MRD] * w_d * w_d * s[S_COS_D]
    normal_forces(p, fze, fzd, 0.0, 0.0, aux)
