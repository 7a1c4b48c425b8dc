"""Motion planning on the robot's own rates: the fastest way along a path, and to a pose, at what its map offers.

**What the robot can hold.** Each entry of the phase map (:func:`stickslip.robot.maps.phase_map`) is a steady
motion: a forward speed f [m/s] and a yaw rate ω [rad/s] (and a small lateral speed, below). Switching between
entries mixes their rates, so the robot can hold on average any (f, ω) in the convex hull H of its entries and of
rest (0, 0): :class:`Capabilities`. The least time to move by d = (Δs, Δφ) (a signed distance along the heading
and a turn) at constant rates is the gauge of H,

    γ(d) = min { t > 0 : d / t ∈ H } = max_j (a_j · d) / b_j        over the hull's faces a_j · r ≤ b_j,

and the rates used are d / γ(d), a point of the hull's boundary. On a straight (Δφ = 0) that is the top speed
(as fast as mixing two entries of opposite yaw allows); on an arc of radius R it is the fastest speed whose yaw
rate turns at 1/R; a turn in place (Δs = 0) runs at the top yaw rate with no forward motion. At Table 1:
6.98 mm/s forward, 6.80 backward, 0.145 rad/s in place, 1.38 mm/s on a 10 mm circle.

**A plan of a path** (:func:`plan_path`): the path's corners are rounded by circular fillets that leave the
path by at most ``tolerance`` (so a finely sampled curve is driven as the curve; a square's corners become
turns on the spot), and the path is cut into pieces — a turn in place to face the first segment, straights,
arcs, a turn to a final heading — each driven at the hull's rates in its own direction (Δs, Δφ): full speed on
straights, slower where the curvature asks. The whole path is driven forwards or backwards (the robot drives
both ways, plant.md §1.7), whichever is faster. The plan's duration is the minimum time to follow that
geometry at steady rates.

**A plan to a pose** (:func:`plan_goto`): the fastest of the paths made of an arc, a straight and an arc
(the Dubins families LSL, RSR, LSR, RSL) over a range of turning radii, radius 0 being turn–drive–turn, each
forwards and backwards and driven at the hull's rates. Driving while turning beats turn–drive–turn when the
turns are small.

Left out, as in the limit IAE (:mod:`stickslip.robot.limits`): accelerations (the robot reaches an entry's
steady rates within a few motor periods), the time a switch of entries costs, and the entries' lateral speed
(at most 0.38 mm/s at Table 1: the tracking controller uses it to correct, the plan does not count on it).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import xarray as xr
from numpy.typing import NDArray
from scipy.spatial import ConvexHull, QhullError

from stickslip.common.validation import ParameterError, check_real
from stickslip.control.guidance import Path

__all__ = ["Capabilities", "Piece", "Plan", "plan_goto", "plan_path"]

_TWO_PI = 2.0 * math.pi
GOTO_RADII = (0.0, *np.geomspace(1e-4, 0.1, 40).tolist())
"""Turning radii [m] the goto planner tries (0: turn in place)."""


def _wrap(a: float) -> float:
    return (a + math.pi) % _TWO_PI - math.pi


def _lateral_slice(f: NDArray[np.float64], lat: NDArray[np.float64], w: NDArray[np.float64]
                   ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:  # fmt: skip
    """Points (f, ω) whose convex hull is the slice at lateral speed 0 of the hull of the motions (f, lat, ω)
    and rest: the motions with lateral speed 0, and the mixture of each pair on opposite sides that has none."""
    f, lat, w = np.r_[f, 0.0], np.r_[lat, 0.0], np.r_[w, 0.0]
    pos, neg, zero = np.flatnonzero(lat > 0.0), np.flatnonzero(lat < 0.0), np.flatnonzero(lat == 0.0)
    a, b = lat[pos][:, None], lat[neg][None, :]
    share = b / (b - a)  # of the positive one, so that share · a + (1 − share) · b = 0
    mf = share * f[pos][:, None] + (1.0 - share) * f[neg][None, :]
    mw = share * w[pos][:, None] + (1.0 - share) * w[neg][None, :]
    return np.r_[mf.ravel(), f[zero]], np.r_[mw.ravel(), w[zero]]


@dataclass(frozen=True)
class Capabilities:
    """The steady (forward speed, yaw rate) pairs a robot can hold: the convex hull of its phase map's entries
    and of rest, as faces ``normals[j] · (f, ω) ≤ offsets[j]`` (f [m/s], ω [rad/s]).

    Build it with :meth:`from_map`.
    """

    normals: tuple[tuple[float, float], ...]
    offsets: tuple[float, ...]

    @classmethod
    def from_map(cls, phase_map: xr.Dataset, *, sideslip: bool = False) -> Capabilities:
        """The capabilities of the robot whose phase map is ``phase_map`` (``forward_speed``, ``lateral_speed``
        [m/s] and ``yaw_rate`` [rad/s] over its entries).

        By default the mixtures whose lateral speed is 0 (the slice of the hull of (f, lateral, ω) at lateral
        0): motion along the heading with no sideslip, what following a path asks for. ``sideslip=True`` takes
        every mixture whatever its lateral speed (the projection: a looser bound the robot cannot follow a path
        at; at Table 1 it turns on the spot at 0.145 rad/s where the slice does at 0.103).

        Raises:
            ParameterError: not such a map, non-finite rates, or a robot that cannot both drive and turn (its
                rates do not span a plane).
        """
        need = {"forward_speed", "lateral_speed", "yaw_rate"}
        if not isinstance(phase_map, xr.Dataset) or not need <= set(phase_map.data_vars):
            raise ParameterError(
                "Capabilities.from_map phase_map must be a phase_map Dataset with forward_speed, lateral_speed "
                f"and yaw_rate; got {type(phase_map).__name__}"
            )
        f, lat, w = (np.asarray(phase_map[v].values, dtype=float).ravel() for v in sorted(need))
        if not (np.all(np.isfinite(f)) and np.all(np.isfinite(w)) and np.all(np.isfinite(lat))):
            raise ParameterError("Capabilities.from_map: the map's rates are not finite; allowed: finite rates")
        if sideslip:
            return cls.from_rates(f, w)
        return cls.from_rates(*_lateral_slice(f, lat, w))

    @classmethod
    def from_rates(cls, forward: NDArray[np.float64], yaw: NDArray[np.float64]) -> Capabilities:
        """The capabilities from steady rates ``forward`` [m/s] and ``yaw`` [rad/s] (one pair per motion)."""
        f = np.asarray(forward, dtype=float).ravel()
        w = np.asarray(yaw, dtype=float).ravel()
        if f.size != w.size or f.size == 0 or not (np.all(np.isfinite(f)) and np.all(np.isfinite(w))):
            raise ParameterError("Capabilities: forward and yaw must be finite rates of one length >= 1")
        fs, ws = float(np.abs(f).max()), float(np.abs(w).max())
        if fs == 0.0 or ws == 0.0:
            raise ParameterError(
                f"Capabilities: top speed {fs:g} m/s, top yaw rate {ws:g} rad/s; a plan needs a robot that both "
                "drives and turns (both > 0)"
            )
        pts = np.column_stack([np.r_[f, 0.0] / fs, np.r_[w, 0.0] / ws])  # scaled: a well-conditioned hull
        try:
            hull = ConvexHull(pts)
        except QhullError:
            raise ParameterError(
                "Capabilities: the robot's rates lie on one line (it cannot drive and turn independently); "
                "no plan can be made on them"
            ) from None
        eq = hull.equations  # n · p + c ≤ 0 inside, in scaled units
        normals = tuple((float(a / fs), float(b / ws)) for a, b in eq[:, :2])
        offsets = tuple(float(-c) for c in eq[:, 2])
        return cls(normals, offsets)

    def time(self, ds: float, dphi: float) -> float:
        """The least time [s] to move ``ds`` [m] along the heading (negative: backwards) while turning ``dphi``
        [rad] at constant rates: the hull's gauge (inf if the robot cannot move that way)."""
        if ds == 0.0 and dphi == 0.0:
            return 0.0
        best = 0.0
        for (a, b), c in zip(self.normals, self.offsets, strict=True):
            lhs = a * ds + b * dphi
            if c <= 1e-12 * (abs(a) + abs(b)):  # a face through rest: no motion beyond it
                if lhs > 1e-15:
                    return math.inf
                continue
            best = max(best, lhs / c)
        return best if best > 0.0 else math.inf

    def rates(self, ds: float, dphi: float) -> tuple[float, float]:
        """The rates (forward [m/s], yaw [rad/s]) of the fastest constant-rate motion by (``ds``, ``dphi``)."""
        t = self.time(ds, dphi)
        if t == 0.0 or not math.isfinite(t):
            return 0.0, 0.0
        return ds / t, dphi / t

    @property
    def forward(self) -> float:
        """Top forward speed [m/s] (heading kept)."""
        return 1.0 / self.time(1.0, 0.0)

    @property
    def backward(self) -> float:
        """Top backward speed [m/s] (heading kept)."""
        return 1.0 / self.time(-1.0, 0.0)

    @property
    def turn_rate(self) -> tuple[float, float]:
        """Top yaw rates [rad/s] of a turn on the spot, (counter-clockwise, clockwise)."""
        return 1.0 / self.time(0.0, 1.0), 1.0 / self.time(0.0, -1.0)


@dataclass(frozen=True)
class Piece:
    """One constant-rate piece of a plan: from ``start`` (x [m], y [m], φ [rad]) hold forward speed ``v``
    [m/s] and yaw rate ``omega`` [rad/s] for ``duration`` [s]; ``kind`` is "turn", "straight" or "arc"."""

    kind: str
    start: tuple[float, float, float]
    v: float
    omega: float
    duration: float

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
    """A timed plan: consecutive :class:`Piece` s from the start pose; ``direction`` +1 (forwards) or −1."""

    pieces: tuple[Piece, ...]
    direction: int = 1
    note: str = ""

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
        return f"plan: {self.duration:.3g} s at the robot's rates, {way}: {', '.join(parts)}"

    def sample(self, t: NDArray[np.float64] | float) -> dict[str, NDArray[np.float64]]:
        """The plan at times ``t`` [s] (held at its end pose after it): x, y [m], phi [rad], v [m/s], omega
        [rad/s]."""
        tt = np.atleast_1d(np.asarray(t, dtype=float))
        out = {k: np.empty(tt.size) for k in ("x", "y", "phi", "v", "omega")}
        starts = np.cumsum([0.0] + [p.duration for p in self.pieces])
        idx = np.clip(np.searchsorted(starts, tt, side="right") - 1, 0, len(self.pieces) - 1)
        for i, piece in enumerate(self.pieces):
            sel = idx == i
            if not sel.any():
                continue
            tau = np.clip(tt[sel] - starts[i], 0.0, piece.duration)
            out["x"][sel], out["y"][sel], out["phi"][sel] = piece.pose(tau)
            running = tt[sel] - starts[i] < piece.duration
            out["v"][sel] = np.where(running, piece.v, 0.0)
            out["omega"][sel] = np.where(running, piece.omega, 0.0)
        return out

    def table(self, ts: float) -> NDArray[np.float64]:
        """The plan sampled every ``ts`` [s] from 0 to its end (and one sample past it): rows (t, x, y, φ, v,
        ω) for the compiled tracking loop."""
        check_real("ts", ts, low=0.0, low_open=True)
        n = int(math.ceil(self.duration / ts)) + 2
        t = np.arange(n, dtype=np.float64) * ts
        s = self.sample(t)
        return np.ascontiguousarray(np.column_stack([t, s["x"], s["y"], s["phi"], s["v"], s["omega"]]))

    def geometry(self, ds: float = 5e-5, heading: float | None = None) -> Path:
        """The plan's track in the plane as a :class:`~stickslip.control.guidance.Path` (points about ``ds``
        [m] apart on arcs; turns on the spot add none), with the final ``heading`` [rad] if given."""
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


def _fillets(pts: NDArray[np.float64], closed: bool, tolerance: float
             ) -> list[tuple[str, NDArray[np.float64], NDArray[np.float64], float]]:  # fmt: skip
    """The path cut into straights and corner arcs: (kind, from, to, turn [rad]) with arcs that leave the
    polyline by at most ``tolerance`` [m] and use at most half of each neighbouring segment."""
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
        if abs(d) > math.pi - 1e-6:  # a reversal: no fillet, a turn on the spot
            continue
        r = tolerance / (1.0 - math.cos(half))
        cut[i] = min(r * math.tan(half), 0.5 * lengths[i - 1], 0.5 * lengths[i])
    out: list[tuple[str, NDArray[np.float64], NDArray[np.float64], float]] = []
    del closed  # a closed path is followed once: no corner where it ends at its start
    for i in range(n):
        u = seg[i] / lengths[i]
        a = pts[i] + u * cut[i]
        b = pts[i + 1] - u * cut[i + 1]
        if i > 0 and turn[i] != 0.0:
            out.append(("arc" if cut[i] > 0.0 else "turn", out[-1][2] if out else a, a, float(turn[i])))
        if np.hypot(*(b - a)) > 1e-9:  # what the corners leave of a segment (float rounding aside)
            out.append(("straight", a, b, 0.0))
    return out


def _drive(parts: list[tuple[str, NDArray[np.float64], NDArray[np.float64], float]], caps: Capabilities,
           start_heading: float, heading: float | None, direction: int) -> Plan:  # fmt: skip
    """The pieces that drive ``parts`` in ``direction`` (+1 forwards, −1 backwards) from ``start_heading``."""
    first = next(p for p in parts if p[0] == "straight")
    x0, y0 = (float(v) for v in parts[0][1])
    tangent = math.atan2(first[2][1] - first[1][1], first[2][0] - first[1][0])
    phi = start_heading
    pieces: list[Piece] = []

    def turn_to(target: float, x: float, y: float, phi: float) -> float:
        d = _wrap(target - phi)
        # the shorter way round is not always the faster one: the top yaw rates differ by direction
        options = [(caps.time(0.0, a), a) for a in (d, d - math.copysign(_TWO_PI, d))] if abs(d) > 1e-9 else []
        if options:
            t, a = min(options)
            if not math.isfinite(t):
                raise ParameterError("plan: the robot cannot turn on the spot (no entry turns it that way)")
            pieces.append(Piece("turn", (x, y, phi), 0.0, a / t, t))
            return phi + a
        return phi

    face = 0.0 if direction > 0 else math.pi
    phi = turn_to(tangent + face, x0, y0, phi)
    for kind, a, b, dtheta in parts:
        x, y = float(a[0]), float(a[1])
        if kind == "turn":
            phi = turn_to(phi + dtheta, x, y, phi)
            continue
        if kind == "straight":
            length = float(np.hypot(*(b - a)))
            ds, dphi = direction * length, 0.0
        else:  # an arc of turn dtheta between tangent points a and b: radius from its chord
            chord = float(np.hypot(*(b - a)))
            r = 0.5 * chord / math.sin(0.5 * abs(dtheta))
            ds, dphi = direction * r * abs(dtheta), dtheta
        t = caps.time(ds, dphi)
        if not math.isfinite(t):
            way = "forwards" if direction > 0 else "backwards"
            raise ParameterError(f"plan: the robot cannot drive {way} with a turn of {dphi:.3g} rad over "
                                 f"{abs(ds) * 1e3:.3g} mm")  # fmt: skip
        pieces.append(Piece(kind, (x, y, phi), ds / t, dphi / t, t))
        phi += dphi
    if heading is not None:
        x, y, _ = pieces[-1].end
        turn_to(heading, x, y, phi)
    return Plan(tuple(pieces), direction)


def plan_path(path: Path, caps: Capabilities, *, start_heading: float = 0.0, tolerance: float = 5e-5,
              direction: int | None = None) -> Plan:  # fmt: skip
    """The fastest plan along ``path`` (module docstring) for a robot with ``caps`` starting at the path's
    first point with heading ``start_heading`` [rad].

    Args:
        path: the path; an open path's final ``heading`` is turned to at the end.
        caps: the robot's :class:`Capabilities`.
        start_heading: the robot's heading at the start [rad].
        tolerance: how far the rounded corners may leave the path [m] (> 0).
        direction: +1 forwards, −1 backwards, None: whichever is faster.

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
    parts = _fillets(path.vertices(), path.closed, tolerance)
    plans = []
    for d in (1, -1) if direction is None else (direction,):
        try:
            plans.append(_drive(parts, caps, start_heading, path.heading, d))
        except ParameterError:
            if direction is not None:
                raise
    if not plans:
        raise ParameterError("plan: the robot cannot drive this path forwards or backwards")
    return min(plans, key=lambda p: p.duration)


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
    if not radii or any(not math.isfinite(r) or r < 0.0 for r in radii):
        raise ParameterError(f"plan_goto radii = {radii!r}; allowed: numbers >= 0 [m]")
    best: Plan | None = None
    for direction in (1, -1):
        face = 0.0 if direction > 0 else math.pi
        for r in radii:
            for s1 in (1, -1):
                for s2 in (1, -1):
                    if r == 0.0 and (s1, s2) != (1, 1):
                        continue  # on the spot the side does not matter: turn_to takes the faster way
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
            d = _wrap(dphi)
            options = [(caps.time(0.0, a), a) for a in (d, d - math.copysign(_TWO_PI, d))] if d else []
            if not options:
                continue
            t, dphi = min(options)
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
    plan = Plan(tuple(pieces), direction)
    ex, ey, ephi = plan.end
    scale = max(1e-3, math.hypot(goal[0], goal[1]))
    if math.hypot(ex - goal[0], ey - goal[1]) > 1e-9 * scale or abs(_wrap(ephi - goal[2])) > 1e-7:
        return None
    return plan
