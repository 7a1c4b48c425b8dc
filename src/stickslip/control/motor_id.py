"""Online identification of the motors' lag and gain from the encoder (issue 16: what differs between robots).

The plant's motors follow their commanded speed Ω(V) (eq 20) with a first-order lag τ_m and a gain g (the
robot's ``motor_gain``, times 1 + ε for the d motor's mismatch ε; :mod:`stickslip.robot.plant`). Over one
controller period T_c at a held command Ω, a motor's speed goes from ω₀ to

    ω₁ = a ω₀ + b Ω,      a = e^(−T_c / τ_m),  b = g (1 − a)

a linear regression in (ω₀, Ω) that the encoder's readings at the samples give for free. Per motor, forgetting
least squares (factor ``1 − FORGET`` a sample) over the samples whose command moved the motor (|Ω − ω₀| ≥
``MIN_STEP`` rad/s: at a steady speed ω₁ = ω₀ = g Ω says nothing of a) estimates (a, b); then τ̂ = −T_c / ln ā (ā
the mean of the two motors' a, clipped to [0, 0.99]: τ̂ = 0 for ideal motors) and ĝ = b / (1 − a). The phase
allocator steers the relation with τ̂ in place of its fixed τ_model (:class:`~stickslip.control.allocation.
PhaseAllocator`, ``identify_motors``): on 16 robots of the training population (seed 1) with their own maps, the
min-time law went from 1.59 to 1.44 times the limit IAE (median; with the true τ_m 1.42). The gains are
identified too (:func:`motor_estimates`) but not used: commanding Ω / ĝ, so that each motor runs at the map's
speed, measured worse (1.67; the map model already absorbs a gain).

Memory (:data:`N_MOTOR`): per motor (e, d) the five forgotten sums [Σω₀², Σω₀Ω, ΣΩ², Σω₁ω₀, Σω₁Ω], then the
last command and speed per motor, then the estimates [τ̂, ĝ_e, ĝ_d] and whether a command was stored.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

__all__ = ["FORGET", "MIN_STEP", "N_MOTOR", "motor_estimates", "motor_lag", "motor_memory", "motor_observe"]

FORGET = 0.002
"""Forgetting of the sums per informative sample (a memory of about 500 such samples)."""
MIN_STEP = 5.0
"""Smallest |Ω − ω₀| [rad/s] of a sample that is learned from (3 % of the top speed at 3 V)."""
N_MOTOR = 18
_LAST = 10  # command e, command d, speed e, speed d
_TAU, _GE, _GD, _STORED = 14, 15, 16, 17


def motor_memory() -> np.ndarray:
    """A fresh memory: no samples, τ̂ = 0, ĝ = 1."""
    m = np.zeros(N_MOTOR)
    m[_GE] = 1.0
    m[_GD] = 1.0
    return m


@njit(cache=True)
def _solve(m, base):  # type: ignore[no-untyped-def]
    """(a, b, ok) of one motor's sums starting at ``base``."""
    s00, s01, s11, y0, y1 = m[base], m[base + 1], m[base + 2], m[base + 3], m[base + 4]
    det = s00 * s11 - s01 * s01
    if det <= 1e-9 * (s00 * s11 + 1e-300):
        return 0.0, 1.0, False
    a = (y0 * s11 - y1 * s01) / det
    b = (y1 * s00 - y0 * s01) / det
    return a, b, True


@njit(cache=True)
def motor_observe(m, w_e, w_d, cmd_e, cmd_d, ts):  # type: ignore[no-untyped-def]
    """One sample: the motors' speeds now ``w_e``, ``w_d`` [rad/s] end the period of the stored command; learn,
    re-estimate, then store the new commands ``cmd_e``, ``cmd_d`` [rad/s] and the speeds for the next period
    of ``ts`` [s]."""
    if m[_STORED] > 0.0:
        for k in range(2):
            base = 5 * k
            w0 = m[_LAST + 2 + k]
            c = m[_LAST + k]
            w1 = w_e if k == 0 else w_d
            if abs(c - w0) >= MIN_STEP:
                f = 1.0 - FORGET
                m[base] = f * m[base] + w0 * w0
                m[base + 1] = f * m[base + 1] + w0 * c
                m[base + 2] = f * m[base + 2] + c * c
                m[base + 3] = f * m[base + 3] + w1 * w0
                m[base + 4] = f * m[base + 4] + w1 * c
        a_e, b_e, ok_e = _solve(m, 0)
        a_d, b_d, ok_d = _solve(m, 5)
        if ok_e and ok_d:
            a = min(max(0.5 * (a_e + a_d), 0.0), 0.99)
            m[_TAU] = -ts / math.log(a) if a > 1e-6 else 0.0
            if 1.0 - a_e > 1e-3:
                m[_GE] = min(max(b_e / (1.0 - a_e), 0.5), 2.0)
            if 1.0 - a_d > 1e-3:
                m[_GD] = min(max(b_d / (1.0 - a_d), 0.5), 2.0)
    m[_LAST] = cmd_e
    m[_LAST + 1] = cmd_d
    m[_LAST + 2] = w_e
    m[_LAST + 3] = w_d
    m[_STORED] = 1.0


@njit(cache=True)
def motor_estimates(m):  # type: ignore[no-untyped-def]
    """(τ̂ [s], ĝ_e, ĝ_d): the identified lag and gains (0, 1, 1 before any informative sample)."""
    return m[_TAU], m[_GE], m[_GD]


@njit(cache=True)
def motor_lag(m):  # type: ignore[no-untyped-def]
    """τ̂ [s]: the identified lag (0 before any informative sample)."""
    return m[_TAU]
