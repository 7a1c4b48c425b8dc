"""Figures drawn from result Datasets. Plots never run a simulation.

Every function returns a :class:`matplotlib.figure.Figure` (no pyplot state, works headless); :func:`save`
writes one to PNG.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import xarray as xr
from matplotlib.colors import TwoSlopeNorm
from matplotlib.figure import Figure

__all__ = ["motion_map", "save", "sweep_speeds", "sweep_trajectories"]

_SWEPT_LABEL = {"k": ("k", "N/m", True), "mu": ("μ", "", False)}


def save(fig: Figure, path: str | Path, dpi: int = 130) -> Path:
    """Write ``fig`` to ``path`` (PNG) and return the path."""
    path = Path(path)
    fig.savefig(path, dpi=dpi, bbox_inches="tight")
    return path


def _value_label(name: str, value: float) -> str:
    sym, unit, _ = _SWEPT_LABEL.get(name, (name, "", False))
    return f"{sym} = {value:g}" + (f" {unit}" if unit else "")


def sweep_trajectories(ds: xr.Dataset, drive: str) -> Figure:
    """X, Y and φ against time, one line per swept value, at operating point ``drive`` (Figs 5–7 / 8–10)."""
    name = ds.attrs["swept"]
    sel = ds.sel(drive=drive)
    fig = Figure(figsize=(7.5, 8.0), layout="constrained")
    axes = fig.subplots(3, 1, sharex=True)
    panels = [("X", 1e3, "X [mm]"), ("Y", 1e3, "Y [mm]"), ("phi", 1.0, "φ [rad]")]
    colors = [f"C{i}" for i in range(sel[name].size)]
    for ax, (var, scale, label) in zip(axes, panels, strict=True):
        for color, value in zip(colors, sel[name].values, strict=True):
            ax.plot(
                ds.t, sel[var].sel({name: value}) * scale, color=color, lw=1.0, label=_value_label(name, value)
            )
        ax.set_ylabel(label)
        ax.grid(True, alpha=0.3)
    axes[-1].set_xlabel("t [s]")
    axes[0].legend(loc="best", fontsize="small", ncol=2)
    mismatch = ds.attrs.get("phase_mismatch", 0.0)
    note = f", motor phase mismatch {mismatch:g} rad" if mismatch else ""
    fig.suptitle(f"Translation at {drive}: sweep of {_SWEPT_LABEL.get(name, (name,))[0]}{note}")
    return fig


def sweep_speeds(ds: xr.Dataset) -> Figure:
    """Steady forward speed against the swept value, one panel per operating point."""
    name = ds.attrs["swept"]
    sym, unit, logx = _SWEPT_LABEL.get(name, (name, "", False))
    drives = [str(d) for d in ds.drive.values]
    fig = Figure(figsize=(4.0 * len(drives), 3.5), layout="constrained")
    axes = np.atleast_1d(fig.subplots(1, len(drives)))
    for ax, drive in zip(axes, drives, strict=True):
        ax.plot(ds[name], ds.speed.sel(drive=drive) * 1e3, "o-")
        if logx:
            ax.set_xscale("log")
        ax.axhline(0.0, color="k", lw=0.5)
        ax.set_xlabel(f"{sym} [{unit}]" if unit else sym)
        ax.set_ylabel("steady forward speed [mm/s]")
        ax.set_title(drive)
        ax.grid(True, alpha=0.3)
    fig.suptitle(f"Steady translation speed against {sym}")
    return fig


def motion_map(ds: xr.Dataset) -> Figure:
    """Heatmaps of steady forward speed [mm/s] and yaw rate [rad/s] over the (V_e, V_d) square."""
    fig = Figure(figsize=(11.0, 4.6), layout="constrained")
    axes = fig.subplots(1, 2)
    ve, vd = ds.V_e.values, ds.V_d.values
    panels = [("forward_speed", 1e3, "forward speed [mm/s]"), ("yaw_rate", 1.0, "yaw rate [rad/s]")]
    for ax, (var, scale, label) in zip(axes, panels, strict=True):
        z = ds[var].values.T * scale  # rows: V_d, columns: V_e
        lim = float(np.max(np.abs(z))) or 1.0
        mesh = ax.pcolormesh(ve, vd, z, cmap="RdBu_r", norm=TwoSlopeNorm(0.0, -lim, lim), shading="nearest")
        fig.colorbar(mesh, ax=ax, label=label)
        ax.plot([ve[0], ve[-1]], [-ve[0], -ve[-1]], "k--", lw=0.8, label="translation V_e = −V_d")
        ax.plot([ve[0], ve[-1]], [ve[0], ve[-1]], "k:", lw=0.8, label="rotation V_e = V_d")
        ax.set_xlabel("V_e [V]")
        ax.set_ylabel("V_d [V]")
        ax.set_aspect("equal")
        ax.set_title(label.split(" [")[0])
    axes[0].legend(loc="lower left", fontsize="x-small")
    mu = ds.attrs.get("param_mu")
    title = "Motion map: long-run mean rates" + (f", μ = {mu:g}" if mu is not None else "")
    fig.suptitle(f"{title}\n(off the diagonals the motors beat through every relative phase)", fontsize="medium")
    return fig
