"""Measurements on recorded trajectories: steady rates over whole motor periods, ripple, period averages."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from stickslip.common.validation import ParameterError
from stickslip.robot.results import SimulationResult

__all__ = ["SteadyRates", "period_average", "ripple", "steady_rates"]


@dataclass(frozen=True)
class SteadyRates:
    """Mean rates over a steady window (plant.md §3: "mean over whole motor periods after 0.3 s").

    Attributes:
        Xdot, Ydot: world-frame mean velocity [m/s].
        phidot: mean yaw rate [rad/s].
        forward: mean velocity along the body x axis [m/s] (= d x / dt of eq 21 while φ ≈ const).
        t_start, t_stop: the window [s].
    """

    Xdot: float
    Ydot: float
    phidot: float
    forward: float
    t_start: float
    t_stop: float


def _motor_period(result: SimulationResult) -> float | None:
    """The common motor period [s] when both motors turn at one constant |ω| (else None)."""
    we = np.abs(result.omega_e[1:])
    wd = np.abs(result.omega_d[1:])
    if we.size == 0 or np.ptp(we) > 0 or np.ptp(wd) > 0 or we[0] == 0.0:
        return None
    if not math.isclose(we[0], wd[0], rel_tol=1e-12) and wd[0] != 0.0:
        return None
    return 2.0 * math.pi / float(we[0])


def steady_rates(result: SimulationResult, t_start: float = 0.3) -> SteadyRates:
    """Mean rates of ``result`` after ``t_start`` [s].

    With one constant motor speed the window is the longest whole number of motor periods (ends interpolated),
    which removes the ripple exactly; otherwise a Hann-weighted mean of the recorded velocities is used.
    """
    t = result.t
    if not (t[0] <= t_start < t[-1]):
        raise ParameterError(f"t_start = {t_start!r} must lie in [{t[0]}, {t[-1]}) s, the recorded span")
    period = _motor_period(result)
    if period is not None and (t[-1] - t_start) >= period:
        n_periods = math.floor((t[-1] - t_start) / period * (1 + 1e-12))
        t_stop = t_start + n_periods * period
        span = t_stop - t_start
        X0, X1 = np.interp([t_start, t_stop], t, result.X)
        Y0, Y1 = np.interp([t_start, t_stop], t, result.Y)
        p0, p1 = np.interp([t_start, t_stop], t, result.phi)
        x0, x1 = np.interp([t_start, t_stop], t, result.x)
        return SteadyRates(
            float((X1 - X0) / span),
            float((Y1 - Y0) / span),
            float((p1 - p0) / span),
            float((x1 - x0) / span),
            t_start,
            t_stop,
        )
    sel = t >= t_start
    w = np.hanning(int(sel.sum()) + 2)[1:-1]
    w = w / w.sum()
    c, s = np.cos(result.phi[sel]), np.sin(result.phi[sel])
    forward = result.Xdot[sel] * c + result.Ydot[sel] * s
    return SteadyRates(
        float(w @ result.Xdot[sel]),
        float(w @ result.Ydot[sel]),
        float(w @ result.phidot[sel]),
        float(w @ forward),
        t_start,
        float(t[-1]),
    )


def period_average(t: NDArray[np.float64], y: NDArray[np.float64], period: float) -> NDArray[np.float64]:
    """Causal moving average of ``y`` over the last ``period`` [s] (shorter at the start), same length as ``t``."""
    if not period > 0:
        raise ParameterError(f"period = {period!r}; allowed: > 0")
    dt = float(t[1] - t[0])
    n = max(1, int(round(period / dt)))
    c = np.concatenate([[0.0], np.cumsum(y)])
    idx = np.arange(1, y.size + 1)
    lo = np.maximum(idx - n, 0)
    return (c[idx] - c[lo]) / (idx - lo)


def ripple(result: SimulationResult, signal: str = "x", t_start: float = 0.3) -> tuple[float, float]:
    """Peak-to-peak ripple of ``signal`` [its unit] within one motor period, and the motor frequency [Hz].

    The net advance over each period (the straight line from its start to its end) is removed first; the
    result is the median over the whole periods after ``t_start``.
    """
    period = _motor_period(result)
    if period is None:
        raise ParameterError("ripple needs both motors at one constant |omega|")
    y = getattr(result, signal)
    t = result.t
    p2p = []
    t0 = t_start
    while t0 + period <= t[-1]:
        sel = (t >= t0) & (t <= t0 + period)
        ts, ys = t[sel], y[sel]
        trend = np.interp(ts, [ts[0], ts[-1]], [ys[0], ys[-1]])
        p2p.append(float(np.ptp(ys - trend)))
        t0 += period
    if not p2p:
        raise ParameterError(f"no whole motor period ({period:.4g} s) after t_start = {t_start!r}")
    return float(np.median(p2p)), 1.0 / period
