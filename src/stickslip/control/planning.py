"""Motion planning on the robot's own rates: the fastest way along a path, and to a pose, at what its map offers.

**What the robot can hold** (:class:`~stickslip.control.capabilities.Capabilities`): the convex hull of the
phase map's steady motions (forward speed f [m/s], yaw rate ω [rad/s]) and of rest, by default the mixtures with
no sideslip; its gauge γ(Δs, Δφ) is the least time to move Δs along the heading while turning Δφ at constant
rates, at the hull's boundary: the top speed on a straight, the fastest speed whose yaw rate turns at 1/R on an
arc of radius R, the top yaw rate on a turn on the spot. At Table 1: 6.98 mm/s forward, 6.80 backward,
0.103 rad/s on the spot, 0.97 mm/s on a 10 mm circle.

**A plan of a path** (:func:`plan_path`): corners are rounded by circular arcs that pass within ``tolerance`` of
the vertex (so a finely sampled curve is driven as the curve, and a square's corners become arcs of about 0.1 mm
radius, turns nearly on the spot); corners sharper than :data:`SHARP` are turns on the spot at the vertex. The
path is then cut into pieces — a turn to face the first segment, straights, arcs, turns, a turn to a final
heading — each driven at the hull's rates in its own direction (Δs, Δφ): full speed on straights, slower where the
curvature asks. The direction of travel (the robot drives both ways, plant.md §1.7) is chosen by dynamic
programming: forwards or backwards, changing at a sharp corner where that is faster (a path that doubles back is
driven back without turning). The plan's duration is the minimum time to follow that geometry at steady rates.

**A plan to a pose** (:func:`plan_goto`): the fastest of the paths made of an arc, a straight and an arc (the
Dubins families LSL, RSR, LSR, RSL) over a range of turning radii, radius 0 being turn–drive–turn, each forwards
and backwards and driven at the hull's rates. Driving while turning beats turn–drive–turn where the hull bulges
beyond the diamond between the top speed and the top yaw rate (at Table 1 it barely does).

Left out, as in the limit IAE (:mod:`stickslip.robot.limits`): accelerations (the robot reaches an entry's
steady rates within a few motor periods) and the time a switch of entries costs.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from stickslip.common.validation import ParameterError, check_real
from stickslip.control.capabilities import Capabilities
from stickslip.control.guidance import Path

__all__ = ["Capabilities", "Piece", "Plan", "plan_goto", "plan_path"]

_TWO_PI = 2.0 * math.pi
MAX_POINTS = 100_000
"""Most points of a plan's track (:meth:`Plan.geometry`), as of a path."""
MAX_TABLE = 20_000_000
"""Most rows of a plan's table for the compiled loop (200 000 s at 10 ms; 0.96 GB)."""
SHARP = 2.0 * math.pi / 3.0
"""Corners that turn the path by more than this [rad] are not rounded: the robot turns on the spot at the vertex,
or changes its direction of travel there (a reversal costs no turn at all)."""
GOTO_RADII = (0.0, *np.geomspace(1e-4, 0.1, 40).tolist())
"""Turning radii [m] the goto planner tries (0: turn in place)."""


def _wrap(a: float) -> float:
    return (a + math.pi) % _TWO_PI - math.pi


@dataclass(frozen=True)
class Piece:
    """One constant-rate piece of a plan: from ``start`` (x [m], y [m], φ [rad]) hold forward speed ``v``
    [m/s] and yaw rate ``omega`` [rad/s] for ``duration`` [s]; ``kind`` is "turn", "straight" or "arc"."""

    kind: str
    start: tuple[float, float, float]
    v: float
    omega: float
    duration: float

    def __post_init__(self) -> None:
        if self.kind not in ("turn", "straight", "arc"):
            raise ParameterError(f"Piece.kind = {self.kind!r}; allowed: turn, straight, arc")
        if len(self.start) != 3:
            raise ParameterError(f"Piece.start = {self.start!r}; allowed: (x, y, phi)")
        for k, value in enumerate(self.start):
            check_real(f"Piece.start[{k}]", value)
        check_real("Piece.v", self.v)
        check_real("Piece.omega", self.omega)
        check_real("Piece.duration", self.duration, low=0.0)
        if self.kind == "arc" and (self.v == 0.0 or self.omega == 0.0):
            raise ParameterError("Piece: an arc needs v != 0 and omega != 0; allowed: a straight or a turn")

    def pose(self, tau: float | NDArray[np.float64]) -> tuple[NDArray[np.float64], ...]:
        """Pose (x, y, φ) after ``tau`` [s] of the piece (exact integration of the unicycle at constant rates)."""
        x0, y0, p0 = self.start
        tau = np.asarray(tau, dtype=float)
        p = p0 + self.omega * tau
        if abs(self.omega) * self.duration < 1e-12:
            return x0 + self.v * math.cos(p0) * tau, y0 + self.v * math.sin(p0) * tau, p
        r = self.v / self.omega
        return x0 + r * (np.sin(p) - math.sin(p0)), y0 - r * (np.cos(p) - math.cos(p0)), p

    @property
    def end(self) -> tuple[float, float, float]:
        """Pose at the end of the piece."""
        x, y, p = self.pose(self.duration)
        return float(x), float(y), float(p)


@dataclass(frozen=True)
class Plan:
    """A timed plan: consecutive :class:`Piece` s from the start pose; ``direction`` +1 (forwards) or −1, the
    first direction of travel; ``heading`` the final heading it was asked for [rad] (None: none)."""

    pieces: tuple[Piece, ...]
    direction: int = 1
    heading: float | None = None

    def __post_init__(self) -> None:
        if (
            not isinstance(self.pieces, tuple)
            or not self.pieces
            or not all(isinstance(p, Piece) for p in self.pieces)
        ):
            raise ParameterError("Plan.pieces must be a non-empty tuple of Piece")
        if self.direction not in (1, -1) or isinstance(self.direction, bool):
            raise ParameterError(f"Plan.direction = {self.direction!r}; allowed: 1 or -1")
        if self.heading is not None:
            check_real("Plan.heading", self.heading)

    @property
    def reversals(self) -> int:
        """How often the direction of travel changes."""
        signs = [1 if p.v > 0 else -1 for p in self.pieces if p.v != 0.0]
        return sum(1 for a, b in itertools.pairwise(signs) if a != b)

    @property
    def duration(self) -> float:
        """Time of the whole plan [s]."""
        return float(sum(p.duration for p in self.pieces))

    @property
    def end(self) -> tuple[float, float, float]:
        """Final pose (x [m], y [m], φ [rad])."""
        return self.pieces[-1].end

    def describe(self) -> str:
        """The plan in a line: its minimum time, direction and pieces."""
        kinds = [p.kind for p in self.pieces]
        radii = [abs(p.v / p.omega) for p in self.pieces if p.kind == "arc"]
        arcs = f"arcs (radius {min(radii) * 1e3:.2g} mm and up)" if radii else "arcs"
        names = {"straight": ("straight", "straights"), "turn": ("turn on the spot", "turns on the spot"),
                 "arc": ("arc", arcs)}  # fmt: skip
        parts = [
            f"{kinds.count(k)} {names[k][kinds.count(k) != 1]}" for k in ("straight", "arc", "turn") if k in kinds
        ]
        way = "forwards" if self.direction > 0 else "backwards"
        if self.reversals:
            way += f", changing direction {self.reversals} time{'s' if self.reversals > 1 else ''}"
        return f"plan: {self.duration:.3g} s at the robot's rates, {way}: {', '.join(parts)}"

    def sample(self, t: NDArray[np.float64] | float) -> dict[str, NDArray[np.float64]]:
        """The plan at times ``t`` [s] (held at its end pose after it): x, y [m], phi [rad], v [m/s], omega
        [rad/s]."""
        try:
            tt = np.atleast_1d(np.asarray(t, dtype=float))
        except (TypeError, ValueError):
            raise ParameterError("Plan.sample t must be real numbers [s]") from None
        if tt.ndim != 1 or not np.all(np.isfinite(tt)):
            raise ParameterError(f"Plan.sample t has shape {tt.shape} or non-finite values; allowed: finite times "
                                 "[s], a number or a 1-D array")  # fmt: skip
        out = {k: np.empty(tt.size) for k in ("x", "y", "phi", "v", "omega")}
        starts = np.cumsum([0.0] + [p.duration for p in self.pieces])
        idx = np.clip(np.searchsorted(starts, tt, side="right") - 1, 0, len(self.pieces) - 1)
        for i, piece in enumerate(self.pieces):
            sel = idx == i
            if not sel.any():
                continue
            tau = np.clip(tt[sel] - starts[i], 0.0, piece.duration)
            out["x"][sel], out["y"][sel], out["phi"][sel] = piece.pose(tau)
            running = (tt[sel] - starts[i] < piece.duration) & (tt[sel] >= 0.0)
            out["v"][sel] = np.where(running, piece.v, 0.0)
            out["omega"][sel] = np.where(running, piece.omega, 0.0)
        return out

    def table(self, ts: float) -> NDArray[np.float64]:
        """The plan sampled every ``ts`` [s] from 0 to its end (and one sample past it): rows (t, x, y, φ, v,
        ω) for the compiled tracking loop."""
        check_real("ts", ts, low=1e-6, high=1.0)
        rows = self.duration / ts
        if rows > MAX_TABLE:
            raise ParameterError(
                f"plan table: {self.duration:.4g} s at ts = {ts:g} s is {rows:.3g} rows; allowed: at most "
                f"{MAX_TABLE:.0e} (a plan of at most {MAX_TABLE * ts:.4g} s)"
            )
        n = int(math.ceil(rows)) + 2
        t = np.arange(n, dtype=np.float64) * ts
        s = self.sample(t)
        return np.ascontiguousarray(np.column_stack([t, s["x"], s["y"], s["phi"], s["v"], s["omega"]]))

    def geometry(self, ds: float = 5e-5, heading: float | None = None) -> Path:
        """The plan's track in the plane as a :class:`~stickslip.control.guidance.Path` (points about ``ds``
        [m] apart on arcs; turns on the spot add none), with the final ``heading`` [rad] (default: the plan's).
        """
        check_real("Plan.geometry ds", ds, low=1e-7, high=1.0)
        heading = self.heading if heading is None else heading
        arc_points = sum(abs(p.v) * p.duration / ds for p in self.pieces if p.kind == "arc")
        if arc_points > MAX_POINTS:
            raise ParameterError(f"Plan.geometry ds = {ds!r} m gives {arc_points:.3g} points; allowed: at most "
                                 f"{MAX_POINTS} (a larger ds)")  # fmt: skip
        pts: list[tuple[float, float]] = [self.pieces[0].start[:2]]
        for piece in self.pieces:
            length = abs(piece.v) * piece.duration
            if length <= 0.0:
                continue
            n = 1 if piece.kind == "straight" else max(2, int(math.ceil(length / ds)))
            x, y, _ = piece.pose(np.linspace(0.0, piece.duration, n + 1)[1:])
            pts.extend(zip(x.tolist(), y.tolist(), strict=True))
        keep = [pts[0]]
        for p in pts[1:]:
            if math.hypot(p[0] - keep[-1][0], p[1] - keep[-1][1]) > 1e-9:
                keep.append(p)
        if len(keep) < 2:
            raise ParameterError("Plan.geometry: the plan does not move the robot (it only turns)")
        return Path(tuple(keep), heading=heading)


def _fillets(pts: NDArray[np.float64], tolerance: float
             ) -> list[tuple[str, NDArray[np.float64], NDArray[np.float64], float]]:  # fmt: skip
    """The path cut into straights and corner arcs: (kind, from, to, turn [rad]) with arcs that pass within
    ``tolerance`` [m] of their vertex (so within it of the polyline too) and use at most half of each
    neighbouring segment; corners sharper than :data:`SHARP` are turns on the spot at the vertex. A closed path
    is followed once: there is no corner where it ends at its start."""
    seg = np.diff(pts, axis=0)
    lengths = np.hypot(seg[:, 0], seg[:, 1])
    theta = np.arctan2(seg[:, 1], seg[:, 0])
    n = len(seg)
    # the corner at the start of segment i (i = 1 .. n-1): its turn, and the length cut from each side.
    cut = np.zeros(n + 1)
    turn = np.zeros(n + 1)
    for i in range(1, n):
        d = _wrap(float(theta[i] - theta[i - 1]))
        turn[i] = d
        half = 0.5 * abs(d)
        if half < 1e-12:
            continue
        if abs(d) > SHARP:  # a sharp corner: a turn on the spot at the vertex (or a change of direction)
            continue
        # the arc's midpoint is r (1 / cos(half) − 1) from the vertex and r (1 − cos(half)) from the segments
        r = tolerance * math.cos(half) / (1.0 - math.cos(half))
        cut[i] = min(r * math.tan(half), 0.5 * lengths[i - 1], 0.5 * lengths[i])
    out: list[tuple[str, NDArray[np.float64], NDArray[np.float64], float]] = []
    for i in range(n):
        u = seg[i] / lengths[i]
        a = pts[i] + u * cut[i]
        b = pts[i + 1] - u * cut[i + 1]
        if i > 0 and turn[i] != 0.0:
            out.append(("arc" if cut[i] > 0.0 else "turn", out[-1][2] if out else a, a, float(turn[i])))
        if np.hypot(*(b - a)) > 1e-9:  # what the corners leave of a segment (float rounding aside)
            out.append(("straight", a, b, 0.0))
    return out


def _turn_time(caps: Capabilities, d: float) -> tuple[float, float]:
    """The fastest turn on the spot by ``d`` [rad] modulo 2π: (time [s], the signed angle turned)."""
    d = _wrap(d)
    if abs(d) <= 1e-9:
        return 0.0, 0.0
    # the shorter way round is not always the faster one: the top yaw rates differ by direction
    return min((caps.time(0.0, a), a) for a in (d, d - math.copysign(_TWO_PI, d)))


def _part_motion(kind: str, a: NDArray[np.float64], b: NDArray[np.float64], dtheta: float) -> tuple[float, float]:
    """(length along the path [m], turn [rad]) of a straight or an arc part."""
    chord = float(np.hypot(*(b - a)))
    if kind == "straight":
        return chord, 0.0
    return 0.5 * chord / math.sin(0.5 * abs(dtheta)) * abs(dtheta), dtheta


def _tangents(parts: list[tuple[str, NDArray[np.float64], NDArray[np.float64], float]]) -> tuple[float, float]:
    """The path's first and last tangent headings [rad]."""
    straights = [p for p in parts if p[0] == "straight"]
    if not straights:
        raise ParameterError("plan: the path has no segment longer than 1 nm; allowed: points further apart")
    first, last = straights[0], straights[-1]
    return (math.atan2(first[2][1] - first[1][1], first[2][0] - first[1][0]),
            math.atan2(last[2][1] - last[1][1], last[2][0] - last[1][0]))  # fmt: skip


def _directions(parts: list[tuple[str, NDArray[np.float64], NDArray[np.float64], float]], caps: Capabilities,
                start_heading: float, heading: float | None, allowed: tuple[int, ...], flips: bool
                ) -> tuple[int, set[int]]:  # fmt: skip
    """The fastest first direction of travel and the turn parts where it changes (dynamic programming over the
    direction, +1 or −1: a change at a sharp corner turns the robot by the corner's angle ± π instead)."""
    inf = math.inf
    t0, t1 = _tangents(parts)
    face = {1: 0.0, -1: math.pi}
    cost = {d: (_turn_time(caps, t0 + face[d] - start_heading)[0] if d in allowed else inf) for d in (1, -1)}
    back: list[dict[int, bool]] = []
    for kind, a, b, dtheta in parts:
        if kind == "turn":
            keep = {d: cost[d] + _turn_time(caps, dtheta)[0] for d in (1, -1)}
            swap = {d: cost[-d] + _turn_time(caps, dtheta + math.pi)[0] if flips else inf for d in (1, -1)}
            back.append({d: swap[d] < keep[d] for d in (1, -1)})
            cost = {d: min(keep[d], swap[d]) for d in (1, -1)}
            continue
        length, turn = _part_motion(kind, a, b, dtheta)
        cost = {d: cost[d] + caps.time(d * length, turn) for d in (1, -1)}
        back.append({1: False, -1: False})
    if heading is not None:
        cost = {d: cost[d] + _turn_time(caps, heading - (t1 + face[d]))[0] for d in (1, -1)}
    d = min((1, -1), key=lambda k: cost[k])
    if not math.isfinite(cost[d]):
        ways = " or ".join("forwards" if k > 0 else "backwards" for k in allowed)
        raise ParameterError(f"plan: the robot cannot drive this path {ways} (its rates cannot make one of the "
                             "path's moves or turns)")  # fmt: skip
    changes: set[int] = set()
    for i in range(len(parts) - 1, -1, -1):
        if back[i][d]:
            changes.add(i)
            d = -d
    return d, changes


def _drive(parts: list[tuple[str, NDArray[np.float64], NDArray[np.float64], float]], caps: Capabilities,
           start_heading: float, heading: float | None, direction: int, changes: set[int]) -> Plan:  # fmt: skip
    """The pieces that drive ``parts`` from ``start_heading``, first in ``direction`` (+1 forwards, −1
    backwards), changing it at the turn parts ``changes``."""
    t0, _ = _tangents(parts)
    x0, y0 = (float(v) for v in parts[0][1])
    first = direction
    pieces: list[Piece] = []

    def turn_by(d: float, x: float, y: float, phi: float) -> float:
        t, a = _turn_time(caps, d)
        if t == 0.0:
            return phi
        pieces.append(Piece("turn", (x, y, phi), 0.0, a / t, t))
        return phi + a

    phi = turn_by(t0 + (0.0 if direction > 0 else math.pi) - start_heading, x0, y0, start_heading)
    for i, (kind, a, b, dtheta) in enumerate(parts):
        x, y = float(a[0]), float(a[1])
        if kind == "turn":
            if i in changes:
                direction = -direction
                phi = turn_by(dtheta + math.pi, x, y, phi)
            else:
                phi = turn_by(dtheta, x, y, phi)
            continue
        length, dphi = _part_motion(kind, a, b, dtheta)
        t = caps.time(direction * length, dphi)
        pieces.append(Piece(kind, (x, y, phi), direction * length / t, dphi / t, t))
        phi += dphi
    if heading is not None:
        x, y, _ = pieces[-1].end
        turn_by(heading - phi, x, y, phi)
    return Plan(tuple(pieces), first, heading=heading)


def plan_path(path: Path, caps: Capabilities, *, start_heading: float = 0.0, tolerance: float = 5e-5,
              direction: int | None = None) -> Plan:  # fmt: skip
    """The fastest plan along ``path`` (module docstring) for a robot with ``caps`` starting at the path's
    first point with heading ``start_heading`` [rad].

    Args:
        path: the path; an open path's final ``heading`` is turned to at the end.
        caps: the robot's :class:`Capabilities`.
        start_heading: the robot's heading at the start [rad].
        tolerance: how far the rounded corners may leave the path [m] (> 0).
        direction: +1 forwards all the way, −1 backwards all the way, None: whichever is faster, changing
            direction at sharp corners where that is faster (a reversal of the path costs no turn at all).

    Raises:
        ParameterError: bad arguments, or a path the robot cannot drive.
    """
    if not isinstance(path, Path):
        raise ParameterError(f"plan_path path must be a guidance Path, got {type(path).__name__}")
    if not isinstance(caps, Capabilities):
        raise ParameterError(f"plan_path caps must be Capabilities, got {type(caps).__name__}")
    check_real("start_heading", start_heading)
    check_real("tolerance", tolerance, low=0.0, low_open=True, high=1e-2)
    if direction not in (None, 1, -1):
        raise ParameterError(f"plan_path direction = {direction!r}; allowed: 1, -1 or None")
    parts = _fillets(path.vertices(), tolerance)
    allowed = (1, -1) if direction is None else (direction,)
    first, changes = _directions(parts, caps, start_heading, path.heading, allowed, direction is None)
    return _drive(parts, caps, start_heading, path.heading, first, changes)


def _circle_centre(x: float, y: float, phi: float, r: float, side: int) -> tuple[float, float]:
    """Centre of the turning circle of radius ``r`` on the left (side +1) or right (−1) of pose (x, y, φ)."""
    return x - side * r * math.sin(phi), y + side * r * math.cos(phi)


def _csc(goal: tuple[float, float, float], r: float, s1: int, s2: int, phi0: float
         ) -> list[tuple[float, float, float]]:  # fmt: skip
    """Candidate (first turn [rad], straight [m], last turn [rad]) of the arc–straight–arc path of radius ``r``
    turning ``s1`` then ``s2`` (+1 left, −1 right) from (0, 0, ``phi0``) to ``goal`` (x, y, φ): the path's
    tangent headings, not the robot's. Empty when the turning circles are too close for that family."""
    gx, gy, phi1 = goal
    c1 = _circle_centre(0.0, 0.0, phi0, r, s1)
    c2 = _circle_centre(gx, gy, phi1, r, s2)
    dx, dy = c2[0] - c1[0], c2[1] - c1[1]
    dist = math.hypot(dx, dy)
    alpha = math.atan2(dy, dx)
    headings: list[tuple[float, float]] = []
    if s1 == s2:
        headings.append((alpha, dist))
    elif dist > 2.0 * r:
        straight = math.sqrt(dist * dist - 4.0 * r * r)
        beta = math.atan2(2.0 * r, straight)
        headings += [(alpha + beta, straight), (alpha - beta, straight)]
    out = []
    for hs, straight in headings:
        a1 = (s1 * (hs - phi0)) % _TWO_PI * s1
        a2 = (s2 * (phi1 - hs)) % _TWO_PI * s2
        out.append((a1, straight, a2))
    return out


def plan_goto(x: float, y: float, heading: float, caps: Capabilities, *, start_heading: float = 0.0,
              radii: tuple[float, ...] = GOTO_RADII) -> Plan:  # fmt: skip
    """The fastest arc–straight–arc plan (module docstring) from (0, 0, ``start_heading``) to (``x``, ``y``)
    [m] with final ``heading`` [rad], over turning ``radii`` [m] (0: turn on the spot), forwards or backwards.

    Raises:
        ParameterError: bad arguments, or a goal no plan reaches.
    """
    gx, gy = check_real("x", x), check_real("y", y)
    h = check_real("heading", heading)
    p0 = check_real("start_heading", start_heading)
    if math.hypot(gx, gy) <= 0.0:
        raise ParameterError("plan_goto goal = (0, 0) is the start; allowed: a goal away from (0, 0)")
    if not isinstance(caps, Capabilities):
        raise ParameterError(f"plan_goto caps must be Capabilities, got {type(caps).__name__}")
    try:
        rs = tuple(float(r) for r in np.asarray(radii, dtype=float).ravel())
    except (TypeError, ValueError):
        rs = ()
    if np.ndim(radii) != 1 or not rs or any(not math.isfinite(r) or r < 0.0 for r in rs):
        raise ParameterError(f"plan_goto radii = {radii!r}; allowed: a sequence of numbers >= 0 [m]")
    radii = rs
    best: Plan | None = None
    for direction in (1, -1):
        face = 0.0 if direction > 0 else math.pi
        for r in radii:
            for s1 in (1, -1):
                for s2 in (1, -1):
                    if r == 0.0 and (s1, s2) != (1, 1):
                        continue  # on the spot the side does not matter: _turn_time takes the faster way
                    for a1, straight, a2 in _csc((gx, gy, h + face), r, s1, s2, p0 + face):
                        plan = _goto_plan(caps, r, a1, straight, a2, p0, (gx, gy, h), direction)
                        if plan is not None and (best is None or plan.duration < best.duration):
                            best = plan
    if best is None:
        raise ParameterError("plan_goto: no plan reaches the goal with this robot's rates")
    return best


def _goto_plan(caps: Capabilities, r: float, a1: float, straight: float, a2: float, phi0: float,
               goal: tuple[float, float, float], direction: int) -> Plan | None:  # fmt: skip
    """The pieces of one arc–straight–arc candidate; None if the robot cannot drive it or it misses ``goal``
    (x [m], y [m], φ [rad]; of the two tangents of a crossing family only one lands on the goal)."""
    pieces: list[Piece] = []
    pose = (0.0, 0.0, phi0)
    for kind, ds, dphi in (("arc", r * abs(a1), a1), ("straight", straight, 0.0), ("arc", r * abs(a2), a2)):
        if r == 0.0 and kind == "arc":
            t, dphi = _turn_time(caps, dphi)
            if dphi == 0.0:
                continue
            kind, ds = "turn", 0.0
        else:
            if ds == 0.0 and dphi == 0.0:
                continue
            t = caps.time(direction * ds, dphi)
        if not math.isfinite(t):
            return None
        pieces.append(Piece(kind, pose, direction * ds / t if t else 0.0, dphi / t if t else 0.0, t))
        pose = pieces[-1].end
    if not pieces:
        return None
    plan = Plan(tuple(pieces), direction, heading=goal[2])
    ex, ey, ephi = plan.end
    scale = max(1e-3, math.hypot(goal[0], goal[1]))
    if math.hypot(ex - goal[0], ey - goal[1]) > 1e-9 * scale or abs(_wrap(ephi - goal[2])) > 1e-7:
        return None
    return plan
