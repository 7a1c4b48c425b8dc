"""The map experiments: steady rates over the (V_e, V_d) square of the real motors (±3 V), from
:func:`stickslip.robot.maps.motion_map`, and against the motors' phase relation,
:func:`stickslip.robot.maps.phase_map`.

Not figures of the paper, but the pictures that tell a user what the robot can and cannot do: where it
translates, where it turns, and where it does not move at all (the stick region below ≈ 1.45 V, and the dead
band of the phase relation).
"""

from __future__ import annotations

import dataclasses
from pathlib import Path
from typing import Any

import numba
import numpy as np
import xarray as xr

from stickslip.common.atomic import write_netcdf
from stickslip.plots import figures as plots
from stickslip.robot.maps import PHASE_MAP_VOLTAGES, SPINS, map_steps, motion_map, phase_map
from stickslip.robot.plant import N_STATE, PLANT_DT
from stickslip.runs.experiment import Context, Estimate, Option, register

__all__ = ["PHASE_MAP_MU"]


def _estimate(options: dict[str, Any]) -> Estimate:
    n = int(options["grid"])
    steps = map_steps(n, 0.5, float(options["t_measure"]), float(options["t_max"]))
    return Estimate(steps, n * n * 8 * (N_STATE + 12), threads=numba.get_num_threads(), ticks=True)


@register(
    "motion-map",
    "steady forward speed and yaw rate over the (V_e, V_d) square within +-3 V, as heatmaps",
    figures="(new)",
    phase_mismatch=True,
    estimate=lambda params, options, quick: _estimate(options),
    grid=Option(31, "grid points per axis (up to 501: 251 001 cases)", low=2, high=501, quick=7),
    t_measure=Option(1.0, "shortest averaging window of each case [s]", low=0.05, high=3600.0, quick=0.2),
    t_max=Option(
        20.0,
        "longest averaging window (slow beats of near-equal motor speeds) [s]",
        low=0.05,
        high=3600.0,
        quick=1.0,
    ),
)
def run_motion_map(ctx: Context) -> list[Path]:
    """Compute and plot the motion map."""
    n = int(ctx.options["grid"])
    t_measure = float(ctx.options["t_measure"])
    t_max = float(ctx.options["t_max"])
    ds = motion_map(ctx.params, n=n, t_measure=t_measure, t_max=t_max, phases=ctx.phases)
    nc = ctx.out / "motion-map.nc"
    write_netcdf(ds, nc)
    return [nc, plots.save(plots.motion_map(ds), ctx.out / "motion-map.png")]


PHASE_MAP_MU = (0.1, 0.25, 0.36, 0.5)
"""Friction coefficients of the phase-map experiment (0.36 is Table 1), increasing."""
TABLE1_MU = 0.36
"""Table 1's friction coefficient: the μ of the phase-map figure."""
_QUICK_VOLTAGES = (2.6, 3.0)


def _phase_estimate(params: Any, options: dict[str, Any], quick: bool) -> Estimate:
    n_v = len(_QUICK_VOLTAGES if quick else PHASE_MAP_VOLTAGES)
    n_mu = 2 if quick else len(PHASE_MAP_MU)
    cases = n_mu * len(SPINS) * n_v * int(options["relations"])
    return Estimate(cases * 0.8 / PLANT_DT, cases * 8 * (N_STATE + 12), threads=numba.get_num_threads(),
                    ticks=True)  # fmt: skip


@register(
    "phase-map",
    "steady forward, lateral and yaw rates against the motors' phase relation, equal and opposite spin, "
    "at several voltages and mu",
    figures="(new)",
    estimate=_phase_estimate,
    fixes={
        "mu": "sweeps mu over 0.1, 0.25, 0.36, 0.5",
        "tau_m": "computes the map of a relation that stays put, with motors without lag",
        "mismatch": "computes the map of a relation that stays put, with matched motors",
    },
    relations=Option(48, "relation grid points on [0, 2 pi)", low=4, high=720, quick=12),
)
def run_phase_map(ctx: Context) -> list[Path]:
    """Compute the phase map at each μ of :data:`PHASE_MAP_MU` and plot it (the rates at Table 1's μ)."""
    n = int(ctx.options["relations"])
    voltages = _QUICK_VOLTAGES if ctx.quick else PHASE_MAP_VOLTAGES
    mus = (0.1, 0.36) if ctx.quick else PHASE_MAP_MU  # increasing: a monotonic coordinate (CF)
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
    write_netcdf(ds, nc, params=ctx.params)
    return [
        nc,
        plots.save(plots.phase_map(ds, mu=TABLE1_MU), ctx.out / "phase-map.png"),
        plots.save(plots.phase_map_friction(ds), ctx.out / "phase-map_friction.png"),
    ]
