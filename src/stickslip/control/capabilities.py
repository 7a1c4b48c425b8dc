"""What a robot can hold on average: the convex hull of its phase map's steady motions, and its gauge.

Each entry of the phase map (:func:`stickslip.robot.maps.phase_map`) is a steady motion: a forward speed f
[m/s], a lateral speed and a yaw rate ω [rad/s]. Switching between entries mixes their rates, so the robot can
hold on average any point of the convex hull of its entries and of rest (0, 0). :class:`Capabilities` is that
hull in the (f, ω) plane — by default the slice at lateral speed 0, the mixtures with no sideslip — as faces
a_j · (f, ω) ≤ b_j; its gauge γ(d) = max_j (a_j · d) / b_j is the least time to move by d = (Δs, Δφ) at constant
rates (:mod:`stickslip.control.planning` plans paths on it).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cached_property

import numpy as np
import xarray as xr
from numba import njit
from numpy.typing import NDArray
from scipy.spatial import ConvexHull, QhullError

from stickslip.common.validation import ParameterError

__all__ = ["Capabilities", "gauge"]


@njit(cache=True)
def gauge(hull, ds, dphi):  # type: ignore[no-untyped-def]
    """The least time [s] to move ``ds`` [m] along the heading while turning ``dphi`` [rad] at constant rates
    inside the hull whose faces are the rows (a, b, c) of ``hull``, a·f + b·ω ≤ c: max (a ds + b dphi) / c over
    the faces (inf if the robot cannot move that way; 0 for no move)."""
    if ds == 0.0 and dphi == 0.0:
        return 0.0
    best = 0.0
    for j in range(hull.shape[0]):
        lhs = hull[j, 0] * ds + hull[j, 1] * dphi
        c = hull[j, 2]
        if c <= 1e-12 * (abs(hull[j, 0]) + abs(hull[j, 1])):  # a face through rest: no motion beyond it
            if lhs > 1e-15:
                return math.inf
            continue
        best = max(best, lhs / c)
    return best if best > 0.0 else math.inf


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
        try:
            f = np.asarray(forward, dtype=float)
            w = np.asarray(yaw, dtype=float)
        except (TypeError, ValueError):
            raise ParameterError(
                "Capabilities: forward and yaw must be arrays of real numbers [m/s], [rad/s]"
            ) from None
        if f.shape != w.shape or f.ndim > 1:
            raise ParameterError(f"Capabilities: forward has shape {f.shape} and yaw {w.shape}; allowed: two 1-D "
                                 "arrays of one length")  # fmt: skip
        f, w = f.ravel(), w.ravel()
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

    @cached_property
    def hull(self) -> NDArray[np.float64]:
        """The faces as rows (a, b, c) of a·f + b·ω ≤ c, the array :func:`gauge` and the compiled loop take."""
        return np.ascontiguousarray(np.column_stack([np.asarray(self.normals), np.asarray(self.offsets)]))

    def time(self, ds: float, dphi: float) -> float:
        """The least time [s] to move ``ds`` [m] along the heading (negative: backwards) while turning ``dphi``
        [rad] at constant rates: the hull's :func:`gauge` (inf if the robot cannot move that way)."""
        return float(gauge(self.hull, float(ds), float(dphi)))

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
