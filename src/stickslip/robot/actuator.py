"""Vibration motors: the static voltage → speed map of eq 20 (plant.md §1.2).

p(v) = 2.6 v⁵ − 26.44 v⁴ + 102.11 v³ − 200.92 v² + 253.09 v − 43.36  [rad/s], read as an odd map with a
0.2 V dead zone and the fit clamped at 3 V (it diverges above):

    Ω(V) = sign(V) · max(0, p(min(|V|, 3)))   for |V| ≥ 0.2 V,   Ω(V) = 0 otherwise.
"""

from __future__ import annotations

import numpy as np
from numba import njit
from numpy.typing import ArrayLike, NDArray

__all__ = ["OMEGA_MAX", "V_DEAD_ZONE", "V_FIT_MAX", "eccentric_force", "motor_speed", "voltage_for_speed"]

V_DEAD_ZONE = 0.2
"""Below this |V| [V] the motor does not turn (eq 20)."""
V_FIT_MAX = 3.0
"""Largest |V| [V] at which the eq 20 fit is valid; the map is held constant above it."""


@njit(cache=True)
def motor_speed_scalar(v: float) -> float:
    """Eq 20 for one voltage ``v`` [V]; returns the signed motor speed [rad/s]. Compiled; used by the loops."""
    a = abs(v)
    if a < V_DEAD_ZONE:
        return 0.0
    if a > V_FIT_MAX:
        a = V_FIT_MAX
    p = ((((2.6 * a - 26.44) * a + 102.11) * a - 200.92) * a + 253.09) * a - 43.36
    if p < 0.0:
        p = 0.0
    return p if v > 0.0 else -p


OMEGA_MAX = 154.76
"""Ω(3 V) ≈ 154.76 rad/s, the fastest speed eq 20 gives within the motors' ±3 V (plant.md T2)."""


@njit(cache=True)
def voltage_for_speed_scalar(w: float) -> float:
    """Inverse of eq 20 on its rising branch: the voltage [V] with Ω(V) = ``w`` [rad/s] (sign kept).

    |w| ≥ Ω(3 V) gives ±3 V; w = 0 gives 0 V. Ω rises monotonically on [0.2, 3] V, so bisection (40 halvings,
    a resolution of 3e-12 V) finds the one root. Compiled; the allocators use it every controller sample.
    """
    a = abs(w)
    if a <= 0.0:
        return 0.0
    lo = V_DEAD_ZONE
    hi = V_FIT_MAX
    if a >= motor_speed_scalar(hi):
        return hi if w > 0.0 else -hi
    for _ in range(40):
        mid = 0.5 * (lo + hi)
        if motor_speed_scalar(mid) < a:
            lo = mid
        else:
            hi = mid
    v = 0.5 * (lo + hi)
    return v if w > 0.0 else -v


def voltage_for_speed(w: ArrayLike) -> float | NDArray[np.float64]:
    """Voltage(s) [V] whose eq 20 speed is ``w`` [rad/s] (inverse of :func:`motor_speed` on [0.2, 3] V)."""
    arr = np.asarray(w, dtype=np.float64)
    out = np.array([voltage_for_speed_scalar(float(v)) for v in arr.ravel()])
    if arr.ndim == 0:
        return float(out[0])
    return out.reshape(arr.shape)


@njit(cache=True)
def _motor_speed_array(v: NDArray[np.float64], out: NDArray[np.float64]) -> None:
    for i in range(v.size):
        out[i] = motor_speed_scalar(v[i])


def motor_speed(V: ArrayLike) -> float | NDArray[np.float64]:
    """Motor speed Ω(V) [rad/s] for motor voltage(s) ``V`` [V] (eq 20, plant.md §1.2).

    Accepts a scalar (returns a float) or any array shape (returns an array of that shape). NaN input gives NaN.
    """
    arr = np.asarray(V, dtype=np.float64)
    flat = np.ascontiguousarray(arr).ravel()
    out = np.empty_like(flat)
    _motor_speed_array(flat, out)
    out[np.isnan(flat)] = np.nan
    if arr.ndim == 0:
        return float(out[0])
    return out.reshape(arr.shape)


def eccentric_force(m: float, r: float, omega: ArrayLike) -> float | NDArray[np.float64]:
    """Centrifugal force amplitude F = m r ω² [N] of an eccentric mass ``m`` [kg] at radius ``r`` [m]."""
    w = np.asarray(omega, dtype=np.float64)
    f = m * r * w * w
    return float(f) if f.ndim == 0 else f
