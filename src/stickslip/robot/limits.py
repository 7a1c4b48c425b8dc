"""What a robot can physically do, from its own phase map: top speeds, top yaw rates, and the bounds they set.

A robot's steady motions are the entries of its phase map (:func:`stickslip.robot.maps.phase_map`: every spin,
voltage magnitude and phase relation). Its *limits* are the extremes over all entries: the top forward and
backward speeds, the top yaw rates either way, the top lateral and planar speeds (:class:`RobotLimits`).

The *limit response* to a reference is that of a point which moves at exactly those top speeds towards the
reference as it is now, and holds it once there: the minimum-time response of a controller that knows the
reference up to the present (not its future) and the robot's top speeds, and has no dynamics of its own (it
reaches top speed at once). Its IAE, computed on the controller's samples with the same trapezoidal rule as the
tracking metrics (:func:`stickslip.control.metrics.tracking_metrics`), is the *limit IAE* every controller's
score is compared with: ``limit_ratio = IAE / limit IAE`` ≥ 1 says how far a controller is from what the
robot can do.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np
import xarray as xr
from numpy.typing import ArrayLike, NDArray
from scipy.integrate import trapezoid

from stickslip.common.validation import ParameterError

__all__ = [
    "STRAIGHT_YAW",
    "RobotLimits",
    "goto_time_bound",
    "limit_iae",
    "limit_response",
    "robot_limits",
    "turn_drive_turn_time",
    "turn_time",
    "widest",
]

STRAIGHT_YAW = 0.02
"""|yaw rate| [rad/s] below which an entry counts as keeping its heading (the practical reference speeds)."""


@dataclass(frozen=True)
class RobotLimits:
    """A robot's top steady rates over all entries of its phase map (all magnitudes ≥ 0).

    Attributes:
        forward, backward: top forward and backward speeds [m/s].
        yaw_ccw, yaw_cw: top yaw rates counter-clockwise (φ increasing) and clockwise [rad/s].
        lateral: top |lateral speed| [m/s].
        planar: top speed in the plane, max √(forward² + lateral²) [m/s].
        forward_straight, backward_straight: top forward and backward speeds among the entries whose
            |yaw rate| ≤ :data:`STRAIGHT_YAW` (0 if none): a practical reference, *not* a bound (a controller can
            beat it by driving with some yaw and correcting).
    """

    forward: float
    backward: float
    yaw_ccw: float
    yaw_cw: float
    lateral: float
    planar: float
    forward_straight: float = 0.0
    backward_straight: float = 0.0

    @property
    def top_speed(self) -> float:
        """The larger of the top forward and backward speeds [m/s]."""
        return max(self.forward, self.backward)

    @property
    def top_yaw(self) -> float:
        """The larger of the top yaw rates either way [rad/s]."""
        return max(self.yaw_ccw, self.yaw_cw)


def widest(*limits: RobotLimits) -> RobotLimits:
    """The limits of a robot that may be any of ``limits`` (each field the largest): the bound of a run whose
    robot changes on the way (a μ step, a payload)."""
    if not limits:
        raise ParameterError("widest: no limits given; allowed: one RobotLimits or more")
    names = [f.name for f in dataclasses.fields(RobotLimits)]
    return RobotLimits(**{n: max(getattr(lim, n) for lim in limits) for n in names})


def robot_limits(phase_map: xr.Dataset) -> RobotLimits:
    """The limits of the robot whose phase map is ``phase_map`` (a :func:`~stickslip.robot.maps.phase_map`
    Dataset with ``forward_speed``, ``lateral_speed`` [m/s] and ``yaw_rate`` [rad/s]).

    Raises:
        ParameterError: not such a Dataset, non-finite rates, or a robot that cannot move (both top speeds 0:
            no bound exists, no controller can track anything).
    """
    need = ("forward_speed", "lateral_speed", "yaw_rate")
    if not isinstance(phase_map, xr.Dataset) or any(v not in phase_map.data_vars for v in need):
        raise ParameterError(
            f"robot_limits phase_map must be a phase_map Dataset with {', '.join(need)}; "
            f"got {type(phase_map).__name__}"
        )
    f = np.asarray(phase_map["forward_speed"].values, dtype=float).ravel()
    lat = np.asarray(phase_map["lateral_speed"].values, dtype=float).ravel()
    r = np.asarray(phase_map["yaw_rate"].values, dtype=float).ravel()
    if f.size == 0 or not (np.all(np.isfinite(f)) and np.all(np.isfinite(lat)) and np.all(np.isfinite(r))):
        raise ParameterError("robot_limits phase_map holds no rates or non-finite rates; allowed: finite rates")
    forward, backward = max(float(f.max()), 0.0), max(float(-f.min()), 0.0)
    if forward == 0.0 and backward == 0.0:
        raise ParameterError(
            "robot_limits: this robot cannot move (top forward and backward speeds are 0 over its whole phase "
            "map), so it has no speed limit to score against"
        )
    straight = np.abs(r) <= STRAIGHT_YAW
    fs = f[straight]
    return RobotLimits(
        forward=forward,
        backward=backward,
        yaw_ccw=max(float(r.max()), 0.0),
        yaw_cw=max(float(-r.min()), 0.0),
        lateral=float(np.abs(lat).max()),
        planar=float(np.sqrt(f * f + lat * lat).max()),
        forward_straight=max(float(fs.max()), 0.0) if fs.size else 0.0,
        backward_straight=max(float(-fs.min()), 0.0) if fs.size else 0.0,
    )


def _samples(reference: ArrayLike, t: ArrayLike) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    r = np.asarray(reference, dtype=float)
    tt = np.asarray(t, dtype=float)
    if r.ndim != 1 or tt.ndim != 1 or r.size != tt.size or r.size < 2:
        raise ParameterError(
            f"limit response: reference and t must be 1-D of one length ≥ 2; got shapes {r.shape} and {tt.shape}"
        )
    if not (np.all(np.isfinite(r)) and np.all(np.isfinite(tt))) or np.any(np.diff(tt) <= 0.0):
        raise ParameterError("limit response: reference and t must be finite, t strictly increasing [s]")
    return r, tt


def limit_response(reference: ArrayLike, t: ArrayLike, up: float, down: float, start: float = 0.0
                   ) -> NDArray[np.float64]:  # fmt: skip
    """The limit response y(t_k) to ``reference`` r(t_k) sampled at times ``t`` [s]: from ``start``, during each
    sample interval [t_k, t_k+1] the point moves towards r(t_k) at speed ``up`` (increasing) or ``down``
    (decreasing) [units of r per s] and stops on it.

    Raises:
        ParameterError: shapes, non-finite values, or speeds that are negative, or both 0.
    """
    r, tt = _samples(reference, t)
    if not (math.isfinite(up) and math.isfinite(down)) or up < 0.0 or down < 0.0 or up + down == 0.0:
        raise ParameterError(f"limit response: up = {up!r}, down = {down!r}; allowed: finite, ≥ 0, not both 0")
    y = np.empty_like(r)
    y[0] = float(start)
    dt = np.diff(tt)
    for k in range(r.size - 1):
        y[k + 1] = y[k] + min(max(r[k] - y[k], -down * dt[k]), up * dt[k])
    return y


def limit_iae(reference: ArrayLike, t: ArrayLike, up: float, down: float, start: float = 0.0) -> float:
    """The IAE ∫|r − y| dt of the :func:`limit_response` y, by the trapezoidal rule on the samples ``t`` (as the
    tracking metrics integrate a run's error) [units of r × s]."""
    r, tt = _samples(reference, t)
    y = limit_response(r, tt, up, down, start)
    return float(trapezoid(np.abs(r - y), tt))


def turn_time(limits: RobotLimits, dphi: float) -> float:
    """The shortest time [s] to turn by ``dphi`` [rad] (modulo 2π) at the top yaw rates: counter-clockwise by
    ``dphi`` mod 2π at ``yaw_ccw``, or clockwise by the rest at ``yaw_cw`` (inf if neither is possible)."""
    ccw = dphi % (2.0 * math.pi)
    if ccw == 0.0:
        return 0.0
    times = [a / w for a, w in ((ccw, limits.yaw_ccw), (2.0 * math.pi - ccw, limits.yaw_cw)) if w > 0.0]
    return min(times) if times else math.inf


def goto_time_bound(limits: RobotLimits, dx: float, dy: float, dphi: float) -> float:
    """A lower bound on the time [s] to move a robot with ``limits`` by (``dx``, ``dy``) [m] and turn it by
    ``dphi`` [rad]: no motion is faster than the top planar speed, no turn faster than the top yaw rates."""
    d = math.hypot(dx, dy)
    return max(d / limits.planar if d > 0.0 else 0.0, turn_time(limits, dphi))


def turn_drive_turn_time(limits: RobotLimits, dx: float, dy: float, phi0: float, phi1: float) -> float:
    """The time [s] of the best turn–drive–turn plan at the top rates: turn to face the goal (forward or
    backward, whichever is faster overall), drive straight at the top speed of that direction, turn to ``phi1``
    [rad]. A plan, not a bound (driving while turning can be faster)."""
    d = math.hypot(dx, dy)
    if d == 0.0:
        return turn_time(limits, phi1 - phi0)
    bearing = math.atan2(dy, dx)
    plans = []
    for heading, speed in ((bearing, limits.forward), (bearing + math.pi, limits.backward)):
        if speed > 0.0:
            plans.append(turn_time(limits, heading - phi0) + d / speed + turn_time(limits, phi1 - heading))
    return min(plans)
