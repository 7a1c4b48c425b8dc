"""Motion primitives: a few constant voltage pairs and the steady rates they give, read off the motion map.

The table of :class:`~stickslip.control.allocation.Primitives`, the allocation that switches between them.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from stickslip.robot.maps import cached_motion_map
from stickslip.robot.params import RobotParams

__all__ = ["Primitive", "primitives"]


@dataclass(frozen=True)
class Primitive:
    """A motion primitive: constant voltages and the steady rates they give (from the motion map).

    Attributes:
        V_e, V_d: motor voltages [V]; forward: steady forward speed [m/s]; yaw: steady yaw rate [rad/s].
    """

    V_e: float
    V_d: float
    forward: float
    yaw: float


def primitives(
    params: RobotParams, *, n: int = 13, v_max: float = 3.0, t_measure: float = 1.0, t_max: float = 8.0
) -> tuple[Primitive, ...]:
    """Five primitives (stop, ±translation, ±yaw) for ``params``, from an ``n`` × ``n`` motion map.

    The mixer cannot rotate the robot at μ = 0.36 (V_e = V_d stays below the yaw slip threshold at the
    relation 0, plant.md T8); unequal voltage pairs do, slowly (≈ 0.01 rad/s), averaged over their beats.
    """
    ds = cached_motion_map(params, n=n, v_max=v_max, t_measure=t_measure, t_max=t_max)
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
