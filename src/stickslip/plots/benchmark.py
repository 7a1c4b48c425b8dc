"""The fair benchmark's figure: every controller's IAE over the robot's own limit, per test robot."""

from __future__ import annotations

import numpy as np
import xarray as xr
from matplotlib import colormaps
from matplotlib.figure import Figure
from matplotlib.ticker import FuncFormatter, NullFormatter

__all__ = ["benchmark_figure"]

_HIGHLIGHT = ("neural", "robust_pid", "oracle_pid")


def benchmark_figure(ds: xr.Dataset) -> Figure:
    """Two panels from a collected benchmark (:func:`stickslip.studies.scores.collect` with ``limit_iae``):
    left, each variant's per-robot IAE / limit IAE (mean over seeds) as a strip with its median; right, the
    same ratio against the robot's top speed for the default design and the two fitted PIDs. Diverged robots
    are drawn as ✕ at the top edge. Ratio 1 is the robot's limit."""
    robots = [c for c in ds.condition.values if str(c).startswith("robot-")]
    ratio = (ds.iae.sel(condition=robots) / ds.limit_iae.sel(condition=robots)).mean("seed")
    top = np.maximum(ds.top_forward.sel(condition=robots).values, ds.top_backward.sel(condition=robots).values)
    variants = [str(v) for v in ds.variant.values if np.isfinite(ratio.sel(variant=v).values).any()
                or np.isinf(ratio.sel(variant=v).values).any()]  # fmt: skip
    finite = ratio.values[np.isfinite(ratio.values)]
    ceiling = float(max(4.0, np.nanmax(finite) * 1.3)) if finite.size else 4.0
    fig = Figure(figsize=(11.0, 4.6), layout="constrained")
    left, right = fig.subplots(1, 2, width_ratios=(1.5, 1.0))
    # 20 distinct colours. matplotlib's stubs: the registry gives a Colormap (tab20 is a ListedColormap, whose
    # colors are a tuple of RGB tuples, typed there as any array-like)
    colours = colormaps["tab20"].colors[::2] + colormaps["tab20"].colors[1::2]  # type: ignore[attr-defined]
    rng = np.random.default_rng(0)  # jitter only
    for i, v in enumerate(variants):
        y = ratio.sel(variant=v).values
        ok = np.isfinite(y)
        x = i + rng.uniform(-0.18, 0.18, y.size)
        left.scatter(x[ok], y[ok], s=9, alpha=0.6, color=colours[i % 20])
        if (~ok & ~np.isnan(y)).any():
            left.scatter(x[~ok & ~np.isnan(y)], np.full(int((~ok & ~np.isnan(y)).sum()), ceiling), marker="x",
                         color="k", s=20)  # fmt: skip
        med = float(np.median(y[~np.isnan(y)])) if (~np.isnan(y)).any() else np.nan
        left.plot([i - 0.3, i + 0.3], [med, med], color="k", lw=1.6)
    left.set_xticks(range(len(variants)), variants, rotation=35, ha="right", fontsize=8)
    for ax in (left, right):
        ax.axhline(1.0, color="0.3", lw=0.8)
        ax.axhline(2.0, color="0.3", lw=0.8, ls=":")
        ax.set_yscale("log")
        ax.set_ylim(0.9, ceiling * 1.1)
        ax.set_yticks([v for v in (1, 1.3, 2, 3, 5, 10, 20, 50, 100) if v <= ceiling * 1.1])
        ax.yaxis.set_major_formatter(FuncFormatter(lambda y, _: f"{y:g}"))
        ax.yaxis.set_minor_formatter(NullFormatter())
        ax.grid(True, which="both", alpha=0.3)
    left.set_ylabel("IAE / limit IAE per robot [-] (mean over seeds)")
    left.set_title("every controller against the robot's limit (bar: median; ✕ diverged)", fontsize=10)
    for v in _HIGHLIGHT:
        if v not in variants:
            continue
        y = ratio.sel(variant=v).values
        ok = np.isfinite(y)
        right.scatter(top[ok] * 1e3, y[ok], s=14, alpha=0.75, label=v, color=colours[variants.index(v) % 20])
        if (~ok & ~np.isnan(y)).any():
            right.scatter(top[~ok & ~np.isnan(y)] * 1e3, np.full(int((~ok & ~np.isnan(y)).sum()), ceiling),
                          marker="x", color="k", s=20)  # fmt: skip
    right.set_xscale("log")
    right.xaxis.set_major_formatter(FuncFormatter(lambda x, _: f"{x:g}"))
    right.xaxis.set_minor_formatter(NullFormatter())
    right.set_xlabel("robot's top speed [mm/s]")
    right.set_title("against the robot's top speed", fontsize=10)
    right.legend(fontsize=8)
    return fig
