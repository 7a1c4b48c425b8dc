"""Identifier diagnostics (spec control.md §2): the identifiers' Jacobians against the plant's true one.

At checkpoints of a closed-loop run, the plant and its measurement filter are taken in the state the loop left
them in, and the next controller sample is applied twice, with the loop's output ± δ; the change of the next
measured output over 2δ is the plant's true one-step Jacobian ∂ȳ(k+1)/∂u(k), by central finite differences on
the simulator. The identifier's J_m(k) of the same run is set beside it.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import xarray as xr

from .. import plots
from ..actuator import motor_speed_scalar
from ..loop import filter_output, filtered_advance, mix
from ..params import RobotParams
from ..plant import N_AUX, pack_params
from ..runs.atomic import write_netcdf
from . import Context, Option, register
from .control import SCENARIOS, default_design, make_controllers, run_once, scenario_settings

__all__ = ["jacobian_check"]


def _next_measurement(state, ring, filt, p, settings, v_e, v_d) -> tuple[float, float]:  # type: ignore[no-untyped-def]
    s, r, f = state.copy(), ring.copy(), filt.copy()
    w_e, w_d = motor_speed_scalar(v_e), motor_speed_scalar(v_d)
    filtered_advance(s, p, w_e, w_d, settings.steps_per_sample, settings.dt, np.zeros(N_AUX), r, f)
    return filter_output(r, f, 0), filter_output(r, f, 1)


def jacobian_check(
    params: RobotParams,
    scenario: str = "translate",
    *,
    n_checks: int = 20,
    delta: float = 0.05,
    seed: int = 0,
) -> xr.Dataset:
    """True one-step Jacobians (finite differences, ±``delta`` V) against the identifiers' J_m at ``n_checks``
    evenly spaced samples of the neural run of ``scenario`` (mixer allocation only)."""
    sc = SCENARIOS[scenario]
    if sc.allocation != "mixer":
        raise ValueError(f"jacobian_check needs a mixer scenario; {scenario} uses {sc.allocation}")
    pp = sc.plant(params)
    design = default_design(seed=seed)
    settings = scenario_settings(sc, pp, design.neural_t.ts, sc.deadzone)
    full = run_once(sc, pp, settings, design, make_controllers(design, "neural"), sc.t_end)
    ks = np.linspace(1, full.n - 1, n_checks).round().astype(int)
    p = pack_params(pp)
    lim, vmin = settings.v_limit, settings.deadzone_inverse
    out = {name: np.empty(ks.size) for name in ("J_fd_t", "J_fd_r")}
    for i, k in enumerate(ks):
        part = run_once(sc, pp, settings, design, make_controllers(design, "neural"), k * settings.ts)
        state, ring, filt = part.meta["final_state"], part.meta["filter_ring"], part.meta["filter_state"]
        u_t, u_r = float(full.u_t[k]), float(full.u_r[k])
        for loop, idx in (("t", 0), ("r", 1)):
            ys = []
            for sign in (1.0, -1.0):
                ut = u_t + sign * delta if loop == "t" else u_t
                ur = u_r + sign * delta if loop == "r" else u_r
                v_e, v_d = mix(ut, ur, lim, vmin)
                ys.append(_next_measurement(state, ring, filt, p, settings, v_e, v_d)[idx])
            out[f"J_fd_{loop}"][i] = (ys[0] - ys[1]) / (2.0 * delta)
    t = full.t[ks]
    return xr.Dataset(
        {
            "J_fd_t": (
                "t",
                out["J_fd_t"],
                {"units": "m/V", "long_name": "true dx(k+1)/du_t(k), finite differences"},
            ),
            "J_m_t": ("t", full.J_t[ks], {"units": "m/V", "long_name": "translation identifier's J_m"}),
            "J_fd_r": (
                "t",
                out["J_fd_r"],
                {"units": "rad/V", "long_name": "true dphi(k+1)/du_r(k), finite differences"},
            ),
            "J_m_r": ("t", full.J_r[ks], {"units": "rad/V", "long_name": "rotation identifier's J_m"}),
            "u_t": ("t", full.u_t[ks], {"units": "V", "long_name": "translation command at the checkpoint"}),
        },
        coords={"t": ("t", t, {"units": "s"})},
        attrs={"scenario": scenario, "delta": delta, "seed": seed},
    )


@register(
    "identifier-check",
    "identifier Jacobians J_m against the plant's true one-step Jacobian (finite differences) along a run",
    figures="(diagnostic)",
    scenario_index=Option(0, "0: translate, 1: track-ramp, 2: track-sine, 3: rotate-low-friction", 0, 3),
    checks=Option(20, "checkpoints along the run", low=2),
)
def run_identifier_check(ctx: Context) -> list[Path]:
    """Write the Jacobian check as NetCDF and a figure, and print how often the signs agree."""
    name = ("translate", "track-ramp", "track-sine", "rotate-low-friction")[int(ctx.options["scenario_index"])]
    n = 3 if ctx.quick else int(ctx.options["checks"])
    ds = jacobian_check(ctx.params, name, n_checks=n)
    for loop in ("t", "r"):
        fd, jm = ds[f"J_fd_{loop}"].values, ds[f"J_m_{loop}"].values
        moving = np.abs(fd) > 0
        agree = float(np.mean(np.sign(fd[moving]) == np.sign(jm[moving]))) if moving.any() else float("nan")
        print(
            f"    {name}, loop {loop}: sign of J_m agrees with the plant's in {agree:.0%} of {moving.sum()} checks"
        )
    nc = ctx.out / "identifier-check.nc"
    write_netcdf(ds, nc, params=ctx.params)
    return [nc, plots.save(plots.jacobian_check(ds), ctx.out / "identifier-check.png")]
