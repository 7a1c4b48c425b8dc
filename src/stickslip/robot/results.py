"""Result objects of open-loop simulations, and their export to self-describing files (NetCDF via xarray)."""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from stickslip.robot.params import RobotParams

if TYPE_CHECKING:  # pragma: no cover
    import xarray as xr

__all__ = ["VARIABLES", "SimulationResult"]

# name -> (unit, description); the order is the order of the NetCDF variables.
VARIABLES: dict[str, tuple[str, str]] = {
    "X": ("m", "world x position of the centre of mass"),
    "Y": ("m", "world y position of the centre of mass"),
    "phi": ("rad", "yaw angle"),
    "x": ("m", "displacement along the body x axis, x = X cos(phi) + Y sin(phi) (eq 21)"),
    "Xdot": ("m/s", "world x velocity"),
    "Ydot": ("m/s", "world y velocity"),
    "phidot": ("rad/s", "yaw rate"),
    "theta_e": ("rad", "angle of motor e's eccentric mass (0 = top)"),
    "theta_d": ("rad", "angle of motor d's eccentric mass (0 = top)"),
    "omega_e": ("rad/s", "speed of motor e"),
    "omega_d": ("rad/s", "speed of motor d"),
    "N_a": ("N", "normal force on leg a"),
    "N_b": ("N", "normal force on leg b"),
    "N_c": ("N", "normal force on leg c"),
    "F_fx": ("N", "total leg friction force, body x"),
    "F_fy": ("N", "total leg friction force, body y"),
}


@dataclass(frozen=True)
class SimulationResult:
    """Recorded open-loop trajectory; every array has one entry per recorded sample (see :data:`VARIABLES`).

    Attributes:
        t: time of each sample [s].
        X, Y, phi, x, Xdot, Ydot, phidot, theta_e, theta_d, omega_e, omega_d, N_a, N_b, N_c, F_fx, F_fy:
            the recorded signals, units in :data:`VARIABLES`.
        params: the robot parameters of the run.
        dt: integration step [s].
        final_state: the full plant state after the last step (pass it as ``state`` to continue a run).
    """

    t: NDArray[np.float64]
    X: NDArray[np.float64]
    Y: NDArray[np.float64]
    phi: NDArray[np.float64]
    x: NDArray[np.float64]
    Xdot: NDArray[np.float64]
    Ydot: NDArray[np.float64]
    phidot: NDArray[np.float64]
    theta_e: NDArray[np.float64]
    theta_d: NDArray[np.float64]
    omega_e: NDArray[np.float64]
    omega_d: NDArray[np.float64]
    N_a: NDArray[np.float64]
    N_b: NDArray[np.float64]
    N_c: NDArray[np.float64]
    F_fx: NDArray[np.float64]
    F_fy: NDArray[np.float64]
    params: RobotParams
    dt: float
    final_state: NDArray[np.float64] = field(repr=False)

    @property
    def normal_forces(self) -> NDArray[np.float64]:
        """Normal forces (n, 3) of legs a, b, c [N]."""
        return np.column_stack([self.N_a, self.N_b, self.N_c])

    def to_dataset(self, attrs: dict[str, Any] | None = None) -> xr.Dataset:
        """The trajectory as an :class:`xarray.Dataset` with units and descriptions as attributes."""
        import xarray as xr

        data = {
            name: ("t", getattr(self, name), {"units": unit, "long_name": desc})
            for name, (unit, desc) in VARIABLES.items()
        }
        meta: dict[str, Any] = {f"param_{k}": v for k, v in self.params.__dict__.items()}
        meta["dt"] = self.dt
        meta.update(attrs or {})
        return xr.Dataset(data, coords={"t": ("t", self.t, {"units": "s", "long_name": "time"})}, attrs=meta)

    def to_netcdf(self, path: str | Path, attrs: dict[str, Any] | None = None) -> Path:
        """Write the trajectory to a NetCDF file at ``path`` (atomically: whole or absent) and return the path."""
        from stickslip.common.atomic import write_netcdf

        return write_netcdf(self.to_dataset(attrs), path)
