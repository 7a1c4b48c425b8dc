"""Motion map: steady forward speed and yaw rate over the (V_e, V_d) square of the real motors (±3 V).

Not a figure of the paper, but the picture that tells a user what the robot can and cannot do: where it
translates, where it turns, and where it does not move at all (the stick region below ≈ 1.45 V).
"""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path
from typing import Any

import numba
import numpy as np
import xarray as xr
from numba import njit, prange

from .. import plots, progress
from ..actuator import motor_speed
from ..params import RobotParams
from ..plant import N_AUX, N_STATE, pack_params, step
from ..runs.atomic import write_netcdf
from ..simulation import check_stable
from . import PLANT_DT, Context, Estimate, Option, register

__all__ = ["motion_map"]


def measuring_windows(omegas: np.ndarray, t_measure: float, t_max: float) -> np.ndarray:
    """Averaging window [s] per case: ``t_measure``, or whole beat periods (≥ 2), capped at ``t_max``."""
    a = np.abs(omegas)
    dw = np.abs(a[:, 0] - a[:, 1])
    beating = (dw > 1e-9) & (a.min(axis=1) > 0.0)
    t_beat = np.where(beating, 2.0 * np.pi / np.where(beating, dw, 1.0), 0.0)
    m = np.maximum(2, np.ceil(t_measure / np.where(beating, t_beat, 1.0)))
    return np.where(beating, np.minimum(m * t_beat, max(t_max, t_measure)), t_measure)


CHUNK_STEPS = 4_000_000
"""Plant steps (summed over the cases) per call of the compiled batch, so that Ctrl-C acts between calls."""


@njit(cache=True, parallel=True)
def _rates_span(p, omegas, n_settle, n_measure, k0, k1, dt, states, acc):  # type: ignore[no-untyped-def]
    """Advance every case from step ``k0`` to ``k1`` (of its n_settle + n_measure[i]), in parallel over cases.

    ``states`` (n, N_STATE) and ``acc`` (n, 4: Hann weight sum, forward, lateral, yaw accumulators) carry each
    case between calls; the arithmetic per case is the same sequence as one uninterrupted loop.
    """
    for i in prange(omegas.shape[0]):
        s = states[i]
        aux = np.zeros(N_AUX)
        w_e = omegas[i, 0]
        w_d = omegas[i, 1]
        nm = n_measure[i]
        end = min(k1, n_settle + nm)
        for k in range(k0, end):
            step(s, p, w_e, w_d, dt, aux)
            if k >= n_settle:
                n = k - n_settle
                w = 1.0 - math.cos(2.0 * math.pi * (n + 0.5) / nm)
                c = s[14]
                sn = s[15]
                acc[i, 1] += w * (s[3] * c + s[4] * sn)
                acc[i, 2] += w * (-s[3] * sn + s[4] * c)
                acc[i, 3] += w * s[5]
                acc[i, 0] += w


def batch_rates(
    params: RobotParams,
    omegas: np.ndarray,
    phases: tuple[float, float],
    t_settle: float,
    windows: np.ndarray,
    dt: float = PLANT_DT,
    chunk_steps: int = CHUNK_STEPS,
) -> np.ndarray:
    """Steady body-frame rates (n, 3) [m/s, m/s, rad/s] for constant motor speeds ``omegas`` (n, 2) [rad/s].

    Each case starts at rest with motor angles ``phases``, settles for ``t_settle`` [s] and is averaged with a
    Hann window over ``windows[i]`` [s]. The compiled batch runs in slices of about ``chunk_steps`` steps in
    all, so a long map can be interrupted; the numbers equal those of one uninterrupted loop.
    """
    check_stable(params, dt)
    n_cases = omegas.shape[0]
    n_settle = int(round(t_settle / dt))
    n_measure = np.round(np.asarray(windows, dtype=np.float64) / dt).astype(np.int64)
    states = np.zeros((n_cases, N_STATE))
    states[:, 6], states[:, 7], states[:, 14] = phases[0], phases[1], 1.0
    acc = np.zeros((n_cases, 4))
    total = n_settle + int(n_measure.max(initial=0))
    span = max(1000, chunk_steps // max(n_cases, 1))
    p = pack_params(params)
    om = np.ascontiguousarray(omegas, dtype=np.float64)
    for k0 in range(0, total, span):
        k1 = min(k0 + span, total)
        _rates_span(p, om, n_settle, n_measure, k0, k1, dt, states, acc)
        active = np.minimum(n_settle + n_measure, k1) - np.minimum(n_settle + n_measure, k0)
        progress.advance(float(active.sum()))
    with np.errstate(invalid="ignore", divide="ignore"):
        return acc[:, 1:] / acc[:, :1]


def map_steps(n: int, t_settle: float, t_measure: float, t_max: float, v_max: float = 3.0) -> float:
    """Plant steps of an ``n`` × ``n`` motion map (summed over cases)."""
    v = np.linspace(-v_max, v_max, n)
    ve, vd = np.meshgrid(v, v, indexing="ij")
    omegas = motor_speed(np.column_stack([ve.ravel(), vd.ravel()]))
    return float(np.sum(t_settle + measuring_windows(omegas, t_measure, t_max)) / PLANT_DT)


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
    ``prange``), in slices that Ctrl-C can interrupt (:func:`batch_rates`).
    """
    v = np.linspace(-v_max, v_max, n)
    ve, vd = np.meshgrid(v, v, indexing="ij")
    volts = np.column_stack([ve.ravel(), vd.ravel()])
    omegas = np.ascontiguousarray(motor_speed(volts))
    windows = measuring_windows(omegas, t_measure, t_max)
    out = batch_rates(params, omegas, (float(phases[0]), float(phases[1])), t_settle, windows, dt)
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
    grid=Option(31, "grid points per axis", low=2, quick=7),
    t_measure=Option(1.0, "shortest averaging window of each case [s]", low=0.05, quick=0.2),
    t_max=Option(
        20.0, "longest averaging window (slow beats of near-equal motor speeds) [s]", low=0.05, quick=1.0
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
