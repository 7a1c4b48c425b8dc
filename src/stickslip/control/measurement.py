"""What the controller measures: the motor-period filter of the robot's pose, and the motors' encoders.

Filter (spec control.md §3, plant.md T13). x ripples by 0.26 mm peak-to-peak at the motor frequency, so the
loops see the pose averaged over the last motor period: a moving average of x (eq 21), φ, X and Y over a
window that is one motor period while both motors turn at one speed (the ripple then averages out exactly, at
any voltage) and a fixed window otherwise (default 40.6 ms, the period at 3 V), and while no motor turns.
The compiled filter keeps running sums in a ring buffer, so each plant step costs a few additions.

Encoder. The phase-aware allocation needs the motors' phase relation. The default model is a motor encoder:
at each controller sample it reads both eccentrics' angles θ_e, θ_d [rad] and speeds ω_e, ω_d [rad/s] exactly
(a shaft encoder with a speed estimate). The option ``Encoder("commanded")`` has no sensor: it integrates the
commanded speeds Ω(V) of eq 20 from the known start angles, so it drifts with any lag, gain error or mismatch
of the real motors — the open-loop estimate a robot without encoders would have.
"""

from __future__ import annotations

import math
from collections import namedtuple
from dataclasses import dataclass

import numpy as np
from numba import njit

from stickslip.common.validation import ParameterError, check_real
from stickslip.robot.plant import S_OMEGA_D, S_OMEGA_E, S_PHI, S_THETA_D, S_THETA_E, S_X, S_Y, body_x

__all__ = [
    "PHI",
    "X_BODY",
    "X_WORLD",
    "Y_WORLD",
    "Encoder",
    "EncoderBlock",
    "FilterBlock",
    "MeasurementFilter",
    "encoder_read",
    "encoder_update",
    "filter_output",
    "filter_push",
    "filter_set_window",
    "filter_window",
]

X_BODY, PHI, X_WORLD, Y_WORLD = range(4)
"""Signals of the filter: x of eq 21 [m], φ [rad], X [m], Y [m]."""
N_SIGNALS = 4
_HEAD, _COUNT, _WINDOW, _ADAPTIVE, _FIXED = range(5)

FilterBlock = namedtuple("FilterBlock", "ring sums mem")
"""Filter state for the compiled loop: ``ring`` (L, 4) running sums after each of the last L steps, ``sums`` (4)
the running sums now, ``mem`` = [head, steps so far, window, adaptive, fixed window] (window in steps)."""


@dataclass(frozen=True)
class MeasurementFilter:
    """The moving-average measurement filter of the closed loop.

    Attributes:
        period: fixed averaging window [s], used when ``adaptive`` is off and while the motors turn at
            different speeds or not at all; default one motor period at 3 V, 2π/Ω(3 V) = 40.6 ms.
        adaptive: while both motors turn at one speed, average over one motor period at that speed.
        max_window: longest window [s].
    """

    period: float = 2.0 * math.pi / 154.76
    adaptive: bool = True
    max_window: float = 0.1

    def __post_init__(self) -> None:
        check_real("MeasurementFilter.period", self.period, low=0.0, low_open=True)
        check_real("MeasurementFilter.max_window", self.max_window, low=self.period)
        if not isinstance(self.adaptive, bool):
            raise ParameterError(f"MeasurementFilter.adaptive = {self.adaptive!r}; allowed: True or False")

    def block(self, dt: float) -> FilterBlock:
        """An empty filter for plant step ``dt`` [s]."""
        n_f = max(1, round(self.period / dt))
        n_max = max(n_f, round(self.max_window / dt))
        mem = np.array([0.0, 0.0, n_f, float(self.adaptive), n_f])
        return FilterBlock(np.zeros((n_max + 1, N_SIGNALS)), np.zeros(N_SIGNALS), mem)


@njit(cache=True)
def filter_window(w_e, w_d, dt, fallback, n_max):  # type: ignore[no-untyped-def]
    """Filter window [steps]: one motor period when both motors turn at one speed, else ``fallback`` steps.

    With unequal speeds the force pattern repeats only at the beat period, so no single motor period removes
    the ripple; the fixed window is used then, and when no motor turns.
    """
    w = max(abs(w_e), abs(w_d))
    if w <= 0.0 or abs(abs(w_e) - abs(w_d)) > 1e-9 * w:
        return fallback
    return min(max(1.0, round(2.0 * math.pi / (w * dt))), n_max)


@njit(cache=True)
def filter_set_window(f, w_e, w_d, dt):  # type: ignore[no-untyped-def]
    """Choose the window for the coming steps at commanded speeds ``w_e``, ``w_d`` [rad/s] (adaptive filter)."""
    if f.mem[_ADAPTIVE] > 0.0:
        f.mem[_WINDOW] = filter_window(w_e, w_d, dt, f.mem[_FIXED], f.ring.shape[0] - 1)


@njit(cache=True)
def filter_push(f, s):  # type: ignore[no-untyped-def]
    """Add the plant state ``s`` after a step: x (eq 21), φ, X, Y."""
    n_ring = f.ring.shape[0]
    head = int(f.mem[_HEAD])
    f.sums[X_BODY] += body_x(s)
    f.sums[PHI] += s[S_PHI]
    f.sums[X_WORLD] += s[S_X]
    f.sums[Y_WORLD] += s[S_Y]
    for j in range(N_SIGNALS):
        f.ring[head, j] = f.sums[j]
    f.mem[_HEAD] = (head + 1) % n_ring
    f.mem[_COUNT] += 1.0


@njit(cache=True)
def filter_output(f, j):  # type: ignore[no-untyped-def]
    """Mean of signal ``j`` over the last ``window`` steps (all steps so far if fewer; NaN before any step)."""
    n_ring = f.ring.shape[0]
    count = int(f.mem[_COUNT])
    if count == 0:
        return math.nan
    window = min(int(f.mem[_WINDOW]), n_ring - 1)
    if count <= window:
        return f.sums[j] / count
    return (f.sums[j] - f.ring[(int(f.mem[_HEAD]) - 1 - window) % n_ring, j]) / window


_ENC_SOURCES = ("angles", "commanded")

EncoderBlock = namedtuple("EncoderBlock", "mode mem")
"""Encoder for the compiled loop: ``mode`` 0 (angles) or 1 (commanded), ``mem`` = [θ̂_e, θ̂_d, ω̂_e, ω̂_d, X, Y, φ]:
the motors' angles [rad] and speeds [rad/s], then the robot's pose at the sample [m, m, rad] (the position
measurement, unfiltered; the phase allocator's map learning differences it)."""


@dataclass(frozen=True)
class Encoder:
    """How the loop knows the motors' angles and speeds (module docstring).

    Attributes:
        source: ``"angles"`` (a motor encoder: exact angles and speeds at each sample) or ``"commanded"``
            (no sensor: integrate the commanded eq 20 speeds).
    """

    source: str = "angles"

    def __post_init__(self) -> None:
        if self.source not in _ENC_SOURCES:
            raise ParameterError(f"Encoder.source = {self.source!r}; allowed: {', '.join(_ENC_SOURCES)}")

    def block(self, state: np.ndarray) -> EncoderBlock:
        """An encoder that starts from the angles and speeds of plant ``state``."""
        mem = np.array([state[S_THETA_E], state[S_THETA_D], state[S_OMEGA_E], state[S_OMEGA_D], state[S_X],
                        state[S_Y], state[S_PHI]])  # fmt: skip
        return EncoderBlock(_ENC_SOURCES.index(self.source), mem)


@njit(cache=True)
def encoder_update(enc, s, w_cmd_e, w_cmd_d, ts):  # type: ignore[no-untyped-def]
    """After a controller period ``ts`` [s] at commanded speeds ``w_cmd_*`` [rad/s]: read, or estimate, the
    motors."""
    if enc.mode == 0:
        enc.mem[0] = s[S_THETA_E]
        enc.mem[1] = s[S_THETA_D]
        enc.mem[2] = s[S_OMEGA_E]
        enc.mem[3] = s[S_OMEGA_D]
    else:
        enc.mem[0] += w_cmd_e * ts
        enc.mem[1] += w_cmd_d * ts
        enc.mem[2] = w_cmd_e
        enc.mem[3] = w_cmd_d
    enc.mem[4] = s[S_X]
    enc.mem[5] = s[S_Y]
    enc.mem[6] = s[S_PHI]


@njit(cache=True)
def encoder_read(enc, j):  # type: ignore[no-untyped-def]
    """Reading ``j``: 0 θ_e, 1 θ_d [rad], 2 ω_e, 3 ω_d [rad/s]."""
    return enc.mem[j]
