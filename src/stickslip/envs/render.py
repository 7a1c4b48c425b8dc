"""Frames of the environment for ``render_mode="rgb_array"`` (Gymnasium's ``RecordVideo``, Stable-Baselines3's
video callbacks): the robot from above, its goal, and the time, drawn with matplotlib off screen."""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

__all__ = ["FRAME_SIZE", "frame"]

FRAME_SIZE = (320, 240)
"""Width and height of a frame [px]."""


def frame(X: float, Y: float, phi: float, goal_x: float, goal_phi: float, t: float, length: float,
          size: tuple[int, int] = FRAME_SIZE) -> NDArray[np.uint8]:  # fmt: skip
    """One RGB frame (height, width, 3) of the robot at world (``X``, ``Y``) [m] with heading ``phi`` [rad]: a
    triangle of the robot's base ``length`` [m] pointing along its heading, the goal x as a dashed line and the
    goal heading as an arrow at it, the time ``t`` [s] in a corner. Axes in mm; the view keeps robot and goal."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    w, h = size
    fig = Figure(figsize=(w / 100, h / 100), dpi=100)
    canvas = FigureCanvasAgg(fig)
    ax = fig.add_axes((0.12, 0.14, 0.85, 0.8))
    mm = 1e3
    c, s = math.cos(phi), math.sin(phi)
    body = np.array([[0.6, 0.0], [-0.4, 0.35], [-0.4, -0.35], [0.6, 0.0]]) * length
    pts = body @ np.array([[c, s], [-s, c]]) + np.array([X, Y])
    ax.fill(pts[:, 0] * mm, pts[:, 1] * mm, color="#4c72b0", alpha=0.8)
    ax.axvline(goal_x * mm, color="#c44e52", ls="--", lw=1, zorder=3)
    tip = ((goal_x + 0.5 * length * math.cos(goal_phi)) * mm, 0.5 * length * math.sin(goal_phi) * mm)
    ax.annotate(
        "", xy=tip, xytext=(goal_x * mm, 0.0), arrowprops={"arrowstyle": "->", "color": "#c44e52"}, zorder=3
    )
    span = max(abs(X - goal_x) + 1.2 * length, 2.5 * length)
    mid = 0.5 * (X + goal_x)
    ax.set_xlim((mid - span / 2 * 1.2) * mm, (mid + span / 2 * 1.2) * mm)
    half = 0.75 * span * h / w
    ax.set_ylim((Y - half) * mm, (Y + half) * mm)
    ax.set_aspect("equal", adjustable="box")
    ax.set_xlabel("X [mm]", fontsize=7)
    ax.set_ylabel("Y [mm]", fontsize=7)
    ax.tick_params(labelsize=6)
    ax.text(0.02, 0.95, f"t = {t:.2f} s", transform=ax.transAxes, fontsize=7, va="top")
    canvas.draw()
    rgba = np.asarray(canvas.buffer_rgba())
    return np.ascontiguousarray(rgba[..., :3], dtype=np.uint8)
