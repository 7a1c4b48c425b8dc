"""Motion map: steady forward speed and yaw rate over the (V_e, V_d) square of the real motors (±3 V).

Not a figure of the paper, but the picture that tells a user what the robot can and cannot do: where it
translates, where it turns, and where it does not move at all (the stick region below ≈ 1.45 V).
"""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import xarray as xr

from .. import plots
from ..actuator import motor_speed
from ..params import RobotParams
from ..plant import pack_params, steady_rates_batch
from ..runs.atomic import write_netcdf
from . import Context, Option, register

__all__ = ["motion_map"]


def measuring_windows(omegas: np.ndarray, t_measure: float, t_max: float) -> np.ndarray:
    """Averaging window [s] per case: ``t_measure``, or whole beat periods (≥ 2), capped at ``t_max``."""
    a = np.abs(omegas)
    dw = np.abs(a[:, 0] - a[:, 1])
    beating = (dw > 1e-9) & (a.min(axis=1) > 0.0)
    t_beat = np.where(beating, 2.0 * np.pi / np.where(beating, dw, 1.0), 0.0)
    m = np.maximum(2, np.ceil(t_measure / np.where(beating, t_beat, 1.0)))
    return np.where(beating, np.minimum(m * t_beat, max(t_max, t_measure)), t_measure)


def motion_map(
    params: RobotParams,
    *,
    n: int = 31,
    v_max: float = 3.0,
    t_settle: float = 0.5,
    t_measure: float = 1.0,
    t_max: float = 20.0,
    phases: tuple[float, float] = (0.0, 0.0),
    dt: float = 1e-5,
) -> xr.Dataset:
    """Steady body-frame rates on an ``n`` × ``n`` grid of constant (V_e, V_d) in [−v_max, v_max]² [V].

    Each case starts at rest, settles for ``t_settle`` [s] and is averaged with a Hann window over at least
    ``t_measure`` [s]. Motors at different speeds drift through every relative phase, once per beat period
    T_b = 2π / ||ω_e| − |ω_d||, and the motion changes with that phase (plant.md §2.8): for those cases the window
    is a whole number (≥ 2) of beat periods, at most ``t_max`` [s], so the map shows the long-run mean. On the
    two diagonals |V_e| = |V_d| the phase stays locked at ``phases``. Cases run in parallel on all cores (Numba
    ``prange``).
    """
    v = np.linspace(-v_max, v_max, n)
    ve, vd = np.meshgrid(v, v, indexing="ij")
    volts = np.column_stack([ve.ravel(), vd.ravel()])
    omegas = np.ascontiguousarray(motor_speed(volts))
    windows = measuring_windows(omegas, t_measure, t_max)
    out = np.empty((omegas.shape[0], 3))
    steady_rates_batch(pack_params(params), omegas, np.asarray(phases, float), t_settle, windows, dt, out)
    shape = (n, n)
    dims = ("V_e", "V_d")
    return xr.Dataset(
        {
            "forward_speed": (dims, out[:, 0].reshape(shape), {"units": "m/s", "long_name": "forward speed"}),
            "lateral_speed": (dims, out[:, 1].reshape(shape), {"units": "m/s", "long_name": "lateral speed"}),
            "yaw_rate": (dims, out[:, 2].reshape(shape), {"units": "rad/s", "long_name": "yaw rate"}),
            "window": (dims, windows.reshape(shape), {"units": "s", "long_name": "averaging window"}),
        },
        coords={
            "V_e": ("V_e", v, {"units": "V", "long_name": "voltage of motor e"}),
            "V_d": ("V_d", v, {"units": "V", "long_name": "voltage of motor d"}),
        },
        attrs={
            "t_settle": t_settle,
            "t_measure": t_measure,
            "dt": dt,
            "averaging": "Hann-weighted mean of body-frame velocities over whole beat periods (see window)",
            "phase_mismatch": phases[1] - phases[0],
            **{f"param_{f}": val for f, val in dataclasses.asdict(params).items()},
        },
    )


@register(
    "motion-map",
    "steady forward speed and yaw rate over the (V_e, V_d) square within +-3 V, as heatmaps",
    figures="(new)",
    grid=Option(31, "grid points per axis", low=2),
    t_measure=Option(1.0, "shortest averaging window of each case [s]", low=0.05),
    t_max=Option(20.0, "longest averaging window (slow beats of near-equal motor speeds) [s]", low=0.05),
)
def run_motion_map(ctx: Context) -> list[Path]:
    """Compute and plot the motion map."""
    n = 7 if ctx.quick else int(ctx.options["grid"])
    t_measure = 0.2 if ctx.quick else float(ctx.options["t_measure"])
    t_max = 1.0 if ctx.quick else float(ctx.options["t_max"])
    ds = motion_map(ctx.params, n=n, t_measure=t_measure, t_max=t_max, phases=ctx.phases)
    nc = ctx.out / "motion-map.nc"
    write_netcdf(ds, nc)
    return [nc, plots.save(plots.motion_map(ds), ctx.out / "motion-map.png")]
