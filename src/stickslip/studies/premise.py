"""Does the plant have a sign at the controller's time scale? (issue 9, item 2; the premise of eq 16).

Eq 16 lets the controller learn through J_p = ∂ȳ(k+1)/∂u(k) ≈ J_m. That helps only if the plant's one-sample
gain has a consistent sign. For the translation loop through the mixer (V_e = u, V_d = −u, plant.md §1.6), at a
steady gait at voltage V on friction μ, this module measures it by finite differences on the simulator, from
``phases`` states spread over one motor revolution (the motors' start angle shifted by 2π i / phases):

    J_i = (x̄_+ − x̄_−) / (2 δ),   x̄_± = the filtered x one sample after u(k) = V ± δ

with x̄ the loop's own measurement (the average over the last motor period). ``sampling="fixed"`` uses a sample
of ``ts`` seconds (the scenarios' 10 ms); ``sampling="cycle"`` a sample of ``cycles`` whole motor revolutions at
V, T = cycles · 2π / Ω(V) (eq 20), rounded to the plant step. Voltages stay ``max(delta, delta_steady)``
below the 3 V limit, so both sides of every difference are applied unsaturated (default top: 2.95 V). The
steady sign at (V, μ) is that of the change of the steady speed between V ± ``delta_steady`` (displacement
over the last ``steady`` seconds of a run at each); a check is *consistent* when J_i has that sign. Where the
steady speed does not change measurably (|Δ| below 1 µm/s) the cell has no sign and is left out of the count.
"""

from __future__ import annotations

import functools
import math
from dataclasses import replace

import numpy as np
import xarray as xr

from stickslip.common.validation import ParameterError, check_int, check_real
from stickslip.control.allocation import Mixer
from stickslip.control.closed_loop import ClosedLoop, LoopSettings
from stickslip.control.controller import FixedPID, FixedPIDConfig
from stickslip.control.design import TS, default_design, make_identifiers
from stickslip.robot.actuator import motor_speed_scalar
from stickslip.robot.params import RobotParams

__all__ = ["CYCLE_VOLTAGE", "PREMISE_SAMPLINGS", "SAMPLINGS", "controller_period", "cycle_period", "premise_study",
           "sign_premise"]  # fmt: skip

SAMPLINGS = ("fixed", "cycle")
"""How the sample period is chosen: a fixed ``ts``, or whole motor revolutions."""
DT = LoopSettings.dt
"""Plant step [s] (the closed loop's)."""
CYCLE_VOLTAGE = 3.0
"""The voltage [V] whose revolutions ``--opt cycles=N`` counts: the motors' limit, the phase map's top speed."""


def cycle_period(voltage: float, cycles: int = 1, dt: float = DT) -> float:
    """``cycles`` motor revolutions at ``voltage`` [V]: cycles · 2π / Ω(V) [s], rounded to the plant step."""
    omega = float(motor_speed_scalar(abs(voltage)))
    if omega <= 0:
        raise ParameterError(f"voltage = {voltage!r} V does not turn the motors; allowed: |V| above the dead zone")
    return max(1, round(cycles * 2 * math.pi / omega / dt)) * dt


def controller_period(cycles: int = 0, ts: float = 0.0) -> float:
    """The controller period T_c [s] of the ``cycles`` and ``ts`` options: ``cycles`` revolutions at
    :data:`CYCLE_VOLTAGE` when ``cycles`` > 0, else ``ts``, or the design's :data:`~stickslip.control.design.TS`
    when ``ts`` is 0."""
    if cycles > 0:
        return cycle_period(CYCLE_VOLTAGE, cycles)
    return ts or TS


def _loop(params: RobotParams, ts: float, n: int, phase: float) -> ClosedLoop:
    settings = LoopSettings(ts=ts, allocation=Mixer())
    zero = (FixedPID(FixedPIDConfig(0.0, 0.0, 0.0, ts=ts)), FixedPID(FixedPIDConfig(0.0, 0.0, 0.0, ts=ts)))
    return ClosedLoop.start(params, np.zeros(n), np.zeros(n), zero, make_identifiers(default_design()), settings,
                            phases=(phase, -phase))  # fmt: skip


def _one_sample_gain(params: RobotParams, v: float, ts: float, settle: float, phase: float, delta: float) -> float:
    k = max(1, round(settle / ts))
    run = _loop(params, ts, k + 1, phase)
    run.blocks["ref"].du_t[:] = v  # u_t = 0 + δu_t = V: the mixer's V_e = V, V_d = −V
    run.run(k)
    ys = []
    for sign in (1.0, -1.0):
        trial = run.copy()
        trial.blocks["ref"].du_t[k] = v + sign * delta
        trial.run(k + 1)
        ys.append(trial.measured()[0])
    return (ys[0] - ys[1]) / (2 * delta)


@functools.lru_cache(maxsize=4096)
def _steady_speed(params: RobotParams, v: float, steady: float) -> float:
    ts = TS
    n = round(3 * steady / ts)
    run = _loop(params, ts, n, 0.0)
    run.blocks["ref"].du_t[:] = v
    run.run(round(2 * steady / ts))
    x0 = run.measured()[0]
    run.run(n)
    return (run.measured()[0] - x0) / (steady - ts) if n > 1 else math.nan


def sign_premise(
    params: RobotParams,
    voltages: tuple[float, ...] = (2.1, 2.2, 2.3, 2.4, 2.5, 2.6, 2.7, 2.8, 2.9, 2.95),
    mus: tuple[float, ...] = (0.15, 0.2, 0.25, 0.3, 0.36, 0.4, 0.45),
    *,
    sampling: str = "cycle",
    cycles: int = 1,
    ts: float = TS,
    phases: int = 12,
    delta: float = 0.01,
    delta_steady: float = 0.05,
    settle: float = 1.0,
    steady: float = 1.0,
) -> xr.Dataset:
    """The one-sample gains J [m/V] over (μ, V, motor phase) and the steady sign (module docstring)."""
    if sampling not in SAMPLINGS:
        raise ParameterError(f"sampling = {sampling!r}; allowed: {', '.join(SAMPLINGS)}")
    check_int("cycles", cycles, low=1, high=100)
    check_int("phases", phases, low=1, high=1000)
    check_real("delta", delta, low=0.0, low_open=True, high=0.5)
    check_real("ts", ts, low=DT, high=1.0)
    for v in voltages:
        check_real("voltage", v, low=0.0, low_open=True, high=3.0 - max(delta, delta_steady))
    for mu in mus:
        check_real("mu", mu, low=0.0, low_open=True, high=2.0)
    J = np.full((len(mus), len(voltages), phases), np.nan)
    gain_steady = np.full((len(mus), len(voltages)), np.nan)
    period = np.full(len(voltages), np.nan)
    for vi, v in enumerate(voltages):
        period[vi] = cycle_period(v, cycles) if sampling == "cycle" else round(ts / DT) * DT
    for mi, mu in enumerate(mus):
        robot = replace(params, mu=float(mu))
        for vi, v in enumerate(voltages):
            hi = _steady_speed(robot, v + delta_steady, steady)
            lo = _steady_speed(robot, v - delta_steady, steady)
            gain_steady[mi, vi] = (hi - lo) / (2 * delta_steady)
            for p in range(phases):
                J[mi, vi, p] = _one_sample_gain(robot, v, period[vi], settle, 2 * math.pi * p / phases, delta)
    has_sign = np.abs(gain_steady * 2 * delta_steady) > 1e-6
    consistent = np.where(has_sign[..., None], np.sign(J) == np.sign(gain_steady)[..., None], np.nan)
    return xr.Dataset(
        {
            "J": (("mu", "voltage", "phase"), J, {"units": "m/V", "long_name": "one-sample gain dx(k+1)/du(k)"}),
            "steady_gain": (("mu", "voltage"), gain_steady,
                            {"units": "m/(s V)", "long_name": "change of the steady speed with V"}),
            "consistent": (("mu", "voltage", "phase"), consistent,
                           {"units": "1", "long_name": "J has the steady sign (NaN: no steady sign)"}),
            "period": ("voltage", period, {"units": "s", "long_name": "sample period"}),
        },
        coords={"mu": list(mus), "voltage": ("voltage", list(voltages), {"units": "V"}),
                "phase": ("phase", 2 * np.pi * np.arange(phases) / phases, {"units": "rad"})},
        attrs={"sampling": sampling, "cycles": cycles, "ts": ts, "delta": delta, "delta_steady": delta_steady,
               "allocation": "mixer", "consistent_fraction": float(np.nanmean(consistent)),
               "positive_fraction": float(np.mean(J > 0))},
    )  # fmt: skip


PREMISE_SAMPLINGS: dict[str, tuple[str, int, float]] = {
    f"{TS * 1e3:g} ms": ("fixed", 1, TS),
    "1 revolution": ("cycle", 1, TS),
    "2 revolutions": ("cycle", 2, TS),
    f"{controller_period(2) * 1e3:.1f} ms": ("fixed", 1, controller_period(2)),
}
"""The samplings the premise is checked at: the scenarios' 10 ms, one and two revolutions at V, and the fixed
period that ``--opt cycles=2`` gives (two revolutions at 3 V)."""


def premise_study(params: RobotParams, phases: int = 12, **kw: object) -> xr.Dataset:
    """:func:`sign_premise` at each of :data:`PREMISE_SAMPLINGS`, stacked along ``sampling``."""
    parts = []
    for name, (mode, cycles, ts) in PREMISE_SAMPLINGS.items():
        ds = sign_premise(params, sampling=mode, cycles=cycles, ts=ts, phases=phases, **kw)  # type: ignore[arg-type]
        attrs = {k: ds.attrs[k] for k in ("consistent_fraction", "positive_fraction")}
        parts.append(ds.drop_vars("period").assign_coords(sampling=name).expand_dims("sampling")
                     .assign(period=("sampling", [float(ds.period.mean())]),
                             consistent_fraction=("sampling", [attrs["consistent_fraction"]]),
                             positive_fraction=("sampling", [attrs["positive_fraction"]])))  # fmt: skip
    out = xr.concat(parts, "sampling")
    out["period"].attrs = {"units": "s", "long_name": "sample period (mean over the voltages)"}
    out.attrs = {
        "allocation": "mixer",
        "delta": float(kw.get("delta", 0.01)),  # type: ignore[arg-type]
        "criterion": "J has the sign of the steady gain d(speed)/dV at the same (mu, V)",
    }
    return out
