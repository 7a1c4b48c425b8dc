"""Figures drawn from result Datasets. Plots never run a simulation.

Every function returns a :class:`matplotlib.figure.Figure` (no pyplot state, works headless); :func:`save`
writes one to PNG.
"""

from __future__ import annotations

import math
from collections.abc import Collection, Mapping
from pathlib import Path
from typing import TypedDict

import numpy as np
import xarray as xr
from matplotlib.axes import Axes
from matplotlib.colors import TwoSlopeNorm
from matplotlib.figure import Figure
from numpy.typing import NDArray

__all__ = [
    "MIRROR_TRANSLATION",
    "closed_loop_gains",
    "closed_loop_identifier",
    "closed_loop_plane",
    "closed_loop_tracking",
    "closed_loop_voltages",
    "design_study",
    "jacobian_check",
    "mirror_symmetric",
    "motion_map",
    "note_if_zero",
    "phase_map",
    "phase_map_friction",
    "save",
    "signal_label",
    "siso_suite_plant",
    "sweep_phase_map_best",
    "sweep_speeds",
    "sweep_trajectories",
]

MIRROR_TRANSLATION = "equal and opposite motor speeds, mirror-image robot"
"""Why Y and φ of a translation (V_e = −V_d) of a mirror-symmetric robot vanish (:func:`mirror_symmetric`)."""
_SWEPT_LABEL = {"k": ("k", "N/m", True), "mu": ("μ", "", False)}


def save(fig: Figure, path: str | Path, dpi: int = 130) -> Path:
    """Write ``fig`` to ``path`` (PNG, atomically: whole or absent) and return the path."""
    from stickslip.common.atomic import save_figure

    return save_figure(fig, path, dpi=dpi)


ZERO_TOL = 1e-12
"""Largest |value|, in a panel's unit, for which the panel counts as identically zero."""
_MIRROR_PAIRS = (("m_e", "m_d"), ("r_e", "r_d"))
"""Parameters of motor e and motor d that the robot's mirror image about its body x axis swaps."""


def mirror_symmetric(robot: Mapping[str, float], swept: Collection[str] = ()) -> bool:
    """Whether the robot ``robot`` (its parameters by name) is its own mirror image about the body x axis, the
    two motors swapped: equal eccentric masses and radii and identical motors (``mismatch`` 0); the legs and
    the motors' places (±d1) are symmetric by construction. A parameter named in ``swept`` takes several
    values: a pair stays equal only when both of its parameters are swept together."""
    for a, b in _MIRROR_PAIRS:
        if (a in swept) != (b in swept) or (a not in swept and robot.get(a) != robot.get(b)):
            return False
    return robot.get("mismatch", 0.0) == 0.0


def note_if_zero(ax: Axes, values: object, unit: str, reason: str | None = None) -> bool:
    """Write a note inside panel ``ax`` when all ``values`` (in the panel's ``unit``) are within
    :data:`ZERO_TOL` of zero: "zero by symmetry (``reason``)" when the caller knows the symmetry that makes it
    so, else only that it is zero. Returns whether it wrote one."""
    v = np.asarray(values, dtype=np.float64)
    if v.size == 0 or not np.all(np.abs(v) <= ZERO_TOL):
        return False
    bound = f"{ZERO_TOL:g} {unit}".strip()
    note = f"zero by symmetry ({reason})" if reason else f"zero throughout (|value| ≤ {bound})"
    ax.text(0.5, 0.75, note, transform=ax.transAxes, ha="center", va="center", fontsize="medium", color="0.25",
            bbox={"boxstyle": "round", "fc": "white", "ec": "0.6"}, gid="zero note")  # fmt: skip
    return True


def _unit_of(label: str) -> str:
    """The unit of an axis label ``name [unit]``."""
    return label.split("[")[1].rstrip("]")


def _robot_attrs(ds: xr.Dataset) -> dict[str, float]:
    """The robot's parameters recorded in ``ds``'s attributes (``param_<name>``)."""
    return {k.removeprefix("param_"): v for k, v in ds.attrs.items() if k.startswith("param_")}


def _swept(ds: xr.Dataset) -> tuple[str, str, str, bool]:
    """The swept coordinate of a sweep Dataset: (name, symbol, unit, log axis), from the coordinate's attributes
    (``symbol``, ``units``, ``scale``) or, for files written before they existed, the table above."""
    name = ds.attrs["swept"]
    attrs = ds[name].attrs
    if "symbol" in attrs:
        unit = attrs.get("units", "")
        return name, attrs["symbol"], "" if unit == "1" else unit, attrs.get("scale") == "log"
    sym, unit, logx = _SWEPT_LABEL.get(name, (name, "", False))
    return name, sym, unit, logx


def _value_label(ds: xr.Dataset, value: float) -> str:
    _, sym, unit, _ = _swept(ds)
    return f"{sym} = {value:g}" + (f" {unit}" if unit else "")


def sweep_trajectories(ds: xr.Dataset, drive: str) -> Figure:
    """X, Y and φ against time, one line per swept value, at operating point ``drive`` (Figs 5–7 / 8–10)."""
    name, sym, _, _ = _swept(ds)
    sel = ds.sel(drive=drive)
    fig = Figure(figsize=(7.5, 8.0), layout="constrained")
    axes = fig.subplots(3, 1, sharex=True)
    panels = [("X", 1e3, "X [mm]"), ("Y", 1e3, "Y [mm]"), ("phi", 1.0, "φ [rad]")]
    colors = [f"C{i}" for i in range(sel[name].size)]
    mismatch = ds.attrs.get("phase_mismatch", 0.0)
    # the drives are translations, V_e = -V_d: a mirror-symmetric robot started with matched motor phases
    # stays on its body x axis, with Y = 0 and phi = 0
    swept = str(ds.attrs.get("swept_fields", name)).split()
    symmetric = mismatch == 0.0 and mirror_symmetric(_robot_attrs(ds), swept)
    for ax, (var, scale, label) in zip(axes, panels, strict=True):
        for color, value in zip(colors, sel[name].values, strict=True):
            ax.plot(ds.t, sel[var].sel({name: value}) * scale, color=color, lw=1.0, label=_value_label(ds, value))
        ax.set_ylabel(label)
        ax.grid(True, alpha=0.3)
        if var != "X":
            note_if_zero(ax, sel[var].values * scale, _unit_of(label),
                         MIRROR_TRANSLATION if symmetric else None)  # fmt: skip
    axes[-1].set_xlabel("t [s]")
    axes[0].legend(loc="best", fontsize="small", ncol=2)
    note = f", motor phase mismatch {mismatch:g} rad" if mismatch else ""
    fig.suptitle(f"Translation at {drive}: sweep of {sym}{note}")
    return fig


def sweep_speeds(ds: xr.Dataset) -> Figure:
    """Steady forward speed against the swept value, one panel per operating point."""
    name, sym, unit, logx = _swept(ds)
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


def sweep_phase_map_best(ds: xr.Dataset) -> Figure:
    """The phase map's best rates against the swept value (a study with ``best_*`` variables).

    Top: best forward and backward speed [mm/s] (with the steady 3 V translation speed at relation 0 for
    comparison, if the Dataset has it) and best |yaw rate| [rad/s]; bottom: the relation ψ [rad] where each
    occurs, marked by spin.
    """
    name, sym, unit, logx = _swept(ds)
    x = ds[name].values
    fig = Figure(figsize=(10.0, 6.0), layout="constrained")
    axes = fig.subplots(2, 2, sharex=True)
    ax = axes[0, 0]
    ax.plot(x, ds.best_forward * 1e3, "o-", color="C0", label="best forward (max)")
    ax.plot(x, ds.best_backward * 1e3, "s-", color="C1", label="best backward (min)")
    if "speed" in ds and "3 V" in list(ds.drive.values):
        ax.plot(x, ds.speed.sel(drive="3 V") * 1e3, "^--", color="C2", label="translation ±3 V, ψ = 0")
    ax.axhline(0.0, color="k", lw=0.5)
    ax.set_ylabel("forward speed [mm/s]")
    ax.legend(fontsize="small")
    axes[0, 1].plot(x, np.abs(ds.best_yaw), "o-", color="C3")
    axes[0, 1].set_ylabel("best |yaw rate| [rad/s]")
    markers = {"++": "o", "--": "v", "+-": "s", "-+": "D"}
    for ax, keys in ((axes[1, 0], ("best_forward", "best_backward")), (axes[1, 1], ("best_yaw",))):
        for c, key in enumerate(keys):
            color = "C3" if key == "best_yaw" else f"C{c}"
            ax.plot(x, ds[f"{key}_relation"], "-", color=color, lw=0.8)
            for spin, marker in markers.items():
                mask = ds[f"{key}_spin"].values.astype(str) == spin
                if mask.any():
                    ax.plot(x[mask], ds[f"{key}_relation"].values[mask], marker, color=color, ls="none",
                            label=f"{key.removeprefix('best_')}, spin {spin}")  # fmt: skip
        ax.set_ylabel("relation ψ where it occurs [rad]")
        ax.set_ylim(0.0, 2.0 * np.pi)
        ax.legend(fontsize="x-small")
    for ax in axes.ravel():
        if logx:
            ax.set_xscale("log")
        ax.grid(True, alpha=0.3)
    for ax in axes[1]:
        ax.set_xlabel(f"{sym} [{unit}]" if unit else sym)
    n_rel = ds.attrs.get("map_relations")
    grid = f", {n_rel} relations" if n_rel else ""
    volts = ", ".join(f"{v:g}" for v in ds.voltage.values) if "voltage" in ds.coords else ""
    fig.suptitle(f"Phase map's best rates against {sym} (4 spins, |V| = {volts} V{grid})")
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


def phase_map(ds: xr.Dataset, mu: float | None = None) -> Figure:
    """Forward, lateral speed [mm/s] and yaw rate [rad/s] against the phase relation: one column per spin type
    (equal ``++``, opposite ``+-``), one line per voltage, at the μ of ``ds`` nearest ``mu`` (default: its first;
    dimension ``mu`` optional)."""
    if "mu" in ds.dims:
        sel = ds.isel(mu=0) if mu is None else ds.sel(mu=mu, method="nearest")
    else:
        sel = ds
    spins = [s for s in ("++", "+-") if s in list(ds.spin.values)] or [str(ds.spin.values[0])]
    fig = Figure(figsize=(5.0 * len(spins), 7.5), layout="constrained")
    axes = np.atleast_2d(fig.subplots(3, len(spins), sharex=True).reshape(3, len(spins)))
    panels = [("forward_speed", 1e3, "forward [mm/s]"), ("lateral_speed", 1e3, "lateral [mm/s]"),
              ("yaw_rate", 1.0, "yaw rate [rad/s]")]  # fmt: skip
    names = {"++": "equal spin (++), ψ = θ_d − θ_e", "+-": "opposite spin (+−), ψ = θ_d + θ_e"}
    for j, spin in enumerate(spins):
        for i, (var, scale, label) in enumerate(panels):
            ax = axes[i, j]
            for k, v in enumerate(sel.voltage.values):
                ax.plot(sel.relation, sel[var].sel(spin=spin, voltage=v) * scale, color=f"C{k}", lw=1.2,
                        label=f"|V| = {v:g} V")  # fmt: skip
            ax.axhline(0.0, color="k", lw=0.5)
            ax.grid(True, alpha=0.3)
            ax.set_ylabel(label)
            note_if_zero(ax, sel[var].sel(spin=spin).values * scale, _unit_of(label))
        axes[0, j].set_title(names.get(spin, spin))
        axes[-1, j].set_xlabel("phase relation ψ [rad]")
    axes[0, 0].legend(fontsize="small")
    mu = float(sel.mu) if "mu" in sel.coords else sel.attrs.get("param_mu")
    fig.suptitle(f"Phase map: steady rates against the motors' phase relation (μ = {mu:g})")
    return fig


def phase_map_friction(ds: xr.Dataset) -> Figure:
    """Forward speed and yaw rate against the relation at the highest voltage, one line per μ (equal spin)."""
    v = float(ds.voltage.max())
    fig = Figure(figsize=(10.0, 3.8), layout="constrained")
    axes = fig.subplots(1, 2, sharex=True)
    for k, mu in enumerate(ds.mu.values):
        sel = ds.sel(mu=mu, voltage=v, spin="++")
        axes[0].plot(ds.relation, sel.forward_speed * 1e3, color=f"C{k}", label=f"μ = {mu:g}")
        axes[1].plot(ds.relation, sel.yaw_rate, color=f"C{k}", label=f"μ = {mu:g}")
    at_v = ds.sel(voltage=v, spin="++")
    panels = (("forward [mm/s]", at_v.forward_speed.values * 1e3), ("yaw rate [rad/s]", at_v.yaw_rate.values))
    for ax, (label, values) in zip(axes, panels, strict=True):
        ax.set_xlabel("ψ = θ_d − θ_e [rad]")
        ax.set_ylabel(label)
        note_if_zero(ax, values, _unit_of(label))
        ax.axhline(0.0, color="k", lw=0.5)
        ax.grid(True, alpha=0.3)
    axes[0].legend(fontsize="small")
    fig.suptitle(f"Phase map at ±{v:g} V, equal spin, for several floors")
    return fig


class _Style(TypedDict):
    """Line style of a controller's curves (keywords of ``Axes.plot``)."""

    color: str
    ls: str


_STYLE: dict[str, _Style] = {"neural": {"color": "C0", "ls": "-"}, "fixed": {"color": "C3", "ls": "--"}}


def _style(name: str) -> _Style:
    return _STYLE.get(name, {"color": "C2", "ls": ":"})


def _mark_change(axes: np.ndarray, t_change: float | None) -> None:
    if t_change is not None:
        for ax in np.ravel(axes):
            ax.axvline(t_change, color="0.5", lw=0.8, ls=":")


_ERROR_PANELS = {"translation": (1, "e_t", 1e3, "mm"), "rotation": (4, "e_r", 1.0, "rad")}
"""Per loop: the tracking figure's error panel, its signal, the scale from SI and the unit of that panel."""


def _mark_bands(axes: np.ndarray, results: dict) -> None:
    """Shade each loop's arrival band (:data:`~stickslip.control.metrics.BANDS`) on its error panel and mark
    where each controller arrives (from then on inside the band to the end; nothing when it never does)."""
    from stickslip.control.metrics import BANDS, arrival_time

    for loop, (row, signal, scale, unit) in _ERROR_PANELS.items():
        ax = axes[row]
        band = BANDS[loop] * scale
        ax.axhspan(-band, band, color="C2", alpha=0.15, lw=0, label=f"arrival band ±{band:g} {unit}",
                   gid=f"band {loop}")  # fmt: skip
        for i, (name, r) in enumerate(results.items()):
            t_a = arrival_time(r.t, r[signal], BANDS[loop])
            if not math.isfinite(t_a):
                continue
            color = _style(name)["color"]
            ax.axvline(t_a, color=color, lw=1.0, ls="-.", gid=f"arrival {loop} {name}")
            ax.annotate(f"{name} in band from {t_a:.3g} s", xy=(t_a, 1.0), xycoords=("data", "axes fraction"),
                        xytext=(3, -3 - 9 * i), textcoords="offset points", ha="left", va="top",
                        fontsize="x-small", color=color)  # fmt: skip


def closed_loop_tracking(results: dict, title: str, t_change: float | None = None) -> Figure:
    """x, its error, Y, φ and its error against time for each controller (paper Figs 12–19), with each loop's
    arrival band shaded on its error panel and each controller's arrival in it marked."""
    fig = Figure(figsize=(8.0, 10.0), layout="constrained")
    axes = fig.subplots(5, 1, sharex=True)
    first = True
    for name, r in results.items():
        st = _style(name)
        if first:
            axes[0].plot(r.t, r.x_d * 1e3, color="k", lw=0.8, label="x_d")
            axes[3].plot(r.t, r.phi_d, color="k", lw=0.8, label="φ_d")
            first = False
        axes[0].plot(r.t, r.x * 1e3, lw=1.2, label=f"x ({name})", **st)
        axes[1].plot(r.t, r.e_t * 1e3, lw=1.0, label=name, **st)
        axes[2].plot(r.t, r.Y * 1e3, lw=1.0, label=name, **st)
        axes[3].plot(r.t, r.phi, lw=1.2, label=f"φ ({name})", **st)
        axes[4].plot(r.t, r.e_r, lw=1.0, label=name, **st)
    _mark_bands(axes, results)
    labels = ["x [mm] (filtered)", "e_t = x_d − x [mm]", "Y [mm]", "φ [rad] (filtered)", "e_r = φ_d − φ [rad]"]
    for ax, label in zip(axes, labels, strict=True):
        ax.set_ylabel(label)
        ax.grid(True, alpha=0.3)
        ax.legend(loc="best", fontsize="x-small")
    axes[-1].set_xlabel("t [s]")
    _mark_change(axes, t_change)
    fig.suptitle(f"{title}\nreferences, outputs and errors of both loops (shaded: the band a loop has arrived in)",
                 fontsize="medium")  # fmt: skip
    return fig


def signal_label(name: str) -> str:
    """Axis label of a closed-loop signal from the one signal table: ``name [unit]``."""
    from stickslip.control.kernel import SIGNALS

    unit = SIGNALS[name][0]
    return f"{name} [{unit}]" if unit != "1" else name


def closed_loop_gains(results: dict, title: str) -> Figure:
    """Kp, Ki, Kd of both loops against time, for each controller."""
    fig = Figure(figsize=(10.0, 7.0), layout="constrained")
    axes = fig.subplots(3, 2, sharex=True)
    for col, (loop, label) in enumerate((("t", "translation"), ("r", "rotation"))):
        for row, gain in enumerate(("Kp", "Ki", "Kd")):
            ax = axes[row, col]
            for name, r in results.items():
                ax.plot(r.t, r[f"{gain}_{loop}"], lw=1.0, label=name, **_style(name))
            ax.set_ylabel(signal_label(f"{gain}_{loop}"))
            ax.grid(True, alpha=0.3)
        axes[0, col].set_title(f"{label} loop")
        axes[-1, col].set_xlabel("t [s]")
    axes[0, 0].legend(fontsize="x-small")
    fig.suptitle(f"{title}\nPID gains", fontsize="medium")
    return fig


def closed_loop_identifier(results: dict, title: str) -> Figure:
    """Identifier Jacobians J_m and one-step prediction errors of both loops."""
    fig = Figure(figsize=(10.0, 6.0), layout="constrained")
    axes = fig.subplots(2, 2, sharex=True)
    for col, (loop, y, unit, scale) in enumerate((("t", "x", "m", 1e6), ("r", "phi", "rad", 1e3))):
        for name, r in results.items():
            st = _style(name)
            axes[0, col].plot(r.t, r[f"J_{loop}"], lw=1.0, label=name, **st)
            pred_err = np.full(r.n, np.nan)
            pred_err[1:] = (r[y][1:] - r[f"y_hat_{loop}"][:-1]) * scale
            axes[1, col].plot(r.t, pred_err, lw=0.8, label=name, **st)
        axes[0, col].set_ylabel(f"J_m = ∂ŷ/∂u [{unit}/V]")
        pre = "µ" if scale == 1e6 else "m"
        axes[1, col].set_ylabel(f"y − ŷ (one step) [{pre}{unit}]")
        axes[0, col].set_title("translation identifier" if loop == "t" else "rotation identifier")
        axes[1, col].set_xlabel("t [s]")
        for ax in axes[:, col]:
            ax.grid(True, alpha=0.3)
    axes[0, 0].legend(fontsize="x-small")
    fig.suptitle(f"{title}\nneural identifiers", fontsize="medium")
    return fig


def closed_loop_voltages(results: dict, title: str) -> Figure:
    """Controller outputs u_t, u_r and motor voltages V_e, V_d against time."""
    fig = Figure(figsize=(8.0, 7.0), layout="constrained")
    axes = fig.subplots(4, 1, sharex=True)
    for name, r in results.items():
        for ax, sig in zip(axes, ("u_t", "u_r", "V_e", "V_d"), strict=True):
            ax.plot(r.t, r[sig], lw=0.8, label=name, **_style(name))
    for ax, sig in zip(axes, ("u_t", "u_r", "V_e", "V_d"), strict=True):
        ax.set_ylabel(signal_label(sig))
        ax.grid(True, alpha=0.3)
    axes[0].legend(fontsize="x-small")
    axes[-1].set_xlabel("t [s]")
    fig.suptitle(f"{title}\ncontroller outputs and motor voltages", fontsize="medium")
    return fig


def _draw_robot(ax: Axes, x: float, y: float, phi: float, color: str, l: float = 0.01) -> NDArray[np.float64]:  # noqa: E741
    """The robot from above at (x, y) [m], heading φ [rad]: a light leg triangle of side ``l`` [m] and a heading
    arrow (axes in mm). Returns the legs' positions [mm] (front left, rear, front right)."""
    s3 = np.sqrt(3.0)
    legs = np.array([[s3 * l / 6, l / 2], [-s3 * l / 3, 0.0], [s3 * l / 6, -l / 2], [s3 * l / 6, l / 2]])
    c, s = np.cos(phi), np.sin(phi)
    pts = (legs @ np.array([[c, s], [-s, c]]) + [x, y]) * 1e3
    ax.plot(pts[:, 0], pts[:, 1], color=color, lw=0.6, alpha=0.45)
    arrow = 0.4e3 * l  # [mm]
    ax.annotate("", xy=(1e3 * x + arrow * c, 1e3 * y + arrow * s), xytext=(1e3 * x, 1e3 * y),
                arrowprops={"arrowstyle": "->", "color": color, "lw": 1.0})  # fmt: skip
    return pts[:3]


def _label_at_leg(ax: Axes, leg: NDArray[np.float64], centre: NDArray[np.float64], text: str) -> None:
    """Write ``text`` just outside the robot's outline, beyond ``leg`` [mm] as seen from ``centre`` [mm]."""
    d = leg - centre
    d = d / (np.hypot(*d) or 1.0)
    ha = "left" if d[0] > 0.3 else "right" if d[0] < -0.3 else "center"
    va = "bottom" if d[1] > 0.3 else "top" if d[1] < -0.3 else "center"
    ax.annotate(text, xy=tuple(leg), xytext=tuple(4.0 * d), textcoords="offset points", ha=ha, va=va,
                fontsize="small", color="0.25", gid="instant")  # fmt: skip


def _plane_goal(results: dict, path: object | None) -> tuple[float, float, str] | None:
    """Where the run should end, [m], and how the legend names it: the end of the path; without a path, the
    references' final pose, the point x_d(end) along the heading φ_d(end) from the origin (on the line
    x = x_d of eq 21, the point nearest the start; the rotation scenarios' x_d = 0 puts it at the start).
    None when there is neither a path nor a run with references."""
    if path is not None:
        end = path.vertices()[-1]  # type: ignore[attr-defined]
        closed = bool(getattr(path, "closed", False))
        label = "goal (end of the path: back at its start)" if closed else "goal (end of the path)"
        return float(end[0]), float(end[1]), label
    for r in results.values():
        if r.n > 0:
            x_d, phi_d = float(r.x_d[-1]), float(r.phi_d[-1])
            label = f"goal (x_d = {x_d * 1e3:g} mm, φ_d = {phi_d:g} rad at the end)"
            return x_d * math.cos(phi_d), x_d * math.sin(phi_d), label
    return None


def _outline_scale(results: dict, path: object | None) -> int:
    """The robot outlines' scale 1/N: 1/4, or smaller so that the leg triangle is at most a fifth of what the
    figure spans (the traces and the path), with a side of at least 2 mm; N rounded to a whole number."""
    spans = [max(np.ptp(r.X_m), np.ptp(r.Y_m)) for r in results.values() if r.n]
    if path is not None:
        v = path.vertices()  # type: ignore[attr-defined]
        spans.append(max(np.ptp(v[:, 0]), np.ptp(v[:, 1])))
    span = max(spans, default=0.0)
    l = next((r.params.l for r in results.values()), 0.04)  # noqa: E741
    side = min(0.25 * l, max(0.2 * span, 2e-3))
    return max(4, round(l / side))


def closed_loop_plane(results: dict, title: str, path: object | None = None, n_robots: int = 3,
                      plan: object | None = None) -> Figure:  # fmt: skip
    """The centre's trace in the plane [mm] for each controller, the path (if any), the start (filled circle)
    and the goal (star, :func:`_plane_goal`), and the robot drawn from above at ``n_robots`` instants evenly
    spread from start to end (its leg triangle at 1/4 scale or smaller, :func:`_outline_scale`, and a heading
    arrow), each labelled with its time
    (once where the controllers' robots overlap)."""
    fig = Figure(figsize=(7.5, 7.0), layout="constrained")
    ax = fig.subplots()
    if path is not None:
        v = path.vertices() * 1e3  # type: ignore[attr-defined]
        ax.plot(v[:, 0], v[:, 1], color="k", lw=1.0, ls="--", label="path")
    if plan is not None:  # the plan's track where it leaves the path (rounded corners, a goto's own way)
        g = plan.geometry().vertices() * 1e3  # type: ignore[attr-defined]
        label = f"plan (minimum time {plan.duration:.3g} s)"  # type: ignore[attr-defined]
        ax.plot(g[:, 0], g[:, 1], color="0.55", lw=3.0, alpha=0.45, zorder=0, label=label, gid="plan")
    placed: list[tuple[str, NDArray[np.float64]]] = []
    scale = _outline_scale(results, path)
    for name, r in results.items():
        st = _style(name)
        ax.plot(r.X_m * 1e3, r.Y_m * 1e3, lw=1.3, label=f"centre ({name})", **st)
        side = r.params.l / scale
        for i, k in enumerate(np.linspace(0, r.n - 1, n_robots).round().astype(int)):
            legs = _draw_robot(ax, float(r.X[k]), float(r.Y[k]), float(r.phi_raw[k]), st["color"], side)
            text = f"t = {r.t[k]:.1f} s"
            leg = legs[(i + 1) % 3]  # the start's label at the rear leg, the next ones at the front legs
            if any(t == text and np.hypot(*(leg - p)) < 0.3 * side * 1e3 for t, p in placed):
                continue
            placed.append((text, leg))
            _label_at_leg(ax, leg, 1e3 * np.array([r.X[k], r.Y[k]]), text)
    first = next(iter(results.values()), None)
    if first is not None and first.n > 0:
        ax.plot(first.X[0] * 1e3, first.Y[0] * 1e3, "o", color="k", ms=6, ls="none", label="start", gid="start",
                zorder=4)  # fmt: skip
    goal = _plane_goal(results, path)
    if goal is not None:
        ax.plot(goal[0] * 1e3, goal[1] * 1e3, "*", color="k", mfc="gold", ms=16, ls="none", label=goal[2],
                gid="goal", zorder=3)  # fmt: skip
    ax.margins(0.12)  # room for the time labels beyond the outlines
    ax.set_aspect("equal")
    ax.set_xlabel("X [mm]")
    ax.set_ylabel("Y [mm]")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize="small", loc="best")
    what = (f"the robot seen from above: its centre from the start (●) towards the goal (★),\nand the robot at "
            f"{n_robots} instants (legs at 1/{scale:g} scale, arrow: heading)")  # fmt: skip
    fig.suptitle(f"{title}\n{what}", fontsize="medium")
    return fig


def design_study(ds: xr.Dataset) -> Figure:
    """Mean IAE (and its spread over seeds) of the neural translation PID over gain scale and learning rate."""
    fig = Figure(figsize=(7.0, 4.2), layout="constrained")
    ax = fig.subplots()
    for i, m in enumerate(ds.multiplier.values):
        vals = ds.iae.sel(multiplier=m) * 1e3
        x = np.arange(ds.eta.size) + 0.08 * (i - 1.5)
        mean = vals.mean("seed")
        spread = [mean - vals.min("seed"), vals.max("seed") - mean]
        ax.errorbar(x, mean, yerr=spread, fmt="o-", capsize=3, label=f"K_max = {m:g} × hand design")
    ax.set_xticks(np.arange(ds.eta.size), [f"{e:g}" for e in ds.eta.values])
    ax.set_xlabel("learning rate η (0 = frozen random network)")
    ax.set_ylabel("IAE of x on translate [mm s]")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize="small")
    n = ds.sizes.get("seed", 1)
    over = f"mean and range over {n} seeds" if n > 1 else "one seed (no range)"
    ax.set_title(f"Neural translation PID: {over}")
    return fig


def jacobian_check(ds: xr.Dataset) -> Figure:
    """Identifier Jacobians J_m against the plant's finite-difference Jacobians, both loops."""
    fig = Figure(figsize=(9.0, 6.0), layout="constrained")
    axes = fig.subplots(2, 1, sharex=True)
    for ax, loop, unit in ((axes[0], "t", "m/V"), (axes[1], "r", "rad/V")):
        ax.plot(ds.t, ds[f"J_fd_{loop}"], "ko-", ms=4, label="plant (finite differences)")
        ax.plot(ds.t, ds[f"J_m_{loop}"], "C0s--", ms=4, label="identifier J_m")
        ax.axhline(0.0, color="0.5", lw=0.6)
        ax.set_ylabel(f"∂ȳ(k+1)/∂u(k) [{unit}]")
        ax.grid(True, alpha=0.3)
        ax.set_title("translation loop" if loop == "t" else "rotation loop")
    axes[0].legend(fontsize="small")
    axes[-1].set_xlabel("t [s]")
    fig.suptitle(f"{ds.attrs['scenario']}: one-step Jacobians along the neural run", fontsize="medium")
    return fig


def siso_suite_plant(ds: xr.Dataset, plant: str, seed: int = 0) -> Figure:
    """One plant of the SISO suite: reference and the three controllers' outputs, their errors, the learning
    network's gains, and its identifier's J_m beside the plant's true ∂y(k+1)/∂u(k) (seed ``seed``)."""
    p = ds.sel(plant=plant, seed=seed)
    k = ds.k.values
    fig = Figure(figsize=(10.0, 10.0), layout="constrained")
    axes = fig.subplots(6, 1, sharex=True)
    axes[0].plot(k, p.y_d, color="k", lw=1.6, label="reference y_d")
    styles = {"frozen": ("C7", "-"), "learning": ("C0", "-"), "tuned": ("C3", "--")}
    for c in ds.controller.values:
        color, ls = styles.get(str(c), ("C2", "-"))
        y = p.y.sel(controller=c)
        axes[0].plot(k, y, color=color, ls=ls, lw=0.9, label=str(c))
        axes[1].plot(k, p.y_d - y, color=color, ls=ls, lw=0.9, label=str(c))
    axes[0].set_ylabel("y")
    axes[0].legend(fontsize="x-small", ncol=4, loc="upper right")
    axes[1].set_ylabel("e = y_d − y")
    for ax, gain, label in zip(axes[2:5], ("kp", "ki", "kd"), ("Kp", "Ki [1/s]", "Kd [s]"), strict=True):
        ax.plot(k, p[gain].sel(controller="learning"), color="C0", lw=0.9, label="learning")
        ax.plot(k, p[gain].sel(controller="frozen"), color="C7", lw=0.9, label="frozen")
        ax.set_ylabel(label)
    axes[2].legend(fontsize="x-small", loc="upper right")
    axes[5].plot(k, p.J_true, color="k", lw=1.2, label="plant's true ∂y(k+1)/∂u(k)")
    axes[5].plot(k, p.J_m, color="C0", lw=0.8, label="identifier J_m (learning run)")
    axes[5].set_ylabel("∂y/∂u")
    axes[5].legend(fontsize="x-small", loc="upper right")
    axes[-1].set_xlabel("sample k")
    for ax in axes:
        ax.grid(True, alpha=0.3)
    fig.suptitle(f"SISO suite, {plant} (seed {seed}, η = {ds.attrs['eta']:g})", fontsize="medium")
    return fig
