"""The robot's cycle-averaged nonlinear model as a python-control ``NonlinearIOSystem`` (extra
``stickslip[control]``).

Averaged over its motor cycles, the robot is a planar vehicle whose body-frame rates are set by the motors'
common voltage |V| and phase relation ψ through its phase map F (:mod:`stickslip.robot.maps`):

    (v, w, r) = F(spin, |V|, ψ),    ẋ = v cos φ − w sin φ,   ẏ = v sin φ + w cos φ,   φ̇ = r,

with (x, y) [m] the position in the world frame, φ [rad] the heading, v, w [m/s] the forward and lateral speed
and r [rad/s] the yaw rate. :func:`averaged_model` gives it to python-control for
``control.input_output_response``, nonlinear MPC (``control.optimal``) or ``control.linearize``: states and
outputs ``x``, ``y``, ``phi``; inputs ``V`` (the common voltage magnitude [V]) and ``psi`` (the relation the
motors hold [rad]), for one spin family fixed when the model is made.

Where it holds (the same as the phase map's): on time scales of several motor periods (a period is 41 ms at
3 V), with the relation held or moved slowly against the motors' speed, motors without lag (``tau_m`` = 0:
with a lag the rates follow the voltage after ~``tau_m``); F is interpolated linearly in |V| between the map's
voltages and periodically in ψ between its relations. |V| outside the map's range is refused by
:func:`averaged_rates`; inside the simulation (the ODE solver cannot take an error) it is held at the nearest
end of the range, and :func:`averaged_model` says which range that is in the system's name.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, Any

import numpy as np

from stickslip.common.validation import ParameterError, check_real
from stickslip.interop.lti import _control
from stickslip.robot.maps import SPINS, cached_phase_map
from stickslip.robot.params import RobotParams

if TYPE_CHECKING:  # pragma: no cover
    import control
    import xarray as xr

__all__ = ["AveragedRates", "averaged_model", "averaged_rates"]

STATES = ("x", "y", "phi")
"""States and outputs of :func:`averaged_model`: position x, y [m], heading φ [rad]."""
INPUTS = ("V", "psi")
"""Inputs of :func:`averaged_model`: common voltage magnitude |V| [V], phase relation ψ [rad]."""


class AveragedRates:
    """F(|V|, ψ) of one spin family from a phase map: (forward [m/s], lateral [m/s], yaw [rad/s]), bilinear in
    |V| and ψ (ψ periodic)."""

    def __init__(self, phase_map: xr.Dataset, spin: str) -> None:
        if spin not in SPINS:
            raise ParameterError(f"spin = {spin!r}; allowed: {', '.join(SPINS)}")
        self.spin = spin
        self.voltages = np.asarray(phase_map.voltage.values, dtype=float)
        rel = np.asarray(phase_map.relation.values, dtype=float)
        self.relations = np.append(rel, rel[0] + 2.0 * math.pi)
        table = np.stack([phase_map[v].sel(spin=spin).values for v in ("forward_speed", "lateral_speed",
                                                                           "yaw_rate")])  # fmt: skip
        self.table = np.concatenate([table, table[:, :, :1]], axis=2)  # (3, voltage, relation + wrap)

    @property
    def voltage_range(self) -> tuple[float, float]:
        """The map's voltages [V], lowest and highest."""
        return float(self.voltages[0]), float(self.voltages[-1])

    def __call__(self, voltage: float, relation: float) -> np.ndarray:
        """The rates at |V| = ``voltage`` (held within :attr:`voltage_range`), ψ = ``relation`` [rad]."""
        v = min(max(float(voltage), self.voltages[0]), self.voltages[-1])
        psi = float(relation) % (2.0 * math.pi) + self.relations[0]
        i = int(np.clip(np.searchsorted(self.voltages, v) - 1, 0, self.voltages.size - 2))
        j = int(np.clip(np.searchsorted(self.relations, psi) - 1, 0, self.relations.size - 2))
        a = (v - self.voltages[i]) / (self.voltages[i + 1] - self.voltages[i])
        b = (psi - self.relations[j]) / (self.relations[j + 1] - self.relations[j])
        t = self.table
        return ((1 - a) * (1 - b) * t[:, i, j] + a * (1 - b) * t[:, i + 1, j] + (1 - a) * b * t[:, i, j + 1]
                + a * b * t[:, i + 1, j + 1])  # fmt: skip


def averaged_rates(
    params: RobotParams | None = None,
    *,
    spin: str = "++",
    voltage: float = 3.0,
    relation: float = 1.9635,
    phase_map: xr.Dataset | None = None,
) -> tuple[float, float, float]:
    """The averaged model's steady (forward [m/s], lateral [m/s], yaw [rad/s]) at (``spin``, ``voltage`` [V],
    ``relation`` [rad]); ``voltage`` outside the map's range is refused."""
    rates = AveragedRates(_map(params, phase_map), spin)
    low, high = rates.voltage_range
    check_real("averaged_rates voltage", voltage, low=low, high=high)
    check_real("averaged_rates relation", relation)
    return tuple(float(r) for r in rates(voltage, relation))  # type: ignore[return-value]


def _map(params: RobotParams | None, phase_map: xr.Dataset | None) -> xr.Dataset:
    params = RobotParams() if params is None else params
    if not isinstance(params, RobotParams):
        raise ParameterError(f"averaged_model params must be a RobotParams, got {type(params).__name__}")
    return cached_phase_map(params) if phase_map is None else phase_map


def averaged_model(
    params: RobotParams | None = None, *, spin: str = "++", phase_map: xr.Dataset | None = None,
    name: str | None = None,
) -> control.NonlinearIOSystem:  # fmt: skip
    """The cycle-averaged nonlinear model (module docstring) of robot ``params`` for spin family ``spin``, as a
    continuous-time ``control.NonlinearIOSystem`` (states = outputs ``x``, ``y`` [m], ``phi`` [rad]; inputs
    ``V`` [V], ``psi`` [rad]).

    ``phase_map``: the map to use (default: the robot's own, :func:`stickslip.robot.maps.cached_phase_map`;
    the first call for a robot computes it, about 10 s on 2 cores, then it is read from the disk cache).
    """
    ct = _control()
    rates = AveragedRates(_map(params, phase_map), spin)

    def update(t: float, state: np.ndarray, u: np.ndarray, p: Any) -> np.ndarray:
        v, w, r = rates(u[0], u[1])
        c, s = math.cos(state[2]), math.sin(state[2])
        return np.array([v * c - w * s, v * s + w * c, r])

    def output(t: float, state: np.ndarray, u: np.ndarray, p: Any) -> np.ndarray:
        return np.asarray(state, dtype=float)

    low, high = rates.voltage_range
    family = {"++": "equal", "--": "equal_back", "+-": "opposite", "-+": "opposite_back"}[spin]
    default = f"stickslip_averaged_{family}_V{round(low * 1000)}to{round(high * 1000)}mV"
    return ct.nlsys(update, output, states=list(STATES), inputs=list(INPUTS), outputs=list(STATES),
                    name=name or default)  # fmt: skip
