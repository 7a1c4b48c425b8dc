"""Tracking metrics of a closed-loop run, per loop, in SI units (judged on the filtered output).

=====================  ==============================================================================
iae                    ∫ |e| dt                                                       [y s]
ise                    ∫ e² dt                                                        [y² s]
settling_time          time from the last step of the reference until |e| stays within 2 % of that step
                       (|y_d(end) − y_d before it|; the initial output for a constant reference);
                       NaN when there is no step or it never settles                   [s]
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
    dt = float(t[1] - t[0]) if t.size > 1 else 0.0
    e = y_d - y
    out = {
        "iae": float(np.sum(np.abs(e)) * dt),
        "ise": float(np.sum(e * e) * dt),
        "effort": float(np.sum(u * u) * dt),
        "saturated_fraction": float(np.mean(saturated > 0.5)),
        "steady_state_error": float(np.mean(np.abs(e[int(0.9 * e.size) :]))),
    }
    changes = np.flatnonzero(np.diff(y_d) != 0.0)
    final = float(y_d[-1])
    if changes.size and np.all(y_d[changes[-1] + 1 :] == final):  # the reference ends on a constant
        i0 = changes[-1] + 1
        before = float(y_d[changes[-1]])
    else:
        i0 = 0
        before = float(y[0]) if np.all(y_d == final) else math.nan
    step = final - before
    if math.isnan(step) or step == 0.0 or not np.all(y_d[i0:] == final):
        out["settling_time"] = math.nan
        out["overshoot"] = math.nan
    else:
        outside = np.flatnonzero(np.abs(e[i0:]) > 0.02 * abs(step))
        if outside.size == 0:
            out["settling_time"] = 0.0
        elif outside[-1] == e.size - i0 - 1:
            out["settling_time"] = math.nan  # never settles within the horizon
        else:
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
