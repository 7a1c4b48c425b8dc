"""Studies over seeds: how the neural design was chosen (``neural-design``) and how it varies (``seed-study``)."""

from __future__ import annotations

import dataclasses

import numpy as np
import xarray as xr

from stickslip.control.design import default_design, make_controllers, with_gain_scale
from stickslip.control.metrics import loop_metrics
from stickslip.robot.params import RobotParams
from stickslip.studies.scenarios import SCENARIOS, run_once, scenario_settings

__all__ = ["GAIN_MULTIPLIERS", "LEARNING_RATES", "design_study", "seed_study"]

GAIN_MULTIPLIERS = (1.0, 2.0, 4.0, 8.0, 16.0, 32.0)
LEARNING_RATES = (0.0, 0.01, 0.1, 1.0, 10.0)


def design_study(
    params: RobotParams,
    *,
    multipliers: tuple[float, ...] = GAIN_MULTIPLIERS,
    etas: tuple[float, ...] = LEARNING_RATES,
    seeds: int = 5,
    t_end: float = 20.0,
) -> xr.Dataset:
    """IAE and steady-state error of the neural translation PID on ``translate`` over K_max and η.

    K_max = multiplier × the hand design (600 V/m, 300 V/(m s), 50 V s/m); η = 0 is the frozen random network
    (a fixed, randomly gain-scheduled PID): the ablation that shows what learning adds. The default design was
    chosen from this study (the lowest worst-case IAE over the seeds), then used unchanged in every scenario.
    """
    sc = SCENARIOS["translate"]
    pp = sc.plant(params)
    settings = scenario_settings(sc, pp, default_design().ts)
    iae = np.empty((len(multipliers), len(etas), seeds))
    sse = np.empty_like(iae)
    for i, m in enumerate(multipliers):
        for j, eta in enumerate(etas):
            for s in range(seeds):
                d = with_gain_scale(default_design(seed=s), m, eta)
                res = run_once(sc, pp, settings, d, make_controllers(d, "neural"), t_end)
                mt = loop_metrics(res)["translation"]
                iae[i, j, s] = mt["iae"]
                sse[i, j, s] = mt["steady_state_error"]
    dims = ("multiplier", "eta", "seed")
    return xr.Dataset(
        {
            "iae": (dims, iae, {"units": "m s", "long_name": "IAE of the translation loop"}),
            "steady_state_error": (dims, sse, {"units": "m", "long_name": "steady-state error"}),
        },
        coords={
            "multiplier": ("multiplier", np.asarray(multipliers), {"long_name": "K_max / hand design"}),
            "eta": ("eta", np.asarray(etas), {"long_name": "learning rate"}),
            "seed": ("seed", np.arange(seeds)),
        },
        attrs={"scenario": "translate", "t_end": t_end, "allocation": settings.allocation_name},
    )


def seed_study(
    params: RobotParams,
    *,
    seeds: int = 5,
    t_scale: float = 1.0,
    jacobian_sign: int = 1,
    allocation: str | None = None,
) -> xr.Dataset:
    """IAE, steady-state error and stall time of the neural controllers in every scenario, over ``seeds``
    initial weights.

    The fixed PID does not depend on a seed; the scenario runs report it. ``t_scale`` shortens the horizons;
    ``jacobian_sign`` (both loops) and ``allocation`` (every scenario; None: each scenario's) allow ablations.
    """
    names = list(SCENARIOS)
    iae = np.empty((len(names), seeds))
    sse = np.empty_like(iae)
    jpos = np.empty_like(iae)
    stall = np.empty_like(iae)
    for i, name in enumerate(names):
        sc = SCENARIOS[name]
        pp = sc.plant(params)
        settings = scenario_settings(sc, pp, default_design().ts, allocation=allocation)
        path = None if sc.path is None else sc.path({})
        for s in range(seeds):
            d = default_design(seed=s)
            d = dataclasses.replace(
                d,
                neural_t=dataclasses.replace(d.neural_t, jacobian_sign=jacobian_sign),
                neural_r=dataclasses.replace(d.neural_r, jacobian_sign=jacobian_sign),
            )
            res = run_once(sc, pp, settings, d, make_controllers(d, "neural"), sc.t_end * t_scale, path=path)
            m = loop_metrics(res)
            iae[i, s] = m[sc.main_loop]["iae"]
            sse[i, s] = m[sc.main_loop]["steady_state_error"]
            stall[i, s] = m["run"]["stall_time"]
            jpos[i, s] = np.mean(res["J_t" if sc.main_loop == "translation" else "J_r"] > 0.0)
    dims = ("scenario", "seed")
    return xr.Dataset(
        {
            "iae": (dims, iae, {"long_name": "IAE of the scenario's main loop (SI units)"}),
            "steady_state_error": (dims, sse, {"long_name": "steady-state error (SI units)"}),
            "jacobian_positive": (dims, jpos, {"long_name": "fraction of samples with J_m > 0"}),
            "stall_time": (dims, stall, {"units": "s", "long_name": "stall time"}),
        },
        coords={"scenario": names, "seed": np.arange(seeds)},
        attrs={"t_scale": t_scale, "jacobian_sign": jacobian_sign, "allocation": allocation or "each scenario's"},
    )
