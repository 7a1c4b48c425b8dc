"""One open-loop drive: both motors at constant voltages, steady rates measured (the open-loop sweep case).

``stickslip run drive --opt ve=3 --opt vd=-3`` writes the trajectory (NetCDF), the steady rates (JSON) and a
figure of X, Y and φ against time; ``stickslip sweep drive --grid m=... --grid d1=...`` measures the steady
rates over any robot parameters (plant.md §3: means over whole motor periods after ``t_steady``).
"""

from __future__ import annotations

import dataclasses
from pathlib import Path
from typing import Any

import numpy as np
from matplotlib.figure import Figure

from stickslip.common.atomic import write_json
from stickslip.common.validation import PHASE_LIMIT, ParameterError
from stickslip.plots import figures as plots
from stickslip.robot.analysis import steady_rates
from stickslip.robot.params import RobotParams
from stickslip.robot.plant import PLANT_DT
from stickslip.robot.simulation import BYTES_PER_SAMPLE, simulate
from stickslip.runs.experiment import Context, Estimate, Option, register

__all__ = ["drive_rates"]

_RECORD_EVERY = 10
"""Record every 10 plant steps (1e-4 s)."""


def _run(params: RobotParams, options: dict[str, Any]) -> Any:
    return simulate(
        params, voltages=(float(options["ve"]), float(options["vd"])), t_end=float(options["t_end"]), dt=PLANT_DT,
        phases=(0.0, float(options["phase"])), record_every=_RECORD_EVERY,
    )  # fmt: skip


def drive_rates(params: RobotParams, options: dict[str, Any]) -> dict[str, float]:
    """Steady rates of one drive: ``speed`` (forward, along the body axis) [m/s], ``Xdot``, ``Ydot`` [m/s],
    ``yaw_rate`` [rad/s], and the final ``X``, ``Y`` [m], ``phi`` [rad] (plant.md §3)."""
    r = _run(params, options)
    sr = steady_rates(r, t_start=float(options["t_steady"]))
    return {
        "speed": sr.forward,
        "Xdot": sr.Xdot,
        "Ydot": sr.Ydot,
        "yaw_rate": sr.phidot,
        "X": float(r.X[-1]),
        "Y": float(r.Y[-1]),
        "phi": float(r.phi[-1]),
    }


def _validate(params: RobotParams, options: dict[str, Any]) -> None:
    t_end, t_steady = float(options["t_end"]), float(options["t_steady"])
    if not t_steady < t_end - 0.05:
        raise ParameterError(
            f"option t_steady = {t_steady:g} s leaves no steady window before t_end = {t_end:g} s; allowed: "
            f"t_steady < t_end - 0.05 s"
        )


def _estimate(params: RobotParams, options: dict[str, Any], quick: bool) -> Estimate:
    steps = float(options["t_end"]) / PLANT_DT
    return Estimate(steps, steps / _RECORD_EVERY * BYTES_PER_SAMPLE, shrink="a shorter --opt t_end")


def _symmetry(params: RobotParams, options: dict[str, Any]) -> str | None:
    """Why Y and φ of this drive vanish, if they do by symmetry: a translation (V_e = −V_d) of a
    mirror-symmetric robot whose motors start at the same angle; else None."""
    ve, vd = float(options["ve"]), float(options["vd"])
    if ve == -vd and float(options["phase"]) == 0.0 and plots.mirror_symmetric(dataclasses.asdict(params)):
        return plots.MIRROR_TRANSLATION
    return None


def _figure(r: Any, params: RobotParams, options: dict[str, Any]) -> Figure:
    fig = Figure(figsize=(7.0, 6.5), layout="constrained")
    axes = fig.subplots(3, 1, sharex=True)
    for ax, (sig, scale, unit) in zip(
        axes, [("X", 1e3, "mm"), ("Y", 1e3, "mm"), ("phi", 1.0, "rad")], strict=True
    ):
        values = np.asarray(getattr(r, sig)) * scale
        ax.plot(r.t, values, lw=1.0)
        ax.set_ylabel(f"{'φ' if sig == 'phi' else sig} [{unit}]")
        ax.grid(True, alpha=0.3)
        if sig != "X":
            plots.note_if_zero(ax, values, unit, _symmetry(params, options))
    axes[-1].set_xlabel("t [s]")
    fig.suptitle(f"Open-loop drive: V_e = {options['ve']:g} V, V_d = {options['vd']:g} V, motor d at "
                 f"{options['phase']:g} rad")  # fmt: skip
    return fig


@register(
    "drive",
    "one open-loop drive at constant voltages: trajectory and steady rates (the open-loop sweep case)",
    figures="(sweeps)",
    validate=_validate,
    estimate=_estimate,
    measure=drive_rates,
    quick_in_options=True,
    ve=Option(3.0, "voltage of motor e [V]", low=-3.0, high=3.0),
    vd=Option(-3.0, "voltage of motor d [V]", low=-3.0, high=3.0),
    phase=Option(0.0, "initial angle of motor d relative to motor e [rad]", low=-PHASE_LIMIT, high=PHASE_LIMIT),
    t_end=Option(2.0, "simulated time [s]", low=0.2, high=3600.0, quick=0.5),
    t_steady=Option(0.3, "start of the steady window [s] (< t_end - 0.05)", low=0.0, high=1e4),
)
def run_drive(ctx: Context) -> list[Path]:
    """Write the drive's trajectory, its steady rates and a figure."""
    r = _run(ctx.params, ctx.options)
    sr = steady_rates(r, t_start=float(ctx.options["t_steady"]))
    rates = {"speed": sr.forward, "Xdot": sr.Xdot, "Ydot": sr.Ydot, "yaw_rate": sr.phidot,
             "window": [sr.t_start, sr.t_stop], "options": dict(ctx.options)}  # fmt: skip
    print(f"    forward (body axis) {sr.forward * 1e3:.4g} mm/s, world dX/dt {sr.Xdot * 1e3:.4g} mm/s, dY/dt "
          f"{sr.Ydot * 1e3:.4g} mm/s, yaw {sr.phidot:.4g} rad/s")  # fmt: skip
    return [
        r.to_netcdf(ctx.out / "drive.nc", attrs={f"option_{k}": v for k, v in ctx.options.items()}),
        write_json(ctx.out / "rates.json", rates),
        plots.save(_figure(r, ctx.params, ctx.options), ctx.out / "drive.png"),
    ]
