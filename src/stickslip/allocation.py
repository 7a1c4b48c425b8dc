"""Motion primitives read off the motion map, for the switching allocation of the closed loop.

The mixer of plant.md §1.6 cannot rotate the robot at μ = 0.36: V_e = V_d stays below the yaw slip threshold
within ±3 V (plant.md T8). Unequal voltage pairs do rotate it, slowly (≈ 0.01 rad/s). :func:`primitives`
computes the steady rates of a grid of voltage pairs for the given robot and keeps five: stop, forward and
backward translation at ±3 V, and the pairs with the largest positive and negative long-run yaw rate.
"""

from __future__ import annotations

import numpy as np

from .closed_loop import Primitive
from .maps import motion_map
from .params import RobotParams

__all__ = ["primitives"]


def primitives(
    params: RobotParams, *, n: int = 13, v_max: float = 3.0, t_measure: float = 1.0, t_max: float = 8.0
) -> tuple[Primitive, ...]:
    """The five primitives (stop, ±translation, ±yaw) for ``params``, from an ``n`` × ``n`` motion map."""
    ds = motion_map(params, n=n, v_max=v_max, t_measure=t_measure, t_max=t_max)
    v = ds.V_e.values
    fwd = ds.forward_speed.values
    yaw = ds.yaw_rate.values
    out = [Primitive(0.0, 0.0, 0.0, 0.0)]
    i_top = int(np.argmin(np.abs(v - v_max)))
    i_bottom = int(np.argmin(np.abs(v + v_max)))
    out.append(Primitive(v[i_top], v[i_bottom], float(fwd[i_top, i_bottom]), float(yaw[i_top, i_bottom])))
    out.append(Primitive(v[i_bottom], v[i_top], float(fwd[i_bottom, i_top]), float(yaw[i_bottom, i_top])))
    for sign in (1.0, -1.0):
        i, j = np.unravel_index(int(np.argmax(sign * yaw)), yaw.shape)
        out.append(Primitive(float(v[i]), float(v[j]), float(fwd[i, j]), float(yaw[i, j])))
    return tuple(out)
