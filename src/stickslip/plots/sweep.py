"""Figures of a sweep's collected dataset (:mod:`stickslip.runs.sweep`). Plots never run a simulation.

One figure compares a few metrics (e.g. the neural and the fixed controllers' IAE) over the sweep: against one
swept axis as lines (mean over seeds, min–max band), over two axes as heat maps on one shared colour scale,
against each sampled parameter of a random population as scatter plots, or over seeds alone as strips.
"""

from __future__ import annotations

import numpy as np
import xarray as xr
from matplotlib.figure import Figure

__all__ = ["sweep_figure", "sweep_figures", "unit_of"]

_AXIS_LABEL = {"mu": "μ", "k": "k [N/m]", "m": "m [kg]", "d1": "d1 [m]", "l": "l [m]", "tau_m": "τ_m [s]"}


def unit_of(metric: str) -> str:
    """The SI unit of a sweep metric from its name (``neural.translation.iae`` -> ``m s``), or ''."""
    parts = metric.split(".")
    last = parts[-1]
    loop = parts[-2] if len(parts) > 1 else ""
    length = "rad" if loop == "rotation" else "m"
    table = {
        "iae": f"{length} s", "ise": f"{length}² s", "steady_state_error": length, "arrival_time": "s",
        "settling_time": "s", "stall_time": "s", "cross_track_rms": "m", "cross_track_max": "m",
        "final_distance": "m", "speed": "m/s", "Xdot": "m/s", "Ydot": "m/s", "yaw_rate": "rad/s", "X": "m",
        "Y": "m", "phi": "rad", "hand_iae": "SI (m s or rad s)",
    }  # fmt: skip
    return table.get(last, "")


def _is_log(values: np.ndarray) -> bool:
    v = np.asarray(values, dtype=float)
    if v.size < 3 or np.any(v <= 0):
        return False
    ratio = v[1:] / v[:-1]
    return bool(np.allclose(ratio, ratio[0], rtol=1e-6) and abs(ratio[0] - 1.0) > 1e-6)


def _swept_axes(ds: xr.Dataset) -> list[str]:
    return [str(d) for d in ds[next(iter(ds.data_vars))].dims if d not in ("seed", "sample") and ds.sizes[d] > 1]


def sweep_figure(ds: xr.Dataset, metrics: list[str]) -> Figure | None:
    """A figure of ``metrics`` over the sweep in ``ds``; None when it has more than two swept axes."""
    axes_names = _swept_axes(ds)
    if len(axes_names) > 2 or not metrics:
        return None
    title = f"{ds.attrs.get('experiment', 'sweep')}: {', '.join(metrics)}"
    if "sample" in ds.dims and not axes_names:
        return _population(ds, metrics, title)
    reduce = [d for d in ("seed", "sample") if d in ds.dims]
    if len(axes_names) == 2:
        return _heatmaps(ds, metrics, axes_names, reduce, title)
    if len(axes_names) == 1:
        return _lines(ds, metrics, axes_names[0], reduce, title)
    return _strips(ds, metrics, title)


def sweep_figures(ds: xr.Dataset, metrics: list[str]) -> list[tuple[str, Figure]]:
    """``(name, figure)`` pairs for a sweep's folder: one figure of ``metrics`` (named after the last part of
    the first metric's name), or none when the sweep cannot be drawn in two dimensions."""
    fig = sweep_figure(ds, metrics)
    if fig is None:
        return []
    return [("_".join(dict.fromkeys(m.split(".")[-1] for m in metrics)), fig)]


def _lines(ds: xr.Dataset, metrics: list[str], axis: str, reduce: list[str], title: str) -> Figure:
    fig = Figure(figsize=(6.5, 4.0), layout="constrained")
    ax = fig.subplots()
    x = ds[axis].values
    for i, name in enumerate(metrics):
        da = ds[name]
        mean = da.mean(reduce).values if reduce else da.values
        ax.plot(
            x,
            mean,
            "o-",
            color=f"C{i}",
            label=name
            + (f" (mean of {ds.sizes['seed']} seeds)" if "seed" in reduce and ds.sizes["seed"] > 1 else ""),
        )
        if reduce and any(ds.sizes[d] > 1 for d in reduce):
            ax.fill_between(x, da.min(reduce).values, da.max(reduce).values, color=f"C{i}", alpha=0.2, lw=0)
    if np.issubdtype(np.asarray(x).dtype, np.number) and _is_log(x):
        ax.set_xscale("log")
    ax.set_xlabel(_AXIS_LABEL.get(axis, axis))
    units = {unit_of(m) for m in metrics}
    ax.set_ylabel(f"[{units.pop()}]" if len(units) == 1 and "" not in units else "metric (SI units)")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize="small")
    fig.suptitle(title + (" — band: min to max" if reduce else ""), fontsize="medium")
    return fig


def _heatmaps(ds: xr.Dataset, metrics: list[str], names: list[str], reduce: list[str], title: str) -> Figure:
    fig = Figure(figsize=(4.2 * len(metrics) + 1.0, 3.8), layout="constrained")
    axes = np.atleast_1d(fig.subplots(1, len(metrics), sharey=True))
    means = [ds[m].mean(reduce).transpose(names[1], names[0]).values if reduce
             else ds[m].transpose(names[1], names[0]).values for m in metrics]  # fmt: skip
    shared = len({m.split(".")[-1] for m in metrics}) == 1  # e.g. neural.* and fixed.* IAE: one scale

    def limits(arrays: list[np.ndarray]) -> tuple[float, float]:
        finite = np.concatenate([v[np.isfinite(v)].ravel() for v in arrays])
        return (float(finite.min()), float(finite.max())) if finite.size else (0.0, 1.0)

    xs, ys = ds[names[0]].values, ds[names[1]].values
    unit = unit_of(metrics[0]) if shared else ""
    label = ("mean over seeds" if "seed" in reduce else "") + (f" [{unit}]" if unit else "")
    for k, (ax, name, values) in enumerate(zip(axes, metrics, means, strict=True)):
        vmin, vmax = limits(means if shared else [values])
        mesh = ax.imshow(values, origin="lower", aspect="auto", vmin=vmin, vmax=vmax, cmap="viridis",
                         extent=(-0.5, len(xs) - 0.5, -0.5, len(ys) - 0.5))  # fmt: skip
        ax.set_xticks(range(len(xs)), [f"{v:.3g}" if isinstance(v, float) else str(v) for v in xs], fontsize=7)
        ax.set_yticks(range(len(ys)), [f"{v:.3g}" if isinstance(v, float) else str(v) for v in ys], fontsize=7)
        ax.set_xlabel(_AXIS_LABEL.get(names[0], names[0]))
        ax.set_title(name, fontsize="small")
        for (j, i), v in np.ndenumerate(values):
            ax.text(i, j, f"{v:.3g}" if np.isfinite(v) else "×", ha="center", va="center", fontsize=6,
                    color="w" if not np.isfinite(v) or v < (vmin + vmax) / 2 else "k")  # fmt: skip
        if not shared or k == len(metrics) - 1:
            own = f" [{unit_of(name)}]" if not shared and unit_of(name) else ""
            fig.colorbar(mesh, ax=list(axes) if shared else ax, shrink=0.9, label=label + own)
    axes[0].set_ylabel(_AXIS_LABEL.get(names[1], names[1]))
    fig.suptitle(title + " (× : failed case)", fontsize="medium")
    return fig


def _population(ds: xr.Dataset, metrics: list[str], title: str) -> Figure:
    """Each metric (a row, sharing a unit) against each sampled parameter (a column)."""
    sampled = [str(c) for c in ds.coords if ds[c].dims == ("sample",) and c != "sample"] or ["sample"]
    groups: dict[str, list[str]] = {}
    for name in metrics:
        groups.setdefault(unit_of(name) or name, []).append(name)
    fig = Figure(figsize=(4.0 * len(sampled), 3.0 * len(groups) + 0.6), layout="constrained")
    axes = np.atleast_2d(fig.subplots(len(groups), len(sampled), squeeze=False))
    for row, (unit, names) in enumerate(groups.items()):
        for col, param in enumerate(sampled):
            ax = axes[row, col]
            for name in names:
                da = ds[name]
                y = da.mean("seed").values if "seed" in da.dims else da.values
                ax.scatter(ds[param].values, y, s=10, color=f"C{metrics.index(name)}", label=name)
            ax.set_xlabel(_AXIS_LABEL.get(param, param))
            ax.grid(True, alpha=0.3)
        axes[row, 0].set_ylabel(f"[{unit}]" if unit not in names else "value")
        axes[row, 0].legend(fontsize="small")
    fig.suptitle(title, fontsize="medium")
    return fig


def _strips(ds: xr.Dataset, metrics: list[str], title: str) -> Figure:
    fig = Figure(figsize=(1.8 * len(metrics) + 2.0, 3.6), layout="constrained")
    ax = fig.subplots()
    for i, name in enumerate(metrics):
        y = np.ravel(ds[name].values)
        ax.scatter(np.full(y.size, i), y, s=12, color=f"C{i}")
    ax.set_xticks(range(len(metrics)), metrics, fontsize="small")
    ax.set_ylabel("metric (SI units)")
    ax.grid(True, alpha=0.3)
    fig.suptitle(title, fontsize="medium")
    return fig
