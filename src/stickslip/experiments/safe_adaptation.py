"""The safe-adaptation ablation (issue 9, item 4): ``stickslip run safe-adaptation --out DIR``.

Runs :func:`stickslip.studies.ablation.ablation` and writes ``safe-adaptation.nc`` (every run's scores),
``safe-adaptation.json`` (the table, :func:`~stickslip.studies.ablation.ablation_table`, with the issue's safety
targets judged per variant) and ``safe-adaptation.png``.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import xarray as xr

from stickslip.common.atomic import write_json, write_netcdf
from stickslip.plots import figures as plots
from stickslip.robot.plant import PLANT_DT
from stickslip.runs.experiment import Context, Estimate, Option, register
from stickslip.studies.ablation import ABLATION, CONDITIONS, ablation, ablation_table

__all__ = ["run_safe_adaptation"]

JUMP_TARGET = 0.05
"""Issue 9: no gain jump above 5 % of K_max in one sample."""
FREE_TARGET = 0.90
"""Issue 9: the output layer |o| < 0.95 in at least 90 % of the samples."""


def _figure(ds: xr.Dataset) -> Any:
    from matplotlib.figure import Figure

    fig = Figure(figsize=(10, 7.5))
    axes = fig.subplots(3, 1, sharex=True)
    variants = [str(v) for v in ds.variant.values]
    conds = [str(c) for c in ds.condition.values]
    width = 0.8 / len(conds)
    x = np.arange(len(variants))
    base = ds.iae.sel(variant="none").mean("seed") if "none" in variants else None
    for ci, c in enumerate(conds):
        off = x + (ci - (len(conds) - 1) / 2) * width
        iae = ds.iae.sel(condition=c).mean("seed")
        ratio = iae / base.sel(condition=c) if base is not None else iae
        axes[0].bar(off, np.where(np.isfinite(ratio), ratio, np.nan), width, label=c)
        axes[1].bar(off, ds.gain_jump.sel(condition=c).max("seed") * 100, width)
        axes[2].bar(off, ds.free_fraction.sel(condition=c).min("seed") * 100, width)
    axes[0].axhline(1.0, color="k", lw=0.8)
    axes[0].set_ylabel("IAE / none's (mean of seeds)")
    axes[0].legend(fontsize=8, ncol=2)
    axes[1].axhline(JUMP_TARGET * 100, color="r", lw=0.8, ls="--")
    axes[1].set_ylabel("largest gain jump\n[% of K_max]")
    axes[2].axhline(FREE_TARGET * 100, color="r", lw=0.8, ls="--")
    axes[2].set_ylabel("samples with |o| < 0.95\n[%], worst seed")
    axes[2].set_xticks(x, variants)
    for ax in axes:
        ax.grid(True, axis="y", alpha=0.3)
    fig.suptitle("safe adaptation: each option alone, all (the 'safe' design) and none (the default design)")
    fig.tight_layout()
    return fig


def _estimate(params: Any, options: dict, quick: bool) -> Estimate:
    n = len(ABLATION) * int(options["seeds"])
    return Estimate(n * 4 * 20.0 / PLANT_DT, 64e6)  # ~20 s of plant time per condition, four conditions


@register(
    "safe-adaptation",
    "safe-adaptation options of the neural PID by ablation: each alone, all, none; on and off the nominal robot",
    figures="(ablation)",
    quick_in_options=True,
    estimate=_estimate,
    fixes={"mu": "runs its own conditions (nominal robot, mu step, mu = 0.1)"},
    seeds=Option(3, "seeds of the initial weights", low=1, high=100, quick=1),
)
def run_safe_adaptation(ctx: Context) -> list[Path]:
    """Run the ablation, write NetCDF, JSON and the figure, and print the table."""
    seeds = int(ctx.options["seeds"])
    ds = ablation(ctx.params, seeds=seeds, progress=lambda s: print(f"    {s} ...", flush=True))
    table = ablation_table(ds)
    verdicts: dict[str, dict[str, bool]] = {}
    for v in ds.variant.values:
        jump = max(table[c][str(v)]["gain_jump_max"] for c in table)
        free = min(table[c][str(v)]["free_fraction_min"] for c in table)
        verdicts[str(v)] = {"gain jump <= 5 % of K_max": bool(jump <= JUMP_TARGET * (1 + 1e-9)),
                            "|o| < 0.95 in >= 90 % of samples": bool(free >= FREE_TARGET)}  # fmt: skip
    print("    condition               variant       IAE mean (worst)        / none   jump   |o|<0.95   div")
    for c, rows in table.items():
        for v, r in rows.items():
            print(f"    {c:<23} {v:<12} {r['iae_mean']:.4g} ({r['iae_worst']:.4g})".ljust(58)
                  + f"{r['iae_ratio_to_none']:6.3f} {r['gain_jump_max']:6.3f}   {r['free_fraction_min']:6.3f}"
                  f"   {r['divergences']}")  # fmt: skip
    for v, checks in verdicts.items():
        print(f"    {v:<12} " + "; ".join(f"{'met' if ok else 'MISSED'}: {name}" for name, ok in checks.items()))
    record = {"table": table, "targets": verdicts, "conditions": {k: CONDITIONS[k].note for k in CONDITIONS},
              "seeds": seeds}  # fmt: skip
    return [
        write_netcdf(ds, ctx.out / "safe-adaptation.nc", params=ctx.params),
        write_json(ctx.out / "safe-adaptation.json", record),
        plots.save(_figure(ds), ctx.out / "safe-adaptation.png"),
    ]
