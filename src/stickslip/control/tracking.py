"""Path tracking: following a timed plan (:mod:`stickslip.control.planning`) with the paper's two loops, and pure
pursuit beside it as the well-known baseline.

Both are guidance laws for the compiled loop (:mod:`stickslip.control.kernel`): each controller sample they turn
the filtered pose (X̄, Ȳ, φ̄) into the two loops' references x_d, φ_d, a lateral demand for the allocation, and
feedforward rates added to the loops' outputs (as fractions of the allocation's reach, so a feedforward of 1 asks
for the map's top speed).

**Plan tracking** (``law="plan"``, the default). At time t the plan gives a pose (x_r, y_r, φ_r) and rates
(v_r, ω_r). In the robot's frame the error to it is along-track e_a = (x_r − X̄) cos φ̄ + (y_r − Ȳ) sin φ̄,
cross-track e_c = −(x_r − X̄) sin φ̄ + (y_r − Ȳ) cos φ̄, heading e_h = wrap(φ_r − φ̄). Then

    x_d = x̄ + clip(e_a, ±cap)                                  translation loop: along-track error
    φ_d = φ̄ + e_h + σ atan(k_s e_c / (|v_r| + v_0)),  σ = v_r / (|v_r| + v_0)     rotation loop: heading, steered
    feedforward v_r / reach_f and ω_r / reach_r;  lateral demand clip(e_c / lateral_scale, ±1)

The steering term is the Stanley controller's: it turns the heading towards the plan by up to a quarter turn
while the robot drives (its sign follows the direction of travel) and fades out on a turn on the spot, where
the lateral demand (the map's small lateral rates) corrects instead.

**Pure pursuit** (``law="pursuit"``): the classic geometric law on the plan's track, no timing. The carrot is
the point ``lookahead`` ahead of the robot's projection on the track; with α its bearing in the robot's frame,
the arc through it has curvature κ = 2 sin α / lookahead, driven at the fastest rates of the robot's hull on
that curvature (:class:`~stickslip.control.planning.Capabilities`). A carrot more than ``turn_angle`` off the
heading is turned to on the spot first. Within 0.2 ``lookahead`` of the end of an open path the two loops take
over, as the line-of-sight guidance ends a path: the translation loop on the distance along the heading, the
rotation loop on the bearing to the end point (folded into ±π/2, so the robot may back up), the offset across
as a lateral demand; within 0.2 mm, the final heading. The two loops get zero errors: the law
drives the robot through the feedforward alone until the end.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numba import njit

from stickslip.common.validation import ParameterError, check_real
from stickslip.control.allocation import wrap
from stickslip.control.capabilities import gauge
from stickslip.control.guidance import GuidanceBlock, Path, _point_at, progress
from stickslip.control.planning import Capabilities, Plan

__all__ = ["LAWS", "Tracker", "track"]

LAWS = ("plan", "pursuit")
"""The tracking laws by name."""
PLAN, PURSUIT = 1, 2
# mem slots: 0 segment reached (pursuit), 1 arrived, 2 lateral demand, 3 feedforward forward, 4 feedforward yaw,
# 5 samples done
_N_MEM = 6
# slots of a block's gains
_STEER, _V0, _REACH_F, _REACH_R, _STOP, _END_HEADING, _PACE, _H_SLACK, _P_SLACK, _BAND = range(10)
_N_GAINS = 10
_ARRIVE = 2e-4
"""Pure pursuit's loops turn to the final heading within this distance of the end point [m]."""
_END_LATERAL = 5e-4
"""Cross-track offset [m] at which pure pursuit's end approach asks for the full lateral speed."""


@dataclass(frozen=True)
class Tracker:
    """A plan and the law that follows it (module docstring), for ``run_closed_loop(path=...)``.

    Attributes:
        plan: the timed plan (:func:`~stickslip.control.planning.plan_path` or ``plan_goto``).
        caps: the capabilities the plan was made on (pure pursuit drives on their hull).
        law: "plan" (plan tracking) or "pursuit" (pure pursuit).
        path: the path the run is scored against (cross-track error); None: the plan's own track.
        steer_gain: k_s of the steering term [1/s].
        speed_floor: v_0 [m/s] of the steering term.
        cap: largest along-track error handed to the translation loop [m].
        lateral_scale: cross-track error [m] at which the full lateral speed is asked for (0: none).
        lookahead: pure pursuit's carrot distance [m].
        turn_angle: pure pursuit turns on the spot while the carrot is more than this off the heading [rad].
        stop_gain: pure pursuit slows onto the end point at this rate [1/s] (speed ∝ distance).
        pace: plan tracking runs the plan at this fraction of its own speed (≤ 1: room for the loops to correct).
        heading_slack, position_slack: the plan's clock slows linearly with the heading error [rad] and the
            distance to the plan's pose [m], and stops at either of these.
        band: the clock runs at full pace while both are within this fraction of their slacks (in [0, 1)).
    """

    plan: Plan
    caps: Capabilities
    law: str = "plan"
    path: Path | None = None
    steer_gain: float = 2.0
    speed_floor: float = 5e-4
    cap: float = 1e-3
    lateral_scale: float = 2e-4
    lookahead: float = 5e-3
    turn_angle: float = 0.5 * math.pi
    stop_gain: float = 2.0
    pace: float = 1.0
    heading_slack: float = 0.2
    position_slack: float = 2e-3
    band: float = 0.0

    def __post_init__(self) -> None:
        if not isinstance(self.plan, Plan):
            raise ParameterError(f"Tracker.plan must be a Plan, got {type(self.plan).__name__}")
        if not isinstance(self.caps, Capabilities):
            raise ParameterError(f"Tracker.caps must be Capabilities, got {type(self.caps).__name__}")
        if self.law not in LAWS:
            raise ParameterError(f"Tracker.law = {self.law!r}; allowed: {', '.join(LAWS)}")
        if self.path is not None and not isinstance(self.path, Path):
            raise ParameterError(f"Tracker.path must be a Path or None, got {type(self.path).__name__}")
        check_real("Tracker.pace", self.pace, low=0.0, low_open=True, high=1.0)
        check_real("Tracker.band", self.band, low=0.0, high=1.0, high_open=True)
        for name in (
            "steer_gain",
            "speed_floor",
            "cap",
            "lookahead",
            "stop_gain",
            "heading_slack",
            "position_slack",
        ):
            check_real(f"Tracker.{name}", getattr(self, name), low=0.0, low_open=True)
        check_real("Tracker.lateral_scale", self.lateral_scale, low=0.0)
        check_real("Tracker.turn_angle", self.turn_angle, low=0.0, low_open=True, high=math.pi)

    @property
    def track_path(self) -> Path:
        """The path the run is scored against."""
        return self.plan.geometry() if self.path is None else self.path

    def block(self, reach: tuple[float, float], ts: float) -> GuidanceBlock:
        """The compiled-loop record, for an allocation whose full output asks for ``reach`` (forward [m/s],
        yaw [rad/s]) and a controller period ``ts`` [s]."""
        geom = self.plan.geometry()
        pts = np.ascontiguousarray(geom.vertices())
        cum = np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(pts, axis=0).T))])
        end_heading = math.nan if self.plan.heading is None else self.plan.heading
        gains = np.empty(_N_GAINS)
        gains[_STEER], gains[_V0], gains[_REACH_F], gains[_REACH_R] = self.steer_gain, self.speed_floor, *reach
        gains[_STOP], gains[_END_HEADING], gains[_PACE] = self.stop_gain, end_heading, self.pace
        gains[_H_SLACK], gains[_P_SLACK], gains[_BAND] = self.heading_slack, self.position_slack, self.band
        mem = np.zeros(_N_MEM)
        mem[2] = math.nan
        return GuidanceBlock(True, pts, cum, False, float(self.lookahead), math.nan, 0.0, False, float(self.cap),
                             float(self.turn_angle), float(self.lateral_scale), mem,
                             PLAN if self.law == "plan" else PURSUIT,
                             self.plan.table(ts), self.caps.hull, gains)  # fmt: skip


@njit(cache=True)
def _hull_rates(hull, ds, dphi):  # type: ignore[no-untyped-def]
    """The fastest constant rates (forward [m/s], yaw [rad/s]) in the direction (``ds``, ``dphi``) on the hull
    (:func:`~stickslip.control.capabilities.gauge`); (0, 0) if none."""
    t = gauge(hull, ds, dphi)
    if t == 0.0 or not math.isfinite(t):
        return 0.0, 0.0
    return ds / t, dphi / t


@njit(cache=True)
def _plan_law(g, px, py, phi, x_body):  # type: ignore[no-untyped-def]
    plan = g.plan
    ts = plan[1, 0] - plan[0, 0]
    tau = g.mem[5]  # the plan's own time: it runs at `pace`, slower while the robot is behind
    j = min(int(tau / ts), plan.shape[0] - 2)
    f = min(1.0, max(0.0, tau / ts - j))
    x_r = plan[j, 1] + f * (plan[j + 1, 1] - plan[j, 1])
    y_r = plan[j, 2] + f * (plan[j + 1, 2] - plan[j, 2])
    phi_r = plan[j, 3] + f * (plan[j + 1, 3] - plan[j, 3])
    row = plan[j]
    dx = x_r - px
    dy = y_r - py
    c = math.cos(phi)
    s = math.sin(phi)
    e_a = dx * c + dy * s
    e_c = -dx * s + dy * c
    e_h = wrap(phi_r - phi)
    band = g.gains[_BAND]  # within this fraction of the slacks the clock runs at full pace
    late = max(abs(e_h) / g.gains[_H_SLACK], math.hypot(dx, dy) / g.gains[_P_SLACK])
    rate = g.gains[_PACE] * min(1.0, max(0.0, (1.0 - late) / (1.0 - band)))
    g.mem[5] = tau + rate * ts
    v_r = row[4] * rate
    v0 = g.gains[_V0]
    sigma = v_r / (abs(v_r) + v0)
    steer = sigma * math.atan(g.gains[_STEER] * e_c / (abs(v_r) + v0))
    g.mem[2] = max(-1.0, min(1.0, e_c / g.lateral)) if g.lateral > 0.0 else math.nan
    g.mem[3] = v_r / g.gains[_REACH_F]
    g.mem[4] = row[5] * rate / g.gains[_REACH_R]
    return x_body + max(-g.cap, min(g.cap, e_a)), phi + e_h + steer


@njit(cache=True)
def _pursuit_law(g, px, py, phi, x_body):  # type: ignore[no-untyped-def]
    pts = g.points
    n_seg = pts.shape[0] - 1
    total = g.cum[n_seg]
    _, _, s_here = progress(g, px, py)
    g.mem[2] = math.nan
    _, w_ccw = _hull_rates(g.hull, 0.0, 1.0)
    _, w_cw = _hull_rates(g.hull, 0.0, -1.0)
    end_x = pts[n_seg, 0]
    end_y = pts[n_seg, 1]
    c = math.cos(phi)
    sn = math.sin(phi)
    heading = g.gains[_END_HEADING]
    at_end = s_here + g.lookahead >= total
    if at_end and (g.mem[1] > 0.0 or math.hypot(end_x - px, end_y - py) < 0.2 * g.lookahead):
        # the last 0.2 lookahead: the loops take the robot onto the end point (distance along the heading,
        # bearing folded into ±π/2 so that it may back up), then turn it to the final heading
        g.mem[1] = 1.0
        g.mem[3] = 0.0
        g.mem[4] = 0.0
        ex = end_x - px
        ey = end_y - py
        dist = math.hypot(ex, ey)
        along = ex * c + ey * sn
        g.mem[2] = max(-1.0, min(1.0, (-ex * sn + ey * c) / _END_LATERAL))
        if dist > _ARRIVE:
            e_r = wrap(math.atan2(ey, ex) - phi)
            if abs(e_r) > 0.5 * math.pi:
                e_r = wrap(e_r - math.pi)
            return x_body + max(-g.cap, min(g.cap, along)), phi + e_r
        e_h = 0.0 if math.isnan(heading) else wrap(heading - phi)
        return x_body + along, phi + e_h
    lx, ly = _point_at(pts, g.cum, min(s_here + g.lookahead, total))
    ex = lx - px
    ey = ly - py
    dist = math.hypot(ex, ey)
    if dist <= 0.0:
        g.mem[3] = 0.0
        g.mem[4] = 0.0
        return x_body, phi
    alpha = wrap(math.atan2(ey, ex) - phi)
    if abs(alpha) > g.turn:  # the carrot is behind: turn on the spot towards it
        v = 0.0
        w = w_ccw if alpha > 0.0 else -w_cw
    else:
        kappa = 2.0 * math.sin(alpha) / max(dist, 1e-9)
        v, w = _hull_rates(g.hull, 1.0, kappa)
        if at_end:  # slow down onto the end point
            scale = min(1.0, g.gains[_STOP] * dist / max(v, 1e-12))
            v *= scale
            w *= scale
    g.mem[3] = v / g.gains[_REACH_F]
    g.mem[4] = w / g.gains[_REACH_R]
    return x_body, phi


@njit(cache=True)
def track(g, px, py, phi, x_body):  # type: ignore[no-untyped-def]
    """(x_d, φ_d) for the filtered pose (``px``, ``py``, ``phi``) and body coordinate ``x_body``; the lateral
    demand and the feedforward go to ``g.mem[2:5]`` (module docstring)."""
    if g.mode == PLAN:
        return _plan_law(g, px, py, phi, x_body)
    return _pursuit_law(g, px, py, phi, x_body)
