"""The map experiments: steady rates over the (V_e, V_d) square of the real motors (±3 V), from
:func:`stickslip.maps.motion_map`, and against the motors' phase relation, :func:`stickslip.maps.phase_map`.

Not a figure of the paper, but the picture that tells a user what the robot can and cannot do: where it
translates, where it turns, and where it does not move at all (the stick region below ≈ 1.45 V).
"""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import xarray as xr

from .. import plots
from ..maps import motion_map, phase_map
from . import Context, Option, register

__all__: list[str] = []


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
    ds.to_netcdf(nc, engine="scipy")
    return [nc, plots.save(plots.motion_map(ds), ctx.out / "motion-map.png")]


PHASE_MAP_MU = (0.1, 0.25, 0.36, 0.5)
"""Friction coefficients of the phase-map experiment (0.36 is Table 1)."""


@register(
    "phase-map",
    "steady forward, lateral and yaw rates against the motors' phase relation, equal and opposite spin, "
    "at several voltages and mu",
    figures="(new)",
    relations=Option(48, "relation grid points on [0, 2 pi)", low=4, high=720),
)
def run_phase_map(ctx: Context) -> list[Path]:
    """Compute the phase map at each μ of :data:`PHASE_MAP_MU` (the user's μ first if set) and plot it."""
    n = 12 if ctx.quick else int(ctx.options["relations"])
    voltages = (2.6, 3.0) if ctx.quick else (2.2, 2.4, 2.6, 2.8, 3.0)
    mus = (ctx.params.mu, *(m for m in PHASE_MAP_MU if m != ctx.params.mu))
    if ctx.quick:
        mus = mus[:2]
    maps = [
        phase_map(dataclasses.replace(ctx.params, mu=mu), voltages=voltages, n_relation=n, t_measure=0.5)
        for mu in mus
    ]
    ds = xr.concat(maps, dim=xr.DataArray(np.asarray(mus), dims="mu", name="mu"), combine_attrs="drop_conflicts")
    ds["mu"].attrs.update(units="1", long_name="Coulomb friction coefficient")
    for r in ("++", "+-"):
        fwd = ds.forward_speed.sel(spin=r)
        yaw = float(abs(ds.yaw_rate.sel(spin=r)).max())
        print(f"    {r}: forward {float(fwd.min()) * 1e3:+.2f} .. {float(fwd.max()) * 1e3:+.2f} mm/s, "
              f"|yaw| up to {yaw:.3f} rad/s over mu = {list(mus)}")  # fmt: skip
    nc = ctx.out / "phase-map.nc"
    ds.to_netcdf(nc, engine="scipy")
    return [
        nc,
        plots.save(plots.phase_map(ds), ctx.out / "phase-map.png"),
        plots.save(plots.phase_map_friction(ds), ctx.out / "phase-map_friction.png"),
    ]
