"""Guidance: the outer loop that turns a path in the plane into the two loops' references x_d and φ_d.

Line-of-sight guidance with a lookahead distance Δ (a "carrot" on the path). At each controller sample, from
the filtered pose (X̄, Ȳ, φ̄) [m, m, rad]:

1. project the position onto the path, searching forward from the segment reached so far (progress is kept,
   so a path that crosses itself is followed in order);
2. the carrot L is the point Δ further along the path (the end point of an open path once within Δ of it);
3. the rotation loop gets the bearing error e_r = wrap(atan2(L − P) − φ̄), as φ_d = φ̄ + e_r. With
   ``reverse`` the robot may back up towards the carrot instead (bearing error folded into ±π/2): it drives
   backwards as well as forwards (plant.md §1.7), so it never turns more than a quarter turn;
4. the translation loop gets e_t = the path length still to go, at most ``cap``, signed like the carrot's
   distance along the heading (L − P)·(cos φ̄, sin φ̄), and tapered by max(0, 1 − |e_r| / ``turn_angle``): the
   robot cannot move sideways on command, so it turns (nearly) in place before it drives. Once the carrot
   is the end point, e_t is the end point's distance along the heading (tapered likewise);
5. at the end of an open path with a final heading: once within ``arrive_radius`` of the end point, φ_d is
   the final heading and e_t the end point's distance along the heading.

The loops see references that are always near the robot (|e_t| ≤ cap, |e_r| ≤ π).
"""

from __future__ import annotations

import math
from collections import namedtuple
from dataclasses import dataclass

import numpy as np
from numba import njit
from numpy.typing import ArrayLike, NDArray

from stickslip.common.validation import ParameterError, check_real
from stickslip.control.allocation import wrap

__all__ = ["MEM_SLOTS", "GuidanceBlock", "Path", "circle", "goto", "guide", "no_guidance", "polyline_distance",
           "square"]  # fmt: skip

GuidanceBlock = namedtuple(
    "GuidanceBlock",
    "active points cum closed lookahead heading arrive reverse cap turn lateral mem mode plan hull gains",
)
"""Guidance for the compiled loop: ``active``, ``points`` (n, 2) [m], cumulative arc length ``cum`` (n) [m],
``closed``, ``lookahead`` [m], final ``heading`` [rad] (NaN: none), ``arrive`` [m], ``reverse``, ``cap`` [m],
``turn`` [rad], ``lateral`` [m] (0: none), ``mem`` = [segment reached, arrived, lateral demand (NaN: none),
feedforward forward and yaw (fractions of the reach), samples done]; ``mode`` 0 (line of sight, this module) or a
tracking law of :mod:`stickslip.control.tracking` with its ``plan`` table, ``hull`` and ``gains``."""
MEM_SLOTS = 6
"""Length of a guidance block's ``mem``."""


def _memory() -> NDArray[np.float64]:
    mem = np.zeros(MEM_SLOTS)
    mem[2] = math.nan
    return mem


def _unused() -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """The tracking fields of a block that has no tracking law: (plan, hull, gains)."""
    return np.zeros((2, 6)), np.zeros((1, 3)), np.zeros(9)


@dataclass(frozen=True)
class Path:
    """A path in the plane for the guidance loop.

    Attributes:
        points: vertices (x, y) [m], at least two distinct; the path starts at the first.
        closed: join the last vertex back to the first (a loop followed once around).
        heading: final heading [rad] at the end of an open path (None: keep the last segment's).
        lookahead: carrot distance Δ [m].
        arrive_radius: within this distance of the end the final heading is commanded [m].
        reverse: allow driving backwards to the carrot.
        cap: largest translation error handed to the loop [m] (the path still to go, capped).
        turn_angle: bearing error [rad] at which the translation error has tapered to 0.
        lateral_scale: cross-track offset [m] at which the guidance asks the allocation for the robot's full
            lateral speed (the phase map's lateral rates, ±0.38 mm/s at Table 1); 0 = no lateral demand.
    """

    points: tuple[tuple[float, float], ...]
    closed: bool = False
    heading: float | None = None
    lookahead: float = 1e-3
    arrive_radius: float = 2e-4
    reverse: bool = True
    cap: float = 1e-3
    turn_angle: float = 1.2
    lateral_scale: float = 5e-4

    def __post_init__(self) -> None:
        try:
            pts = np.asarray(self.points, dtype=np.float64)
        except (TypeError, ValueError):
            raise ParameterError("Path.points must be (x, y) pairs of numbers [m]") from None
        if pts.ndim != 2 or pts.shape[1] != 2 or pts.shape[0] < 2:
            raise ParameterError(f"Path.points has shape {pts.shape}; allowed: at least two (x, y) points")
        if not np.all(np.isfinite(pts)):
            raise ParameterError("Path.points must be finite numbers [m]")
        if np.sum(np.hypot(*np.diff(pts, axis=0).T)) <= 0.0:
            raise ParameterError("Path.points are all the same point; allowed: a path of positive length")
        check_real("Path.lookahead", self.lookahead, low=0.0, low_open=True)
        check_real("Path.arrive_radius", self.arrive_radius, low=0.0, low_open=True)
        check_real("Path.cap", self.cap, low=0.0, low_open=True)
        check_real("Path.turn_angle", self.turn_angle, low=0.0, low_open=True, high=math.pi)
        check_real("Path.lateral_scale", self.lateral_scale, low=0.0)
        if self.heading is not None:
            check_real("Path.heading", self.heading)
            if self.closed:
                raise ParameterError(
                    "Path.heading with closed = True: a closed path has no end; allowed: heading=None"
                )
        for name in ("closed", "reverse"):
            if not isinstance(getattr(self, name), bool):
                raise ParameterError(f"Path.{name} = {getattr(self, name)!r}; allowed: True or False")

    def vertices(self) -> NDArray[np.float64]:
        """(n, 2) vertices [m] with repeated points removed (and the first appended for a closed path)."""
        pts = np.asarray(self.points, dtype=np.float64)
        keep = np.concatenate([[True], np.hypot(*np.diff(pts, axis=0).T) > 0.0])
        pts = pts[keep]
        if self.closed and np.hypot(*(pts[-1] - pts[0])) > 0.0:
            pts = np.vstack([pts, pts[:1]])
        return pts

    @property
    def length(self) -> float:
        """Arc length [m]."""
        return float(np.sum(np.hypot(*np.diff(self.vertices(), axis=0).T)))

    def block(self) -> GuidanceBlock:
        """The compiled-loop record."""
        pts = np.ascontiguousarray(self.vertices())
        cum = np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(pts, axis=0).T))])
        heading = math.nan if self.heading is None else float(self.heading)
        return GuidanceBlock(True, pts, cum, bool(self.closed), float(self.lookahead), heading,
                             float(self.arrive_radius), bool(self.reverse), float(self.cap),
                             float(self.turn_angle), float(self.lateral_scale), _memory(), 0,
                             *_unused())  # fmt: skip


def no_guidance() -> GuidanceBlock:
    """The record of a loop without guidance (references given as time series)."""
    return GuidanceBlock(False, np.zeros((2, 2)), np.zeros(2), False, 1.0, math.nan, 1.0, False, 1.0, 1.0, 0.0,
                         _memory(), 0, *_unused())  # fmt: skip


def goto(x: float, y: float, heading: float = 0.0, *, approach: float = 3e-3, **options: object) -> Path:
    """A path from the origin to the goal (``x``, ``y``) [m] that arrives along the final ``heading`` [rad]: it
    passes a point ``approach`` [m] before the goal on the line of that heading, so the last turn happens
    there and the final straight corrects what the turn drifted."""
    gx, gy = check_real("x", x), check_real("y", y)
    dist = math.hypot(gx, gy)
    if dist <= 0.0:
        raise ParameterError("goto goal = (0, 0) is the start; allowed: a goal away from (0, 0)")
    check_real("approach", approach, low=0.0, high=dist, high_open=True)
    pre = (gx - approach * math.cos(heading), gy - approach * math.sin(heading))
    pts = ((0.0, 0.0), pre, (gx, gy)) if approach > 0.0 and math.hypot(*pre) > 0.0 else ((0.0, 0.0), (gx, gy))
    return Path(pts, heading=float(heading), **options)  # type: ignore[arg-type]


def square(side: float, *, start: tuple[float, float] = (0.0, 0.0), **options: object) -> Path:
    """A closed square of ``side`` [m], counter-clockwise from ``start``, first side along +x."""
    check_real("side", side, low=0.0, low_open=True)
    x0, y0 = start
    pts = ((x0, y0), (x0 + side, y0), (x0 + side, y0 + side), (x0, y0 + side))
    return Path(pts, closed=True, **options)  # type: ignore[arg-type]


def circle(radius: float, *, n: int = 72, **options: object) -> Path:
    """A closed circle of ``radius`` [m] through the origin, tangent to +x there (centre (0, radius))."""
    check_real("radius", radius, low=0.0, low_open=True)
    from stickslip.common.validation import check_int

    n = check_int("circle n", n, low=8, high=100_000)
    a = -0.5 * math.pi + np.arange(n) * (2.0 * math.pi / n)
    pts = tuple((radius * math.cos(t), radius + radius * math.sin(t)) for t in a)
    return Path(pts, closed=True, **options)  # type: ignore[arg-type]


@njit(cache=True)
def _project(points, i, px, py):  # type: ignore[no-untyped-def]
    """Closest point of segment i to (px, py): (distance², fraction along the segment)."""
    ax = points[i, 0]
    ay = points[i, 1]
    dx = points[i + 1, 0] - ax
    dy = points[i + 1, 1] - ay
    ll = dx * dx + dy * dy
    f = ((px - ax) * dx + (py - ay) * dy) / ll if ll > 0.0 else 0.0
    f = min(1.0, max(0.0, f))
    qx = ax + f * dx - px
    qy = ay + f * dy - py
    return qx * qx + qy * qy, f


@njit(cache=True)
def _point_at(points, cum, s):  # type: ignore[no-untyped-def]
    """The point at arc length ``s`` (clipped to the path)."""
    n = points.shape[0]
    if s <= 0.0:
        return points[0, 0], points[0, 1]
    if s >= cum[n - 1]:
        return points[n - 1, 0], points[n - 1, 1]
    j = 0
    while cum[j + 1] < s:
        j += 1
    seg = cum[j + 1] - cum[j]
    f = (s - cum[j]) / seg if seg > 0.0 else 0.0
    x = points[j, 0] + f * (points[j + 1, 0] - points[j, 0])
    return x, points[j, 1] + f * (points[j + 1, 1] - points[j, 1])


@njit(cache=True)
def progress(g, px, py):  # type: ignore[no-untyped-def]
    """The projection of (``px``, ``py``) on the path, searched forward from the segment reached so far (two
    segments ahead at most), which it records: (segment, fraction along it, arc length [m])."""
    pts = g.points
    n_seg = pts.shape[0] - 1
    start = int(g.mem[0])
    best = 1e300
    seg = start
    frac = 0.0
    for i in range(start, min(n_seg, start + 3)):
        d2, f = _project(pts, i, px, py)
        if d2 < best - 1e-18:
            best = d2
            seg = i
            frac = f
    g.mem[0] = seg
    return seg, frac, g.cum[seg] + frac * (g.cum[seg + 1] - g.cum[seg])


@njit(cache=True)
def guide(g, px, py, phi, x_body):  # type: ignore[no-untyped-def]
    """(x_d, φ_d) for the filtered pose (``px``, ``py``, ``phi``) and body coordinate ``x_body`` (eq 21)."""
    pts = g.points
    n_seg = pts.shape[0] - 1
    total = g.cum[n_seg]
    # 1. projection, searching forward from the segment reached (two segments ahead at most).
    seg, frac, s_here = progress(g, px, py)
    # the lateral demand: the offset to the path point in the body frame, as a fraction of lateral_scale
    if g.lateral > 0.0:
        qx = pts[seg, 0] + frac * (pts[seg + 1, 0] - pts[seg, 0])
        qy = pts[seg, 1] + frac * (pts[seg + 1, 1] - pts[seg, 1])
        e_y = -(qx - px) * math.sin(phi) + (qy - py) * math.cos(phi)
        g.mem[2] = max(-1.0, min(1.0, e_y / g.lateral))
    else:
        g.mem[2] = math.nan
    # 2. the carrot.
    lx, ly = _point_at(pts, g.cum, min(s_here + g.lookahead, total))
    ex = lx - px
    ey = ly - py
    c = math.cos(phi)
    sn = math.sin(phi)
    end_x = pts[n_seg, 0]
    end_y = pts[n_seg, 1]
    dist_end = math.hypot(end_x - px, end_y - py)
    at_end = s_here + g.lookahead >= total
    # 4. arrival at the end of an open path with a final heading.
    if not g.closed and at_end and not math.isnan(g.heading) and (g.mem[1] > 0.0 or dist_end < g.arrive):
        g.mem[1] = 1.0
        return x_body + (end_x - px) * c + (end_y - py) * sn, phi + wrap(g.heading - phi)
    # 3. line of sight to the carrot; 4. the translation error.
    if math.hypot(ex, ey) <= 0.0:
        return x_body, phi
    e_r = wrap(math.atan2(ey, ex) - phi)
    if g.reverse and abs(e_r) > 0.5 * math.pi:
        e_r = wrap(e_r - math.pi)
    along = ex * c + ey * sn
    taper = max(0.0, 1.0 - abs(e_r) / g.turn)
    if at_end:
        e_t = along * taper
    else:
        e_t = math.copysign(min(total - s_here, g.cap), along) * taper
    return x_body + e_t, phi + e_r


def polyline_distance(path: Path, x: ArrayLike, y: ArrayLike) -> NDArray[np.float64]:
    """Distance [m] of each point (x, y) to the path (its nearest segment): the cross-track error."""
    pts = path.vertices()
    px = np.asarray(x, dtype=np.float64)[:, None]
    py = np.asarray(y, dtype=np.float64)[:, None]
    a = pts[:-1]
    d = np.diff(pts, axis=0)
    ll = np.sum(d * d, axis=1)
    f = np.clip(((px - a[:, 0]) * d[:, 0] + (py - a[:, 1]) * d[:, 1]) / np.where(ll > 0, ll, 1.0), 0.0, 1.0)
    qx = a[:, 0] + f * d[:, 0] - px
    qy = a[:, 1] + f * d[:, 1] - py
    return np.sqrt(np.min(qx * qx + qy * qy, axis=1))
