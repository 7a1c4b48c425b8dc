"""Safe adaptation, by ablation (issue 9, item 4): each safety option of the neural PID alone, all together,
and none, on the nominal robot and off it.

Variants (:data:`ABLATION`): ``none`` is the README default design; each of ``normalised``, ``leakage``,
``dead_band``, ``gain_rate``, ``gain_bounds`` adds that one setting of
:func:`~stickslip.control.design.safe_design` to it; ``all`` is the ``safe`` design. Conditions
(:data:`CONDITIONS`): the two design scenarios on the nominal robot (translate, track-staircase) and two the
design never saw: the μ step of robust-friction, and translate on a μ = 0.1 surface through the plain mixer,
where issue 9 saw the default design's learning oscillate.

Scored per run (both loops): the main loop's IAE [m s or rad s], the largest one-sample gain change as a fraction
of K_max (the largest over both loops), the fraction of samples with every network output |o2| < 0.95 (the
smaller over both loops), and whether the run diverged.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, replace

import numpy as np
import xarray as xr

from stickslip.common.validation import ParameterError
from stickslip.control.design import SAFE_T, TS, make_controllers, safe_design
from stickslip.control.metrics import loop_metrics
from stickslip.control.siso import LoopDivergedError
from stickslip.robot.params import RobotParams
from stickslip.studies.scenarios import SCENARIOS, run_once, scenario_settings

__all__ = ["ABLATION", "CONDITIONS", "Condition", "ablation", "ablation_table"]

ABLATION: dict[str, tuple[str, ...] | None] = {
    "none": (),
    "normalised": ("normalised",),
    "leakage": ("leakage",),
    "dead_band": ("dead_band",),
    "gain_rate": ("gain_rate",),
    "gain_bounds": ("kp_min",),
    "all": None,
}
"""Variant → the :data:`~stickslip.control.design.SAFE_T` settings it adds to the default design (None: all)."""


@dataclass(frozen=True)
class Condition:
    """A scenario on a robot: ``scenario`` name, RobotParams overrides, allocation (None: the scenario's), the
    mixer's dead-zone inverse [V] (None: the scenario's)."""

    scenario: str
    overrides: tuple[tuple[str, float], ...] = ()
    allocation: str | None = None
    deadzone: float | None = None
    note: str = ""


CONDITIONS: dict[str, Condition] = {
    "translate": Condition("translate", note="design scenario, nominal robot"),
    "track-staircase": Condition("track-staircase", note="design scenario, nominal robot"),
    "robust-friction": Condition("robust-friction", note="mu 0.36 -> 0.25 at half-time (not designed on)"),
    "translate-mu0.1-mixer": Condition(
        "translate",
        (("mu", 0.1),),
        "mixer",
        0.0,
        note="mu = 0.1 through the plain mixer, no dead-zone inverse (not designed on)",
    ),
}
"""The conditions of the ablation."""


def _score(variant: str, cond: Condition, params: RobotParams, seed: int) -> dict[str, float]:
    sc = SCENARIOS[cond.scenario]
    robot = sc.plant(replace(params, **dict(cond.overrides)))
    design = safe_design(seed=seed, ts=TS, only=ABLATION[variant])  # only=(): the default design
    settings = scenario_settings(sc, robot, design.ts, allocation=cond.allocation, deadzone=cond.deadzone)
    try:
        res = run_once(sc, robot, settings, design, make_controllers(design, "neural"), sc.t_end)
        diverged = 0.0
    except LoopDivergedError as err:
        res = err.partial  # type: ignore[assignment]
        diverged = 1.0
    if res.n < 2:
        return {"iae": math.inf, "gain_jump": math.nan, "free_fraction": math.nan, "diverged": 1.0}
    m = loop_metrics(res)
    return {
        "iae": m[sc.main_loop]["iae"] if not diverged else math.inf,
        "gain_jump": max(m["translation"]["gain_jump_max"], m["rotation"]["gain_jump_max"]),
        "free_fraction": min(m["translation"]["output_free_fraction"], m["rotation"]["output_free_fraction"]),
        "diverged": diverged,
    }


def ablation(
    params: RobotParams,
    variants: tuple[str, ...] = tuple(ABLATION),
    conditions: tuple[str, ...] = tuple(CONDITIONS),
    seeds: int = 3,
    progress: Callable[[str], None] | None = None,
) -> xr.Dataset:
    """Every variant on every condition for ``seeds`` seeds of the initial weights (module docstring)."""
    for name, allowed, given in (("variant", ABLATION, variants), ("condition", CONDITIONS, conditions)):
        bad = [g for g in given if g not in allowed]
        if bad:
            raise ParameterError(f"safe-adaptation {name} {bad[0]!r}; allowed: {', '.join(allowed)}")
    shape = (len(variants), len(conditions), seeds)
    data = {k: np.full(shape, np.nan) for k in ("iae", "gain_jump", "free_fraction", "diverged")}
    for ci, c in enumerate(conditions):
        for vi, v in enumerate(variants):
            if progress is not None:
                progress(f"{c}: {v}")
            for s in range(seeds):
                for k, val in _score(v, CONDITIONS[c], params, s).items():
                    data[k][vi, ci, s] = val
    dims = ("variant", "condition", "seed")
    return xr.Dataset(
        {
            "iae": (dims, data["iae"], {"units": "m s (rad s for a rotation scenario)",
                                        "long_name": "IAE of the main loop (inf: diverged)"}),
            "gain_jump": (dims, data["gain_jump"], {"units": "1", "long_name":
                          "largest one-sample gain change / K_max, both loops"}),
            "free_fraction": (dims, data["free_fraction"], {"units": "1", "long_name":
                              "fraction of samples with every |o2| < 0.95 (smaller of both loops)"}),
            "diverged": (dims, data["diverged"], {"units": "1"}),
        },
        coords={"variant": list(variants), "condition": list(conditions), "seed": np.arange(seeds)},
        attrs={"safe_settings_translation": str(SAFE_T),
               "conditions": "; ".join(f"{k}: {CONDITIONS[k].note}" for k in conditions)},
    )  # fmt: skip


def ablation_table(ds: xr.Dataset) -> dict[str, dict[str, dict[str, float]]]:
    """``{condition: {variant: {iae_mean, iae_worst, iae_ratio_to_none, gain_jump_max, free_fraction_min,
    divergences}}}`` (IAE mean and worst over seeds; the ratio of means to the ``none`` variant's)."""
    out: dict[str, dict[str, dict[str, float]]] = {}
    for c in ds.condition.values:
        base = float(ds.iae.sel(condition=c, variant="none").mean()) if "none" in ds.variant else math.nan
        rows = {}
        for v in ds.variant.values:
            sel = ds.sel(condition=c, variant=v)
            iae = sel.iae.values
            mean = float(np.mean(iae))
            rows[str(v)] = {
                "iae_mean": mean,
                "iae_worst": float(np.max(iae)),
                "iae_ratio_to_none": mean / base if base > 0 and math.isfinite(base) else math.nan,
                "gain_jump_max": float(np.nanmax(sel.gain_jump.values)),
                "free_fraction_min": float(np.nanmin(sel.free_fraction.values)),
                "divergences": int(np.nansum(sel.diverged.values)),
            }
        out[str(c)] = rows
    return out
