"""The public open-loop entry point :func:`simulate`, which checks its input and drives the compiled stepper."""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
from numpy.typing import ArrayLike, NDArray

from . import plant
from .actuator import motor_speed
from .params import RobotParams
from .results import SimulationResult
from .validation import ParameterError, check_int, check_real

__all__ = ["DEFAULT_DT", "DEFAULT_RECORD_INTERVAL", "simulate"]

DEFAULT_DT = 1e-5
"""Default plant step [s] (plant.md §4)."""
DEFAULT_RECORD_INTERVAL = 1e-4
"""Default recording interval [s]: ``record_every = round(1e-4 / dt)`` (≥ 80 samples per motor period)."""


def _input_table(name: str, value: object) -> NDArray[np.float64]:
    """(n, 2) table of per-sample (e, d) values from a constant pair, a pair of sequences, or an (n, 2) array."""
    if isinstance(value, Sequence) and not isinstance(value, str) and len(value) == 2:
        e = np.atleast_1d(np.asarray(value[0], dtype=np.float64))
        d = np.atleast_1d(np.asarray(value[1], dtype=np.float64))
        if e.ndim != 1 or d.ndim != 1 or e.shape != d.shape:
            raise ParameterError(
                f"{name} = (e, d) must be two numbers or two 1-D sequences of equal length; "
                f"got shapes {e.shape} and {d.shape}"
            )
        table = np.column_stack([e, d])
    else:
        table = np.asarray(value, dtype=np.float64)
        if table.ndim != 2 or table.shape[1] != 2:
            raise ParameterError(
                f"{name} must be a pair (e, d) or an array of shape (n_samples, 2); got shape {table.shape}"
            )
    if table.shape[0] == 0:
        raise ParameterError(f"{name} has no samples")
    bad = ~np.isfinite(table)
    if bad.any():
        row, col = np.argwhere(bad)[0]
        raise ParameterError(f"{name}[{row}, {'ed'[col]}] = {float(table[row, col])!r}; allowed: a finite number")
    return np.ascontiguousarray(table)


def simulate(
    params: RobotParams | None = None,
    *,
    voltages: ArrayLike | None = None,
    omegas: ArrayLike | None = None,
    t_end: float,
    dt: float = DEFAULT_DT,
    phases: tuple[float, float] = (0.0, 0.0),
    record_every: int | None = None,
    sample_period: float | None = None,
    state: ArrayLike | None = None,
) -> SimulationResult:
    """Simulate the robot open loop (plant.md §1) with semi-implicit Euler at step ``dt``.

    Args:
        params: robot parameters (Table 1 defaults if ``None``).
        voltages: motor voltages (V_e, V_d) [V], mapped through eq 20; either a constant pair, a pair of
            equal-length sequences, or an (n_samples, 2) array of values each held for ``sample_period``.
        omegas: motor speeds (ω_e, ω_d) [rad/s], in the same forms; give exactly one of voltages and omegas.
        t_end: simulated duration [s], > 0.
        dt: integration step [s], > 0 and at most ``params.max_stable_dt`` (≈ 1.8e-4 s at Table 1).
        phases: initial motor angles (θ_e, θ_d) [rad] (plant.md §2.8–2.9); ignored when ``state`` is given.
        record_every: record every this many steps (default: every 1e-4 s).
        sample_period: hold time [s] of each input sample, a whole multiple of ``dt``; needed for tables of more
            than one sample. After the last sample the last value is held.
        state: plant state to start from (e.g. a previous result's ``final_state``); default: at rest.

    Returns:
        a :class:`~stickslip.results.SimulationResult` with ``t_end / dt / record_every + 1`` samples
        (the first is the initial state).

    Raises:
        ParameterError: for any argument out of range, before any simulation work.
    """
    params = RobotParams() if params is None else params
    if not isinstance(params, RobotParams):
        raise ParameterError(f"params must be a RobotParams, got {type(params).__name__}")
    if (voltages is None) == (omegas is None):
        raise ParameterError("give exactly one of voltages=(V_e, V_d) and omegas=(omega_e, omega_d)")
    t_end = check_real("t_end", t_end, low=0.0, low_open=True)
    limit = params.max_stable_dt
    dt = check_real("dt", dt, low=0.0, high=limit, low_open=True)
    n_steps = int(round(t_end / dt))
    if n_steps < 1:
        raise ParameterError(f"t_end = {t_end!r} is shorter than one step dt = {dt!r}")
    if record_every is None:
        record_every = max(1, int(round(DEFAULT_RECORD_INTERVAL / dt)))
    record_every = check_int("record_every", record_every, low=1)

    if voltages is not None:
        table = _input_table("voltages", voltages)
        table = np.ascontiguousarray(motor_speed(table))
    else:
        table = _input_table("omegas", omegas)

    if table.shape[0] > 1 and sample_period is None:
        raise ParameterError(f"sample_period is required for {table.shape[0]} input samples")
    if sample_period is None:
        steps_per_sample = n_steps
    else:
        sample_period = check_real("sample_period", sample_period, low=dt)
        ratio = sample_period / dt
        steps_per_sample = int(round(ratio))
        if not math.isclose(ratio, steps_per_sample, rel_tol=1e-9):
            raise ParameterError(
                f"sample_period = {sample_period!r} must be a whole multiple of dt = {dt!r} (ratio {ratio:.6g})"
            )

    if state is None:
        phase_e = check_real("phases[0]", phases[0])
        phase_d = check_real("phases[1]", phases[1])
        s = plant.initial_state((phase_e, phase_d))
    else:
        s = np.array(state, dtype=np.float64)
        if s.shape not in ((14,), (16,), (plant.N_STATE,)) or not np.all(np.isfinite(s)):
            raise ParameterError(
                f"state must be 14, 16 or {plant.N_STATE} finite numbers (a result's final_state); "
                f"got shape {s.shape}"
            )
        s = plant.complete_state(s)

    n_rec = n_steps // record_every + 1
    out = np.empty((n_rec, plant.N_RECORD))
    plant.integrate(s, plant.pack_params(params), table, steps_per_sample, n_steps, dt, record_every, out)

    t = np.arange(n_rec) * (record_every * dt)
    X, Y, phi = out[:, 0], out[:, 1], out[:, 2]
    return SimulationResult(
        t=t,
        X=X.copy(),
        Y=Y.copy(),
        phi=phi.copy(),
        x=X * np.cos(phi) + Y * np.sin(phi),
        Xdot=out[:, 3].copy(),
        Ydot=out[:, 4].copy(),
        phidot=out[:, 5].copy(),
        theta_e=out[:, 6].copy(),
        theta_d=out[:, 7].copy(),
        N_a=out[:, 8].copy(),
        N_b=out[:, 9].copy(),
        N_c=out[:, 10].copy(),
        F_fx=out[:, 11].copy(),
        F_fy=out[:, 12].copy(),
        omega_e=out[:, 13].copy(),
        omega_d=out[:, 14].copy(),
        params=params,
        dt=dt,
        final_state=s,
    )
