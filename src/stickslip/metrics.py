"""Tracking metrics of a closed-loop run, per loop, in SI units (judged on the filtered output).

=====================  ==============================================================================
iae                    ∫ |e| dt (trapezoid rule, as all integrals here)               [y s]
ise                    ∫ e² dt                                                        [y² s]
settling_time          time from the last step of the reference until |e| stays within 2 % of that step
                       (|y_d(end) − y_d before it|; the initial output for a constant reference);
                       NaN when the reference does not end on a constant held for the last 10 % of
                       the horizon, or |e| is still outside the band in that last 10 %  [s]
overshoot              largest excursion past the final reference in the direction of the last step,
                       as a fraction of that step; NaN when there is no step [1]
steady_state_error     mean |e| over the last 10 % of the horizon                    [y]
effort                 ∫ u² dt of the loop's controller output                       [V² s]
saturated_fraction     fraction of samples with the controller output saturated      [1]
=====================  ==============================================================================
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray
from scipy.integrate import trapezoid

from .closed_loop import ClosedLoopResult

__all__ = ["METRICS", "loop_metrics", "tracking_metrics"]

METRICS = ("iae", "ise", "settling_time", "overshoot", "steady_state_error", "effort", "saturated_fraction")
_LOOPS = {"translation": ("x_d", "x", "e_t", "u_t", "sat_t"), "rotation": ("phi_d", "phi", "e_r", "u_r", "sat_r")}


def tracking_metrics(
    t: NDArray[np.float64],
    y_d: NDArray[np.float64],
    y: NDArray[np.float64],
    u: NDArray[np.float64],
    saturated: NDArray[np.float64],
    t_from: float = 0.0,
) -> dict[str, float]:
    """The metrics of the module table for one loop, over samples with t ≥ ``t_from``."""
    sel = t >= t_from
    t, y_d, y, u, saturated = t[sel], y_d[sel], y[sel], u[sel], saturated[sel]
    e = y_d - y
    tail = max(1, e.size // 10)
    out = {
        "iae": float(trapezoid(np.abs(e), t)),
        "ise": float(trapezoid(e * e, t)),
        "effort": float(trapezoid(u * u, t)),
        "saturated_fraction": float(np.mean(saturated > 0.5)),
        "steady_state_error": float(np.mean(np.abs(e[-tail:]))),
        "settling_time": math.nan,
        "overshoot": math.nan,
    }
    # The last step: the reference must end on a constant held for at least the last 10 % of the horizon.
    final = float(y_d[-1])
    changes = np.flatnonzero(y_d != final)
    i0 = 0 if changes.size == 0 else int(changes[-1]) + 1
    if e.size - i0 < tail:
        return {name: out[name] for name in METRICS}
    before = float(y[0]) if i0 == 0 else float(y_d[i0 - 1])
    step = final - before
    if step != 0.0:
        outside = np.flatnonzero(np.abs(e[i0:]) > 0.02 * abs(step))
        if outside.size == 0:
            out["settling_time"] = 0.0
        elif i0 + outside[-1] < e.size - tail:  # it stays inside over the last 10 % at least
            out["settling_time"] = float(t[i0 + outside[-1] + 1] - t[i0])
        past = (y[i0:] - final) * math.copysign(1.0, step)
        out["overshoot"] = float(max(0.0, past.max()) / abs(step))
    return {name: out[name] for name in METRICS}


def loop_metrics(result: ClosedLoopResult, t_from: float = 0.0) -> dict[str, dict[str, float]]:
    """``{loop: {metric: value}}`` for the translation and rotation loops of ``result``."""
    return {
        loop: tracking_metrics(result.t, result[r], result[y], result[u], result[s], t_from)
        for loop, (r, y, _e, u, s) in _LOOPS.items()
    }
