"""The fair benchmark's scores: its runs collected over (variant, condition, seed), and the summary tables.

Two references for every run's IAE: the robust PID's on the same robot (``iae_ratio_*``: the controllers
against one another), and the robot's own limit (``limit_ratio_*``: the controllers against the physics, the IAE
of the robot's limit response, :func:`stickslip.studies.protocol.limit_score`). Per robot a variant's limit ratio
is the mean over its seeds; a run that diverged has an infinite ratio, which counts in the median and in
``robots_over_2x`` and is left out of the mean and the worst (the divergences are counted on their own).
"""

from __future__ import annotations

from typing import Any

import numpy as np
import xarray as xr

from stickslip.control.design import DESIGNS
from stickslip.studies import protocol as bm

__all__ = ["FIXED", "LIMIT", "LIMIT_FIELDS", "MIN_TIME", "VARIANTS", "benchmark_tables", "collect", "limit_stats"]

MIN_TIME = "min-time"
"""The minimum-time controller on the identified map (:mod:`stickslip.control.min_time`)."""
VARIANTS = (*DESIGNS, "nominal_pid", "robust_pid", "oracle_pid", MIN_TIME)
"""Every controller of the benchmark: the named neural designs (:data:`~stickslip.control.design.DESIGNS`), the
three fixed-PID baselines and the min-time controller."""
FIXED = ("nominal_pid", "robust_pid")
"""The fixed PIDs tuned once (on the nominal robot, and on the training robots)."""
LIMIT = "limit"
"""The sweep part that scores no controller: each condition's limit IAE and the robot's top rates."""

LIMIT_FIELDS = ("forward", "backward", "yaw_ccw", "yaw_cw", "forward_straight", "backward_straight")
"""The :class:`~stickslip.robot.limits.RobotLimits` fields a limit case records (``top_<field>`` in the data)."""


def _stats(ratios: np.ndarray) -> tuple[float, float]:
    r = ratios[np.isfinite(ratios)]
    return (float(np.mean(r)), float(np.max(r))) if r.size else (float("nan"), float("nan"))


def limit_stats(per_robot: np.ndarray) -> dict[str, float | int]:
    """Median, mean and worst of the per-robot limit ratios, and how many exceed 2 (module doc for inf)."""
    r = np.asarray(per_robot, dtype=float)
    r = r[~np.isnan(r)]
    finite = r[np.isfinite(r)]
    return {
        "limit_ratio_median": float(np.median(r)) if r.size else float("nan"),
        "limit_ratio_mean": float(np.mean(finite)) if finite.size else float("nan"),
        "limit_ratio_worst": float(np.max(finite)) if finite.size else float("nan"),
        "robots_over_2x": int(np.sum(r > 2.0)),
    }


def benchmark_tables(ds: xr.Dataset) -> dict[str, Any]:
    """``summary`` (summary.json) and ``changes`` from the collected runs ``ds`` (:func:`collect`).

    Ratios per robot (and seed) to the robust PID's IAE on the same robot; mean and worst over the runs with a
    finite IAE; divergences counted over every run of the variant (population, nominal and changes, all seeds);
    nominal_ratio: the variant's IAE on the nominal robot (mean over seeds) over the nominal PID's. With the
    limit IAE in ``ds``, also each variant's ratios to the robot's limit (module doc) and ``limit_ratio_nominal``.
    """
    robots = [c for c in ds.condition.values if str(c).startswith("robot-")]
    pop = ds.iae.sel(condition=robots)
    robust = pop.sel(variant="robust_pid").isel(seed=0)
    nominal_pid = float(ds.iae.sel(variant="nominal_pid", condition="nominal").isel(seed=0))
    has_limit = "limit_iae" in ds
    summary: dict[str, Any] = {}
    changes: dict[str, Any] = {}
    for v in (*DESIGNS, "nominal_pid", "oracle_pid", MIN_TIME, "robust_pid"):
        seeds = slice(None) if v in DESIGNS else slice(0, 1)
        ratio = (pop.sel(variant=v) / robust).isel(seed=seeds).values
        mean, worst = _stats(ratio)
        div = ds.diverged.sel(variant=v).isel(seed=seeds).values
        nom = float(ds.iae.sel(variant=v, condition="nominal").isel(seed=seeds).mean())
        row: dict[str, Any] = {"iae_ratio_mean": mean, "iae_ratio_worst": worst,
                               "divergences": int(np.nansum(div)), "nominal_ratio": nom / nominal_pid}  # fmt: skip
        if has_limit:
            per_robot = (pop.sel(variant=v).isel(seed=seeds) / ds.limit_iae.sel(condition=robots)).mean("seed")
            row.update(limit_stats(per_robot.values))
            row["limit_ratio_nominal"] = nom / float(ds.limit_iae.sel(condition="nominal"))
        if v != "robust_pid":
            summary[v] = row
        elif has_limit:  # the reference of the IAE ratios: its own are 1 by definition
            summary[v] = {k: val for k, val in row.items() if k.startswith(("limit_", "robots_"))
                          or k in ("divergences", "nominal_ratio")}  # fmt: skip
        for c in bm.CHANGES.values():
            if c == "nominal":
                continue
            sel = ds.sel(variant=v, condition=c).isel(seed=seeds)
            after = float(sel.iae_after_change.mean())
            ref = float(ds.iae_after_change.sel(variant="nominal_pid", condition=c).isel(seed=0))
            changes.setdefault(c, {})[v] = {"iae": float(sel.iae.mean()), "iae_after_change": after,
                                            "after_change_ratio_to_nominal_pid": after / ref,
                                            "divergences": int(np.nansum(sel.diverged.values))}  # fmt: skip
            if has_limit:
                changes[c][v]["limit_ratio"] = float(sel.iae.mean()) / float(ds.limit_iae.sel(condition=c))
    n_oracle = int(np.isfinite(pop.sel(variant="oracle_pid").isel(seed=0).values).sum())
    return {"summary": summary, "changes": changes, "oracle_robots": n_oracle}


def collect(parts: dict[str, xr.Dataset], n_seeds: int, conditions: list[int]) -> xr.Dataset:
    """One dataset over (variant, condition, seed) from the sweeps (fixed PIDs and the oracle do not depend on
    the seed: their one run is repeated along ``seed``; NaN where a variant was not run); with a ``limit`` part,
    each condition's ``limit_iae`` and the robot's top rates over ``condition``."""
    names = [bm.condition_name(c) for c in conditions]
    shape = (len(VARIANTS), len(conditions), n_seeds)
    metrics = ("iae", "iae_after_change", "max_error", "diverged")
    data = {m: np.full(shape, np.nan) for m in metrics}
    for key, ds in parts.items():
        if key == LIMIT:
            continue
        for vi, v in enumerate(VARIANTS):
            if key == "oracle":
                if v != "oracle_pid":
                    continue
                sub = ds
            else:
                if v not in [str(x) for x in ds.variant.values]:
                    continue
                sub = ds.sel(variant=v)
            for ci, c in enumerate(conditions):
                if str(c) not in [str(x) for x in sub.condition.values]:
                    continue
                row = sub.sel(condition=next(x for x in sub.condition.values if str(x) == str(c)))
                for m in metrics:
                    vals = np.atleast_1d(row[m].values).astype(float) if m in row else np.array([np.nan])
                    data[m][vi, ci, :] = vals if vals.size == n_seeds else vals[0]
    out = xr.Dataset(
        {
            "iae": (("variant", "condition", "seed"), data["iae"], {"units": "m s", "long_name": "IAE of x"}),
            "iae_after_change": (
                ("variant", "condition", "seed"),
                data["iae_after_change"],
                {"units": "m s", "long_name": "IAE of x from the change on"},
            ),
            "max_error": (("variant", "condition", "seed"), data["max_error"], {"units": "m"}),
            "diverged": (
                ("variant", "condition", "seed"),
                data["diverged"],
                {"long_name": f"NaN/inf, or |e| > {bm.DIVERGENCE_ERROR:g} m"},
            ),
        },
        coords={"variant": list(VARIANTS), "condition": names, "seed": list(range(n_seeds))},
    )
    if LIMIT in parts:
        lim = parts[LIMIT]
        by = {str(x): x for x in lim.condition.values}
        units = {"forward": "m/s", "backward": "m/s", "yaw_ccw": "rad/s", "yaw_cw": "rad/s",
                 "forward_straight": "m/s", "backward_straight": "m/s"}  # fmt: skip
        cols = {"iae": "limit_iae", **{f: f"top_{f}" for f in LIMIT_FIELDS}}
        for src, dst in cols.items():
            limits = [float(np.ravel(lim[src].sel(condition=by[str(c)]).values)[0]) if str(c) in by and src in lim
                      else np.nan
                      for c in conditions]  # fmt: skip
            attrs = (
                {"units": "m s", "long_name": "limit IAE: the robot's limit response to the held-out task"}
                if src == "iae"
                else {"units": units[src], "long_name": f"top {src} rate over the phase map"}
            )
            out[dst] = ("condition", np.asarray(limits, dtype=float), attrs)
    return out
