"""Identifier diagnostics (spec control.md §2): the identifiers' Jacobians against the plant's true one.

At checkpoints of a closed-loop run, a copy of the whole loop (plant, filter, encoder, allocation,
controllers, identifiers) is taken in the state the run left it in, and the next controller sample is applied
with the loop's output perturbed by ±δ; the change of the next measured output is the plant's true one-step
Jacobian ∂ȳ(k+1)/∂u(k), by finite differences on the simulator, through the same allocation the loop uses.
Central differences, except where u ± δ would cross a jump of the allocation (u = 0, where the motors stop or
the mixer's dead-zone inverse jumps, and the saturation ±u_limit): there the step is one-sided, away from the
jump. The identifier's J_m(k) of the same run is set beside it.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import xarray as xr

from stickslip.common.atomic import write_netcdf
from stickslip.common.validation import ParameterError
from stickslip.control.design import TS, default_design, make_controllers
from stickslip.plots import figures as plots
from stickslip.robot.params import RobotParams
from stickslip.robot.plant import PLANT_DT
from stickslip.runs.experiment import Context, Estimate, Option, register
from stickslip.studies.premise import premise_study
from stickslip.studies.scenarios import SCENARIOS, scenario_settings, start_loop
from stickslip.studies.scenarios import SCENARIOS as _SC

__all__ = ["CHECK_SCENARIOS", "jacobian_check", "steps_for"]

CHECK_SCENARIOS = ("translate", "track-ramp", "track-sine", "rotate-low-friction")


def steps_for(u: float, delta: float, limit: float) -> tuple[float, float]:
    """The two perturbations (high, low) of a finite difference at ``u``: ±δ, or one-sided near a jump."""
    if 0.0 <= u < delta or u < -limit + delta:
        return delta, 0.0
    if -delta < u < 0.0 or u > limit - delta:
        return 0.0, -delta
    return delta, -delta


def jacobian_check(
    params: RobotParams,
    scenario: str = "translate",
    *,
    n_checks: int = 20,
    delta: float = 0.05,
    seed: int = 0,
    allocation: str | None = None,
) -> xr.Dataset:
    """True one-step Jacobians (finite differences, steps ``delta`` V) against the identifiers' J_m at
    ``n_checks`` evenly spaced samples of the neural run of ``scenario``."""
    if scenario not in SCENARIOS or SCENARIOS[scenario].path is not None:
        raise ParameterError(f"jacobian_check scenario = {scenario!r}; allowed: {', '.join(CHECK_SCENARIOS)}")
    sc = SCENARIOS[scenario]
    pp = sc.plant(params)
    design = default_design(seed=seed)
    settings = scenario_settings(sc, pp, design.ts, allocation=allocation)
    run = start_loop(sc, pp, settings, design, make_controllers(design, "neural"), sc.t_end)
    ks = np.linspace(1, run.n - 2, n_checks).round().astype(int)
    lim = 3.0
    out = {name: np.empty(ks.size) for name in ("J_fd_t", "J_fd_r", "u_t", "u_r", "J_m_t", "J_m_r", "t")}
    for i, k in enumerate(ks):
        run.run(k)
        nominal = run.copy()
        nominal.run(k + 1)  # the unperturbed sample k: its u and J_m
        log = nominal.result()
        u = {"t": float(log.u_t[k]), "r": float(log.u_r[k])}
        for loop, idx in (("t", 0), ("r", 1)):
            hi_lo = steps_for(u[loop], delta, lim)
            ys = []
            for step in hi_lo:
                trial = run.copy()
                trial.blocks["ref"][2 if loop == "t" else 3][k] = step
                trial.run(k + 1)
                ys.append(trial.measured()[idx])
            out[f"J_fd_{loop}"][i] = (ys[0] - ys[1]) / (hi_lo[0] - hi_lo[1])
        out["u_t"][i], out["u_r"][i] = u["t"], u["r"]
        out["J_m_t"][i], out["J_m_r"][i], out["t"][i] = log.J_t[k], log.J_r[k], log.t[k]
    return xr.Dataset(
        {
            "J_fd_t": ("t", out["J_fd_t"],
                       {"units": "m/V", "long_name": "true dx(k+1)/du_t(k), finite differences"}),
            "J_m_t": ("t", out["J_m_t"], {"units": "m/V", "long_name": "translation identifier's J_m"}),
            "J_fd_r": ("t", out["J_fd_r"],
                       {"units": "rad/V", "long_name": "true dphi(k+1)/du_r(k), finite differences"}),
            "J_m_r": ("t", out["J_m_r"], {"units": "rad/V", "long_name": "rotation identifier's J_m"}),
            "u_t": ("t", out["u_t"], {"units": "V", "long_name": "translation command at the checkpoint"}),
            "u_r": ("t", out["u_r"], {"units": "V", "long_name": "rotation command at the checkpoint"}),
        },
        coords={"t": ("t", out["t"], {"units": "s"})},
        attrs={"scenario": scenario, "delta": delta, "seed": seed, "allocation": settings.allocation_name},
    )  # fmt: skip


def _check_estimate(params: RobotParams, options: dict, quick: bool) -> Estimate:
    t_end = _SC[CHECK_SCENARIOS[int(options["scenario_index"])]].t_end
    return Estimate((3 * int(options["checks"]) + 1) * t_end / PLANT_DT / 10, 4 * 8 * 40 * t_end / TS)


def _check_fixes(options: dict) -> dict[str, str]:
    if CHECK_SCENARIOS[int(options["scenario_index"])] == "rotate-low-friction":
        return {"mu": "replays rotate-low-friction, which runs on a mu = 0.1 surface"}
    return {}


@register(
    "identifier-check",
    "identifier Jacobians J_m against the plant's true one-step Jacobian (finite differences) along a run",
    figures="(diagnostic)",
    quick_in_options=True,
    fixes=_check_fixes,
    estimate=_check_estimate,
    scenario_index=Option(0, "0: translate, 1: track-ramp, 2: track-sine, 3: rotate-low-friction", 0, 3),
    checks=Option(20, "checkpoints along the run", low=2, high=10_000, quick=3),
    allocation=Option("phase", "allocation of the replayed run", choices=("phase", "mixer", "primitives")),
    premise=Option(
        1,
        "1: also check the premise of eq 16, the plant's one-sample sign over V 2.1-2.95 V and mu "
        "0.15-0.45 at 10 ms and at whole motor revolutions (0: skip)",
        low=0,
        high=1,
    ),
    premise_phases=Option(6, "motor phases per (V, mu) cell of the premise check", low=1, high=360, quick=2),
)
def run_identifier_check(ctx: Context) -> list[Path]:
    """Write the Jacobian check as NetCDF and a figure, and print how often the signs agree; then the premise."""
    name = CHECK_SCENARIOS[int(ctx.options["scenario_index"])]
    n = int(ctx.options["checks"])
    ds = jacobian_check(ctx.params, name, n_checks=n, allocation=str(ctx.options["allocation"]))
    for loop in ("t", "r"):
        fd, jm = ds[f"J_fd_{loop}"].values, ds[f"J_m_{loop}"].values
        moving = np.abs(fd) > 0
        if not moving.any():
            print(f"    {name}, loop {loop}: no checkpoint of the closed-loop run moved the output (saturated or "
                  f"at rest there): no one-step sign to compare")  # fmt: skip
            continue
        agree = float(np.mean(np.sign(fd[moving]) == np.sign(jm[moving])))
        positive = float(np.mean(fd[moving] > 0))
        print(f"    {name}, loop {loop} (closed loop, {TS * 1e3:g} ms samples): the one-step J > 0 in "
              f"{positive:.0%} of {moving.sum()} checkpoints; sign of J_m agrees in {agree:.0%}")  # fmt: skip
    nc = write_netcdf(ds, ctx.out / "identifier-check.nc", params=ctx.params)
    paths = [nc, plots.save(plots.jacobian_check(ds), ctx.out / "identifier-check.png")]
    if int(ctx.options["premise"]):
        paths += _premise(ctx)
    return paths


PREMISE_TARGET = 0.95
"""Issue 9: the plant's sign consistent in at least 95 % of the checks."""


def _premise(ctx: Context) -> list[Path]:
    ds = premise_study(ctx.params, phases=int(ctx.options["premise_phases"]))
    v, mu = ds.voltage.values, ds.mu.values
    print(f"    premise of eq 16 (mixer, V {v.min():g}-{v.max():g} V x mu {mu.min():g}-{mu.max():g}): one-sample "
          "gain with the steady sign in")  # fmt: skip
    for name in ds.sampling.values:
        frac = float(ds.consistent_fraction.sel(sampling=name))
        verdict = "met" if frac >= PREMISE_TARGET else "not met"
        print(f"      {name:<14} (T = {float(ds.period.sel(sampling=name)) * 1e3:5.1f} ms): {frac:6.1%} of checks "
              f"({verdict}: >= {PREMISE_TARGET:.0%})")  # fmt: skip
    return [write_netcdf(ds, ctx.out / "premise.nc", params=ctx.params),
            plots.save(_premise_figure(ds), ctx.out / "premise.png")]  # fmt: skip


def _premise_figure(ds: xr.Dataset) -> Any:
    from matplotlib.figure import Figure

    names = [str(n) for n in ds.sampling.values]
    fig = Figure(figsize=(3.2 * len(names) + 1, 3.6))
    axes = fig.subplots(1, len(names), sharey=True)
    for ax, name in zip(np.atleast_1d(axes), names, strict=True):
        frac = ds.consistent.sel(sampling=name).mean("phase") * 100
        im = ax.pcolormesh(ds.voltage.values, ds.mu.values, frac.values, vmin=0, vmax=100, cmap="RdYlGn",
                           shading="nearest")  # fmt: skip
        ax.set_title(f"{name}: {float(ds.consistent_fraction.sel(sampling=name)):.0%}", fontsize=9)
        ax.set_xlabel("V [V]")
    np.atleast_1d(axes)[0].set_ylabel("mu [-]")
    fig.colorbar(im, ax=axes, label="checks with the steady sign [%]")
    fig.suptitle("premise of eq 16: sign of the one-sample gain dx(k+1)/du(k) over motor phases", fontsize=10)
    return fig
