"""Geometry of the robot drawn from above, as pure functions of its pose (no drawing here).

Frames follow plant.md §1.1: world (X, Y); body x forward, y left, yaw φ; legs a = (√3l/6, l/2),
b = (−√3l/3, 0), c = (√3l/6, −l/2); motor e at (0, −d1), motor d at (0, +d1). Each eccentric turns in the
body x–z plane, θ = 0 with its mass at the top; its mass sits at x = −r_e sin θ_e (motor e) and
x = +r_d sin θ_d (motor d), z = r cos θ (the directions of the forces of §1.2). Seen from above only x would
move, so the drawing lays each motor's x–z plane flat, with up (z) pointing away from the centre line (−y for
motor e, +y for motor d): a mirror-symmetric picture is a symmetric drive (translation, V_e = −V_d).

All lengths in metres, angles in radians.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike, NDArray

from stickslip.common.validation import ParameterError, check_real
from stickslip.robot.params import RobotParams

__all__ = [
    "body_to_world",
    "eccentric_points",
    "frame_times",
    "heading_arrow",
    "leg_points",
    "motor_points",
    "target_line",
    "view_limits",
]


def body_to_world(X: float, Y: float, phi: float, points: ArrayLike) -> NDArray[np.float64]:
    """Body-frame points (n, 2) [m] in world coordinates for the pose (X, Y, φ): R(φ) p + (X, Y)."""
    p = np.asarray(points, dtype=float).reshape(-1, 2)
    c, s = math.cos(phi), math.sin(phi)
    return np.column_stack([X + c * p[:, 0] - s * p[:, 1], Y + s * p[:, 0] + c * p[:, 1]])


def leg_points(params: RobotParams, X: float, Y: float, phi: float) -> NDArray[np.float64]:
    """World positions (3, 2) [m] of legs a, b, c."""
    return body_to_world(X, Y, phi, params.leg_positions)


def motor_points(params: RobotParams, X: float, Y: float, phi: float) -> NDArray[np.float64]:
    """World positions (2, 2) [m] of the axes of motor e (0, −d1) and motor d (0, +d1)."""
    return body_to_world(X, Y, phi, [(0.0, -params.d1), (0.0, params.d1)])


def eccentric_points(
    params: RobotParams,
    X: float,
    Y: float,
    phi: float,
    theta_e: float | ArrayLike,
    theta_d: float | ArrayLike,
    scale: float = 1.0,
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """World positions [m] of the eccentric masses of motors e and d at angles ``theta_e``, ``theta_d`` [rad]
    (scalars or arrays, one point each), their x–z plane laid flat outward (module docstring), radii r_e, r_d
    drawn ``scale`` times larger. Returns (points of e (n, 2), points of d (m, 2))."""
    te = np.atleast_1d(np.asarray(theta_e, dtype=float))
    td = np.atleast_1d(np.asarray(theta_d, dtype=float))
    re, rd = scale * params.r_e, scale * params.r_d
    body_e = np.column_stack([-re * np.sin(te), -params.d1 - re * np.cos(te)])
    body_d = np.column_stack([rd * np.sin(td), params.d1 + rd * np.cos(td)])
    return body_to_world(X, Y, phi, body_e), body_to_world(X, Y, phi, body_d)


def heading_arrow(params: RobotParams, X: float, Y: float, phi: float, length: float | None = None
                  ) -> NDArray[np.float64]:  # fmt: skip
    """Start and end (2, 2) [m] of an arrow from the centre of mass along the body x axis (default length:
    the distance from the centre to the front edge of the leg triangle, √3l/6, plus l/4)."""
    length = math.sqrt(3.0) * params.l / 6.0 + params.l / 4.0 if length is None else length
    return body_to_world(X, Y, phi, [(0.0, 0.0), (length, 0.0)])


def target_line(x_d: float, phi: float, half_length: float) -> NDArray[np.float64]:
    """Two points (2, 2) [m] of the line where x = X cos φ + Y sin φ (eq 21) equals ``x_d`` at yaw φ: through
    x_d (cos φ, sin φ), across the heading, ``half_length`` to each side."""
    c, s = math.cos(phi), math.sin(phi)
    cx, cy = x_d * c, x_d * s
    return np.array([[cx + half_length * s, cy - half_length * c], [cx - half_length * s, cy + half_length * c]])


def frame_times(start: float, end: float, speed: float, fps: float) -> NDArray[np.float64]:
    """Robot times [s] of the frames of an animation from ``start`` to ``end`` (included when on the grid)
    played ``speed`` times faster than real time at ``fps`` frames per second: spacing speed/fps."""
    start = check_real("start", start, low=0.0)
    end = check_real("end", end, low=start, low_open=True)
    speed = check_real("speed", speed, low=0.0, low_open=True)
    fps = check_real("fps", fps, low=0.0, low_open=True)
    spacing = speed / fps
    n = int(math.floor((end - start) / spacing * (1.0 + 1e-12))) + 1
    if n < 1:  # pragma: no cover - end > start and spacing > 0
        raise ParameterError("no frames")
    return start + spacing * np.arange(n, dtype=np.float64)


def view_limits(points: ArrayLike, margin: float, aspect: float = 1.0) -> tuple[float, float, float, float]:
    """(xmin, xmax, ymin, ymax) [m] holding every point (n, 2) with ``margin`` around, widened to the
    width/height ``aspect`` of the axes."""
    p = np.asarray(points, dtype=float).reshape(-1, 2)
    p = p[np.all(np.isfinite(p), axis=1)]
    x0, y0 = p.min(axis=0) - margin
    x1, y1 = p.max(axis=0) + margin
    w, h = x1 - x0, y1 - y0
    if w < aspect * h:
        grow = (aspect * h - w) / 2.0
        x0, x1 = x0 - grow, x1 + grow
    else:
        grow = (w / aspect - h) / 2.0
        y0, y1 = y0 - grow, y1 + grow
    return float(x0), float(x1), float(y0), float(y1)
