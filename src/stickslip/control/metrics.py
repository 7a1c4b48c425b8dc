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
iae_after_arrival      ∫ |e| dt from the first sample with |e| inside the loop's band (NaN: never) [y s]
arrival_time           first time |e| is inside the band and stays there to the end (NaN: never) [s]
gains_tv               total variation Σ |ΔK| of Kp, Ki and Kd, each divided by its largest value
                       (0 for fixed gains; 3 would be one full swing of every gain)   [1]
gain_jump_max          largest change of one gain in one sample, as a fraction of its K_max (0: fixed) [1]
gain_jump_after_arrival  after the first sample inside the loop's band: the largest change of one gain
                       between two samples, as a fraction of that gain's mean |K| over those samples
                       (0 for fixed gains; NaN: never inside the band)               [1]
gains_tv_after_arrival   the same samples' total variation Σ |ΔK| / mean |K|, summed over Kp, Ki, Kd
                       (0 for fixed gains; NaN: never inside the band)               [1]
output_free_fraction   fraction of samples with every network output |o2| < 0.95, i.e. not pinned at a
                       gain bound (NaN for a fixed PID)                               [1]
limit_iae              the IAE of the robot's limit response to the same reference from the same start
                       (:mod:`stickslip.robot.limits`: moving at its top speeds towards the reference as
                       it is now); only when the robot's limits are given (not for a path's loops,
                       whose references the guidance makes from the robot's own pose)  [y s]
limit_ratio            iae / limit_iae: how far the loop is from what the robot can do (≥ 1 but for the
                       one-sample discretisation; NaN when limit_iae is 0, a reference the robot starts on) [1]
=====================  ==============================================================================

Whole-run metrics, the same for both loops (under the key ``run``):

=====================  ==============================================================================
motor_effort           ∫ (V_e² + V_d²) dt                                             [V² s]
ripple_hold            peak-to-peak of the instantaneous x (eq 21) over the last 10 % of the horizon,
                       after removing its linear trend: what the robot shakes at hold [m]
ripple_hold_phi        the same for φ                                                 [rad]
stall_time             time with an error outside its band, a motor turning (|ω| > 1 rad/s) and the
                       robot not moving: over the 0.5 s window centred on the sample (shifted to lie
                       within the run at its ends) its filtered position moves < 5 µm and its yaw
                       < 5e-4 rad (< 10 µm/s, < 1e-3 rad/s); NaN for a run shorter than the window [s]
=====================  ==============================================================================

Bands: 0.2 mm (translation) and 0.01 rad (rotation), the issue's targets.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray
from scipy.integrate import trapezoid

from stickslip.control.closed_loop import ClosedLoopResult
from stickslip.control.guidance import Path
from stickslip.robot.limits import RobotLimits, limit_iae

__all__ = ["BANDS", "LOOP_UNITS", "METRICS", "RUN_METRICS", "arrival_time", "loop_metrics", "path_metrics",
           "path_progress", "run_metrics", "stall_time", "tracking_metrics"]  # fmt: skip

LOOP_UNITS = {"translation": ("mm s", 1e3, "mm", 1e3), "rotation": ("rad s", 1.0, "rad", 1.0)}
"""Per loop: (IAE unit, IAE scale from SI, error unit, error scale from SI) used in printed summaries."""

METRICS = ("iae", "ise", "settling_time", "overshoot", "steady_state_error", "effort", "saturated_fraction")
RUN_METRICS = ("motor_effort", "ripple_hold", "ripple_hold_phi", "stall_time")
_LOOPS = {"translation": ("x_d", "x", "e_t", "u_t", "sat_t"), "rotation": ("phi_d", "phi", "e_r", "u_r", "sat_r")}
_GAINS = {"translation": ("Kp_t", "Ki_t", "Kd_t"), "rotation": ("Kp_r", "Ki_r", "Kd_r")}
_SAFETY = {"translation": ("jump_t", "o_t"), "rotation": ("jump_r", "o_r")}
"""Per loop: the logged largest one-sample gain change / K_max and largest |o2|."""
BANDS = {"translation": 2e-4, "rotation": 1e-2}
"""Error band of each loop [m], [rad]: inside it the loop has arrived (and cannot stall)."""
STALL_WINDOW = 0.5
"""Window [s] over which "not moving" is judged for ``stall_time``."""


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


def _for_good(t: NDArray[np.float64], ok: NDArray[np.bool_]) -> float:
    """The first time [s] from which ``ok`` holds to the end (0 if always, NaN if not at the end)."""
    bad = np.flatnonzero(~ok)
    if bad.size == 0:
        return 0.0
    return float(t[bad[-1] + 1]) if bad[-1] + 1 < ok.size else math.nan


def _arrival(t: NDArray[np.float64], e: NDArray[np.float64], band: float) -> tuple[float, float]:
    """(IAE after the first sample inside the band, the time from which it stays inside), NaN when never."""
    inside = np.abs(e) <= band
    if not inside.any():
        return math.nan, math.nan
    first = int(np.argmax(inside))
    iae_after = float(trapezoid(np.abs(e[first:]), t[first:])) if e.size - first > 1 else 0.0
    return iae_after, _for_good(t, inside)


def arrival_time(t: NDArray[np.float64], e: NDArray[np.float64], band: float) -> float:
    """The first time [s] from which |e| is inside ``band`` to the end (the ``arrival_time`` metric), NaN when
    never."""
    return _arrival(t, e, band)[1]


def _gain_change_after(e: NDArray[np.float64], band: float, gains: list[NDArray[np.float64]]
                       ) -> tuple[float, float]:  # fmt: skip
    """(largest one-sample |ΔK| / mean |K|, Σ |ΔK| / mean |K| over the three gains) from the first sample with
    |e| inside ``band``; NaN when never inside. A gain that is 0 throughout (Kd = 0) changes nothing."""
    inside = np.abs(e) <= band
    if not inside.any():
        return math.nan, math.nan
    first = int(np.argmax(inside))
    jump = tv = 0.0
    for k in gains:
        seg = k[first:]
        scale = float(np.mean(np.abs(seg))) if seg.size else 0.0
        if seg.size < 2 or scale == 0.0:
            continue
        d = np.abs(np.diff(seg)) / scale
        jump = max(jump, float(d.max()))
        tv += float(d.sum())
    return jump, tv


def _total_variation(k: NDArray[np.float64]) -> float:
    top = float(np.max(np.abs(k))) if k.size else 0.0
    return float(np.sum(np.abs(np.diff(k))) / top) if top > 0 else 0.0


def stall_time(result: ClosedLoopResult, window: float = STALL_WINDOW) -> float:
    """Seconds with an error outside its band, a motor turning and the robot not moving (module table)."""
    t = result.t
    if t.size < 2 or (t.size - 1) * (t[1] - t[0]) < window:
        return math.nan  # shorter than the window: "not moving" cannot be judged
    ts = float(t[1] - t[0])
    width = min(t.size - 1, max(2, round(window / ts)))
    # the window centred on each sample, shifted inwards at the ends of the run so it is always whole
    lo = np.clip(np.arange(t.size) - width // 2, 0, t.size - 1 - width)
    hi = lo + width
    moved = np.hypot(result.X_m[hi] - result.X_m[lo], result.Y_m[hi] - result.Y_m[lo])
    turned = np.abs(result.phi[hi] - result.phi[lo])
    still = (moved < 5e-6) & (turned < 5e-4)
    running = (np.abs(result.w_e) > 1.0) | (np.abs(result.w_d) > 1.0)
    outside = (np.abs(result.e_t) > BANDS["translation"]) | (np.abs(result.e_r) > BANDS["rotation"])
    return float(np.sum(still & running & outside) * ts)


def _hold_ripple(t: NDArray[np.float64], y: NDArray[np.float64]) -> float:
    if y.size < 3:
        return math.nan
    tail = max(3, y.size // 10)
    tt, yy = t[-tail:], y[-tail:]
    trend = np.polyval(np.polyfit(tt, yy, 1), tt)
    return float(np.ptp(yy - trend))


def run_metrics(result: ClosedLoopResult) -> dict[str, float]:
    """The whole-run metrics of the second module table."""
    t = result.t
    return {
        "motor_effort": float(trapezoid(result.V_e**2 + result.V_d**2, t)),
        "ripple_hold": _hold_ripple(t, result.x_raw),
        "ripple_hold_phi": _hold_ripple(t, result.phi_raw),
        "stall_time": stall_time(result),
    }


_LIMIT_RATES = {"translation": ("forward", "backward"), "rotation": ("yaw_ccw", "yaw_cw")}
"""Per loop: the fields of :class:`~stickslip.robot.limits.RobotLimits` that bound its output's rate either way."""


def loop_metrics(
    result: ClosedLoopResult, t_from: float = 0.0, limits: RobotLimits | None = None
) -> dict[str, dict[str, float]]:
    """``{loop: {metric: value}}`` for the translation and rotation loops of ``result`` (samples t ≥ ``t_from``),
    and ``run``: the whole-run metrics. With the robot's ``limits`` (whole runs only: ``t_from`` 0), each loop
    also gets ``limit_iae`` and ``limit_ratio`` (module table)."""
    out: dict[str, dict[str, float]] = {}
    sel = result.t >= t_from
    for loop, (r, y, e, u, s) in _LOOPS.items():
        m = tracking_metrics(result.t, result[r], result[y], result[u], result[s], t_from)
        m["iae_after_arrival"], m["arrival_time"] = _arrival(result.t[sel], result[e][sel], BANDS[loop])
        m["gains_tv"] = float(sum(_total_variation(result[g][sel]) for g in _GAINS[loop]))
        m["gain_jump_after_arrival"], m["gains_tv_after_arrival"] = _gain_change_after(
            result[e][sel], BANDS[loop], [result[g][sel] for g in _GAINS[loop]]
        )
        jump, peak = (result[name][sel] for name in _SAFETY[loop])
        m["gain_jump_max"] = float(np.max(jump)) if jump.size else math.nan
        m["output_free_fraction"] = (
            float(np.mean(peak < 0.95)) if peak.size and np.all(np.isfinite(peak)) else math.nan
        )
        if limits is not None and t_from == 0.0 and result.t.size >= 2:
            up, down = (getattr(limits, name) for name in _LIMIT_RATES[loop])
            bound = limit_iae(result[r], result.t, up, down, start=float(result[y][0]))
            m["limit_iae"] = bound
            m["limit_ratio"] = m["iae"] / bound if bound > 0.0 else math.nan
        out[loop] = m
    out["run"] = run_metrics(result)
    return out


def path_progress(path: Path, x: NDArray[np.float64], y: NDArray[np.float64]) -> NDArray[np.float64]:
    """Arc length [m] of the path reached at each sample: the projection on the path, searched forward from the
    segment reached so far (two segments ahead at most, as the guidance does), never decreasing. Where segments
    overlap (a path that doubles back) and are equally near, the nearest one ahead of the progress so far wins."""
    pts = path.vertices()
    cum = np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(pts, axis=0).T))])
    seg = 0
    best_s = 0.0
    out = np.empty(len(x))
    for k, (px, py) in enumerate(zip(x, y, strict=True)):
        found = []
        for i in range(seg, min(len(pts) - 1, seg + 3)):
            a, b = pts[i], pts[i + 1]
            d = b - a
            ll = float(d @ d)
            f = min(1.0, max(0.0, ((px - a[0]) * d[0] + (py - a[1]) * d[1]) / ll)) if ll > 0 else 0.0
            found.append(
                (math.hypot(a[0] + f * d[0] - px, a[1] + f * d[1] - py), i, cum[i] + f * (cum[i + 1] - cum[i]))
            )
        near = min(c[0] for c in found)
        ties = [c for c in found if c[0] <= near + 1e-12]
        # segments that overlap (a path that doubles back) tie: the nearest one ahead of the progress so far wins
        ahead = [c for c in ties if c[2] >= best_s - 1e-12]
        _, seg_k, s_k = min(ahead, key=lambda c: c[2]) if ahead else max(ties, key=lambda c: c[2])
        seg = seg_k
        best_s = max(best_s, s_k)
        out[k] = best_s
    return out


def path_metrics(result: ClosedLoopResult, path: Path, plan_time: float | None = None) -> dict[str, float]:
    """How the robot followed ``path`` (filtered position): ``progress``, the fraction of its length reached
    (searched forward like the guidance, so a robot that stays at the start of a closed path has 0, not 1);
    cross-track error (RMS, max) [m]; the distance of the final position to the path's end [m]; the first
    time [s] within 0.5 mm of the end and staying there, once the whole path was run (NaN: never); and, for a
    path with a final heading, the final heading error |φ − heading| [rad] (NaN: no heading).

    ``completion_time`` [s]: the first time the path is complete — run to its end, within 0.5 mm of the end
    and, for a path with a final heading, within 0.05 rad of it; ``complete_for_good`` [s]: from when that holds
    to the end of the run (NaN: never, or not at the end). With the plan's minimum time ``plan_time`` [s]
    (:mod:`stickslip.control.planning`): ``plan_time`` and ``time_over_plan`` = completion / plan (NaN
    without a plan)."""
    from stickslip.control.guidance import polyline_distance

    d = polyline_distance(path, result.X_m, result.Y_m)
    end = path.vertices()[-1]
    to_end = np.hypot(result.X_m - end[0], result.Y_m - end[1])
    s = path_progress(path, result.X_m, result.Y_m)
    done = s >= path.length * (1.0 - 1e-9) - 5e-4  # within 0.5 mm of the end along the path
    at_end = (to_end <= 5e-4) & done
    t_in = _for_good(result.t, at_end)
    heading_error = math.nan
    complete = at_end
    if path.heading is not None:
        errors = np.abs((result.phi - path.heading + math.pi) % (2 * math.pi) - math.pi)
        heading_error = float(errors[-1])
        complete = at_end & (errors <= 0.05)
    first = np.flatnonzero(complete)
    t_done = float(result.t[first[0]]) if first.size else math.nan
    plan = math.nan if plan_time is None else float(plan_time)
    return {
        "progress": float(s[-1] / path.length),
        "final_heading_error": heading_error,
        "cross_track_rms": float(np.sqrt(np.mean(d * d))),
        "cross_track_max": float(np.max(d)),
        "final_distance": float(to_end[-1]),
        "time_within_0.5mm": t_in,
        "completion_time": t_done,
        "complete_for_good": _for_good(result.t, complete),
        "plan_time": plan,
        "time_over_plan": t_done / plan if plan > 0.0 else math.nan,
    }
