"""Open-loop parameter sweeps of the paper's §3-1: leg stiffness k (Figs 5–7) and friction μ (Figs 8–10).

Each sweep drives the robot in translation (V_e = −V_d) at two operating points, the paper's 455.6 rad/s (set
directly: eq 20 cannot reach it below 3 V, plant.md §2.3) and the ±3 V limit of the real motors, and records
X, Y and φ against time for every value of the swept parameter.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
import xarray as xr

from .. import plots
from ..analysis import steady_rates
from ..budget import format_bytes, memory_limit
from ..params import RobotParams
from ..plausibility import MOTOR_SPEED, UNLOADED, allowing
from ..runs.atomic import write_netcdf
from ..simulation import BYTES_PER_SAMPLE, check_stable, simulate
from ..validation import ParameterError
from . import PLANT_DT, Context, Estimate, Option, register

__all__ = ["DRIVES", "K_VALUES", "MU_VALUES", "sweep"]

DRIVES: dict[str, dict[str, tuple[float, float]]] = {
    "455.6 rad/s": {"omegas": (455.6, -455.6)},
    "3 V": {"voltages": (3.0, -3.0)},
}
"""Translation operating points: name -> keyword arguments of :func:`~stickslip.simulate`."""
INTENDED = {"455.6 rad/s": (MOTOR_SPEED, UNLOADED)}
"""Plausibility warnings silenced on purpose per drive: the paper sets 455.6 rad/s directly (beyond eq 20)."""

K_VALUES = (1e2, 1e3, 1e4, 72_509.185, 1e5, 1e6)
"""Leg stiffnesses [N/m] of the k sweep (plant.md T11; 72 509 N/m is Table 1)."""
MU_VALUES = (0.05, 0.1, 0.2, 0.3, 0.36, 0.5, 0.7, 0.9)
"""Friction coefficients of the μ sweep (plant.md T10; 0.36 is Table 1)."""

_UNITS = {"k": ("N/m", "leg tangential stiffness"), "mu": ("1", "Coulomb friction coefficient")}


def sweep(
    params: RobotParams,
    name: str,
    values: Sequence[float],
    *,
    duration: float = 2.0,
    record_interval: float = 2e-4,
    phases: tuple[float, float] = (0.0, 0.0),
    drives: dict[str, dict[str, tuple[float, float]]] = DRIVES,
    t_steady: float = 0.3,
    max_memory: float | None = None,
) -> xr.Dataset:
    """Simulate every (drive, value) case; returns trajectories (drive, value, t) and steady rates.

    ``name`` is the swept RobotParams field; ``duration`` [s] of each run; trajectories are recorded every
    ``record_interval`` [s]; steady rates are means over whole motor periods after ``t_steady`` [s]. Every case
    is checked against the stability limit, and the whole sweep against the memory limit ``max_memory``
    [bytes] (default ``$STICKSLIP_MEMORY_LIMIT`` or 4 GiB), before any case runs.
    """
    dt = PLANT_DT
    record_every = max(1, round(record_interval / dt))
    n_rec = round(duration / dt) // record_every + 1
    for value in values:
        check_stable(dataclasses.replace(params, **{name: float(value)}), dt, where=f" at {name} = {value:g}")
    need = sweep_memory(len(drives) * len(values), duration, record_interval)
    limit = memory_limit(max_memory)
    if need > limit:
        raise ParameterError(
            f"record_interval = {record_interval:g} s would keep about {format_bytes(need)} for "
            f"{len(drives) * len(values)} runs of {duration:g} s (limit {format_bytes(limit)}); allowed: a longer "
            "record_interval or a shorter duration"
        )
    traj = {sig: np.empty((len(drives), len(values), n_rec)) for sig in ("X", "Y", "phi", "x")}
    rates = {r: np.empty((len(drives), len(values))) for r in ("speed", "lateral_rate", "yaw_rate")}
    t = np.arange(n_rec) * (record_every * dt)
    for i, drive in enumerate(drives.values()):
        for j, value in enumerate(values):
            p = dataclasses.replace(params, **{name: float(value)})
            with allowing(*INTENDED.get(list(drives)[i], ())):
                r = simulate(p, t_end=duration, dt=dt, phases=phases, record_every=record_every, **drive)
            for sig in traj:
                traj[sig][i, j] = getattr(r, sig)
            sr = steady_rates(r, t_start=t_steady)
            rates["speed"][i, j] = sr.forward
            rates["lateral_rate"][i, j] = sr.Ydot
            rates["yaw_rate"][i, j] = sr.phidot
    unit, long_name = _UNITS.get(name, ("", name))
    dims3 = ("drive", name, "t")
    dims2 = ("drive", name)
    ds = xr.Dataset(
        {
            "X": (dims3, traj["X"], {"units": "m", "long_name": "world x position"}),
            "Y": (dims3, traj["Y"], {"units": "m", "long_name": "world y position"}),
            "phi": (dims3, traj["phi"], {"units": "rad", "long_name": "yaw angle"}),
            "x": (dims3, traj["x"], {"units": "m", "long_name": "body-axis displacement (eq 21)"}),
            "speed": (dims2, rates["speed"], {"units": "m/s", "long_name": "steady forward speed"}),
            "lateral_rate": (dims2, rates["lateral_rate"], {"units": "m/s", "long_name": "steady dY/dt"}),
            "yaw_rate": (dims2, rates["yaw_rate"], {"units": "rad/s", "long_name": "steady yaw rate"}),
        },
        coords={
            "drive": ("drive", list(drives), {"long_name": "operating point (translation, V_e = -V_d)"}),
            name: (name, np.asarray(values, dtype=float), {"units": unit, "long_name": long_name}),
            "t": ("t", t, {"units": "s", "long_name": "time"}),
        },
        attrs={
            "swept": name,
            "phase_mismatch": phases[1] - phases[0],
            "dt": dt,
            "t_steady": t_steady,
            **{f"param_{f}": v for f, v in dataclasses.asdict(params).items() if f != name},
        },
    )
    return ds


def sweep_memory(n_cases: int, duration: float, record_interval: float) -> float:
    """Peak memory [bytes] of a sweep: its trajectories plus one simulation's record."""
    record_every = max(1, round(record_interval / PLANT_DT))
    n_rec = round(duration / PLANT_DT) // record_every + 1
    return n_rec * (n_cases * 4 * 8 + BYTES_PER_SAMPLE)


def _values(values: Sequence[float], quick: bool) -> Sequence[float]:
    return values[:: max(1, len(values) // 3)] if quick else values


def _variants(name: str, values: Sequence[float]) -> Any:
    def variants(params: RobotParams, options: dict[str, Any], quick: bool) -> list[tuple[str, RobotParams]]:
        return [
            (f" at {name} = {v:g} of the sweep", dataclasses.replace(params, **{name: float(v)}))
            for v in _values(values, quick)
        ]

    return variants


def _estimate(values: Sequence[float]) -> Any:
    def estimate(params: RobotParams, options: dict[str, Any], quick: bool) -> Estimate:
        n = len(DRIVES) * len(_values(values, quick))
        duration, interval = float(options["duration"]), float(options["record_interval"])
        need = sweep_memory(n, duration, interval)
        ok_interval = interval * math.ceil(need / memory_limit())
        return Estimate(
            n * duration / PLANT_DT, need, ticks=True,
            shrink=f"--opt record_interval >= {ok_interval:.3g} or a shorter --opt duration",
        )  # fmt: skip

    return estimate


def _run_sweep(ctx: Context, name: str, values: Sequence[float], stem: str) -> list[Path]:
    duration = float(ctx.options["duration"])
    values = _values(values, ctx.quick)
    ds = sweep(
        ctx.params, name, values, duration=duration, phases=ctx.phases,
        record_interval=float(ctx.options["record_interval"]),
    )  # fmt: skip
    nc = ctx.out / f"{stem}.nc"
    write_netcdf(ds, nc)
    written = [nc]
    for drive in ds.drive.values:
        slug = str(drive).replace(" ", "").replace("/", "_").replace(".", "p")
        written.append(plots.save(plots.sweep_trajectories(ds, str(drive)), ctx.out / f"{stem}_{slug}.png"))
    written.append(plots.save(plots.sweep_speeds(ds), ctx.out / f"{stem}_speed.png"))
    return written


@register(
    "leg-stiffness",
    "X, Y and phi against time for several leg stiffnesses k, at 455.6 rad/s and at 3 V",
    figures="Figs 5-7",
    fixes={"k": "sweeps k over 100 ... 1e6 N/m"},
    phase_mismatch=True,
    variants=_variants("k", K_VALUES),
    estimate=_estimate(K_VALUES),
    duration=Option(2.0, "simulated time of each run [s]", low=0.4, quick=0.5),
    record_interval=Option(2e-4, "recording interval of the trajectories [s]", low=1e-5),
)
def run_leg_stiffness(ctx: Context) -> list[Path]:
    """The k sweep of the paper's §3-1 (Figs 5–7)."""
    return _run_sweep(ctx, "k", K_VALUES, "leg-stiffness")


@register(
    "friction",
    "X, Y and phi against time for several friction coefficients mu, at 455.6 rad/s and at 3 V",
    figures="Figs 8-10",
    fixes={"mu": "sweeps mu over 0.05 ... 0.9"},
    phase_mismatch=True,
    variants=_variants("mu", MU_VALUES),
    estimate=_estimate(MU_VALUES),
    duration=Option(2.0, "simulated time of each run [s]", low=0.4, quick=0.5),
    record_interval=Option(2e-4, "recording interval of the trajectories [s]", low=1e-5),
)
def run_friction(ctx: Context) -> list[Path]:
    """The μ sweep of the paper's §3-1 (Figs 8–10)."""
    return _run_sweep(ctx, "mu", MU_VALUES, "friction")
