"""The public open-loop entry point :func:`simulate`, which checks its input and drives the compiled stepper."""

from __future__ import annotations

import math
import warnings
from collections.abc import Sequence

import numpy as np
from numpy.typing import ArrayLike, NDArray

from stickslip.common import progress
from stickslip.common.budget import format_bytes, memory_limit
from stickslip.common.validation import MAX_T_END, ParameterError, check_int, check_phase, check_real, short, shown
from stickslip.robot import loops, plant
from stickslip.robot.actuator import motor_speed
from stickslip.robot.params import RobotParams
from stickslip.robot.plausibility import PlausibilityWarning, check_motor_speeds, check_unloaded
from stickslip.robot.results import SimulationResult

__all__ = [
    "BYTES_PER_SAMPLE",
    "CHUNK_STEPS",
    "DEFAULT_RECORD_INTERVAL",
    "check_stable",
    "simulate",
    "simulation_memory",
    "stability_error",
]

DEFAULT_RECORD_INTERVAL = 1e-4
"""Default recording interval [s]: ``record_every = round(1e-4 / dt)`` (≥ 80 samples per motor period)."""
CHUNK_STEPS = 2_000_000
"""Plant steps per call of the compiled loop (≈ 0.12 s of wall time), so that Ctrl-C acts between calls."""
BYTES_PER_SAMPLE = 8 * (loops.N_RECORD + 20)
"""Memory per recorded sample [bytes]: the raw record, the result's 17 arrays and temporaries."""

_STIFFNESS_FIELDS = ("k", "M", "I", "l")


def _g(x: float, digits: int = 4) -> str:
    return short(float(f"{x:.{digits}g}"))


def _stable_bound(params: RobotParams, dt: float, name: str) -> str | None:
    """The range of ``name`` that makes step ``dt`` stable with the other parameters as they are (None: none)."""
    w2 = (2.0 / dt) ** 2  # largest stable squared mode frequency
    k, M, I, l = params.k, params.M, params.I, params.l  # noqa: E741
    trans, yaw = 3.0 * k / M, k * l * l / I
    if name == "k":
        return f"k <= {_g(w2 / max(3.0 / M, l * l / I))} N/m"
    if name == "M":
        return None if yaw > w2 else f"M >= {_g(3.0 * k / w2)} kg"
    if name == "I":
        return None if trans > w2 else f"I >= {_g(k * l * l / w2)} kg m^2"
    if name == "l":
        return None if trans > w2 else f"l <= {_g(math.sqrt(w2 * I / k))} m"
    return f"dt <= {_g(params.max_stable_dt)} s"


def stability_error(params: RobotParams, dt: float, overridden: Sequence[str] = (), where: str = "") -> str | None:
    """None if step ``dt`` [s] is stable for ``params``; otherwise a one-line message naming the parameter.

    The parameter named is the first of ``overridden`` (the ones the user set) among k, M, I, l, else ``dt``;
    ``where`` is appended to say which case of a run it is (e.g. ``" at k = 1e6 of the sweep"``).
    """
    limit = params.max_stable_dt
    if dt <= limit:
        return None
    names = [n for n in overridden if n in _STIFFNESS_FIELDS] or ["dt"]
    name = names[0]
    value = dt if name == "dt" else getattr(params, name)
    bound = _stable_bound(params, dt, name)
    if name == "dt":
        return (
            f"dt = {dt:g} s is beyond the stability limit {limit:.3g} s of these parameters "
            f"(k = {params.k:g} N/m, M = {params.M:g} kg, I = {params.I:g} kg m^2, l = {params.l:g} m){where}; "
            f"allowed: {bound}"
        )
    allowed = bound if bound is not None else f"no value of {name} with the other parameters as they are"
    return (
        f"{name} = {short(value)} makes the plant step dt = {short(dt)} s unstable (limit {_g(limit, 3)} s)"
        f"{where}; allowed: {allowed}"
    )


def check_stable(params: RobotParams, dt: float, overridden: Sequence[str] = (), where: str = "") -> None:
    """Raise :class:`ParameterError` (see :func:`stability_error`) unless step ``dt`` is stable for ``params``."""
    msg = stability_error(params, dt, overridden, where)
    if msg:
        raise ParameterError(msg)


def simulation_memory(n_steps: int, record_every: int) -> float:
    """Memory [bytes] a run of ``n_steps`` steps recorded every ``record_every`` needs (about)."""
    return (n_steps // record_every + 1) * BYTES_PER_SAMPLE


def _integrate_chunked(s, p, table, steps_per_sample, n_steps, dt, record_every, out, chunk_steps):  # type: ignore[no-untyped-def]
    """:func:`~stickslip.robot.loops.integrate` over ``n_steps`` in calls of about ``chunk_steps`` steps, with
    identical results.

    Each call starts on a recorded row (its first row re-records that row, which is restored) and on an input
    sample boundary, so chunks are whole multiples of ``record_every`` (and of ``steps_per_sample`` for tables
    of more than one sample).
    """
    n_samples = table.shape[0]
    align = record_every if n_samples == 1 else math.lcm(record_every, steps_per_sample)
    chunk = max(1, chunk_steps // align) * align
    n0 = 0
    while True:
        n1 = min(n0 + chunk, n_steps)
        r0 = n0 // record_every
        rows = out[r0 : r0 + (n1 - n0) // record_every + 1]
        saved = out[r0].copy()
        sub = table if n_samples == 1 else table[min(n0 // steps_per_sample, n_samples - 1) :]
        loops.integrate(s, p, sub, steps_per_sample, n1 - n0, dt, record_every, rows)
        if n0 > 0:
            out[r0] = saved
        progress.advance(n1 - n0)
        n0 = n1
        if n0 >= n_steps:
            return


def _numbers(name: str, value: object) -> NDArray[np.float64]:
    """``value`` as an array of real numbers, or :class:`ParameterError` (text, complex, ragged, objects)."""
    raw = np.asarray(value) if not isinstance(value, str) else np.asarray([value])
    if raw.dtype.kind not in "fiu":
        raise ParameterError(f"{name} = {shown(value)} (dtype {raw.dtype}); allowed: real numbers [V or rad/s]")
    return raw.astype(np.float64)


def _input_table(name: str, value: object) -> NDArray[np.float64]:
    """(n, 2) table of per-sample (e, d) values from a constant pair, a pair of sequences, or an (n, 2) array."""
    if isinstance(value, Sequence) and not isinstance(value, str) and len(value) == 2:
        if isinstance(value, list) and all(
            isinstance(v, Sequence | np.ndarray) and not isinstance(v, str) and len(v) == 2 for v in value
        ):
            warnings.warn(
                f"ambiguous shape: {name} = {value!r} could be two rows (e, d) or a pair of 2-sample sequences; "
                f"read as the pair (e, d) = ({value[0]!r}, {value[1]!r}), i.e. rows "
                f"({value[0][0]}, {value[1][0]}), ({value[0][1]}, {value[1][1]}). Pass a tuple (e, d) for "
                "the pair or a NumPy array of shape (n, 2) for rows",
                PlausibilityWarning,
                stacklevel=3,
            )
        e = np.atleast_1d(_numbers(name, value[0]))
        d = np.atleast_1d(_numbers(name, value[1]))
        if e.ndim != 1 or d.ndim != 1 or e.shape != d.shape:
            raise ParameterError(
                f"{name} = (e, d) must be two numbers or two 1-D sequences of equal length; "
                f"got shapes {e.shape} and {d.shape}"
            )
        table = np.column_stack([e, d])
    else:
        table = _numbers(name, value)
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
    dt: float = plant.PLANT_DT,
    phases: tuple[float, float] = (0.0, 0.0),
    record_every: int | None = None,
    sample_period: float | None = None,
    state: ArrayLike | None = None,
    max_memory: float | None = None,
) -> SimulationResult:
    """Simulate the robot open loop (plant.md §1) with semi-implicit Euler at step ``dt``.

    Args:
        params: robot parameters (Table 1 defaults if ``None``).
        voltages: motor voltages (V_e, V_d) [V], mapped through eq 20; either a constant pair, a pair of
            equal-length sequences, or an (n_samples, 2) array of values each held for ``sample_period``.
        omegas: motor speeds (ω_e, ω_d) [rad/s], in the same forms; give exactly one of voltages and omegas.
        t_end: simulated duration [s], > 0.
        dt: integration step [s], > 0 and at most ``params.max_stable_dt`` (≈ 1.8e-4 s at Table 1).
        phases: initial motor angles (θ_e, θ_d) [rad] (plant.md §2.8–2.9); refused with ``state`` (which holds
            the angles).
        record_every: record every this many steps (default: every 1e-4 s).
        sample_period: hold time [s] of each input sample, a whole multiple of ``dt``; needed for tables of more
            than one sample. After the last sample the last value is held.
        state: plant state to start from (e.g. a previous result's ``final_state``); default: at rest.
        max_memory: memory limit [bytes] for the recorded samples (default ``$STICKSLIP_MEMORY_LIMIT`` or
            4 GiB); a run that would need more is refused, naming ``record_every`` and ``t_end``.

    Returns:
        a :class:`~stickslip.robot.results.SimulationResult` with ``t_end / dt / record_every + 1`` samples
        (the first is the initial state).

    The compiled loop runs in chunks of :data:`CHUNK_STEPS` steps, so Ctrl-C (``KeyboardInterrupt``) stops a
    long run within a fraction of a second.

    Warns:
        PlausibilityWarning: motor speeds beyond what eq 20 gives at ±3 V, some leg unloaded (N = 0) in more
        than half of the recorded samples, or a list input whose shape is ambiguous.

    Raises:
        ParameterError: for any argument out of range, before any simulation work.
    """
    params = RobotParams() if params is None else params
    if not isinstance(params, RobotParams):
        raise ParameterError(f"params must be a RobotParams, got {type(params).__name__}")
    if (voltages is None) == (omegas is None):
        raise ParameterError("give exactly one of voltages=(V_e, V_d) and omegas=(omega_e, omega_d)")
    t_end = check_real("t_end", t_end, low=0.0, low_open=True, high=MAX_T_END)
    dt = check_real("dt", dt, low=0.0, low_open=True)
    check_stable(params, dt)
    n_steps = int(round(t_end / dt))
    if n_steps < 1:
        raise ParameterError(f"t_end = {t_end!r} is shorter than one step dt = {dt!r}")
    if record_every is None:
        record_every = max(1, int(round(DEFAULT_RECORD_INTERVAL / dt)))
    record_every = check_int("record_every", record_every, low=1)
    limit = memory_limit(max_memory)
    need = simulation_memory(n_steps, record_every)
    if need > limit:
        samples = max(limit / BYTES_PER_SAMPLE - 1, 1.0)
        raise ParameterError(
            f"record_every = {record_every} would record {n_steps // record_every + 1:.3g} samples, about "
            f"{format_bytes(need)} (limit {format_bytes(limit)}, max_memory or STICKSLIP_MEMORY_LIMIT); "
            f"allowed: record_every >= {math.ceil(n_steps / samples)} or t_end <= "
            f"{samples * record_every * dt:.4g} s"
        )

    if voltages is not None:
        table = _input_table("voltages", voltages)
        table = np.ascontiguousarray(motor_speed(table))
    else:
        table = _input_table("omegas", omegas)
    # the speeds the motors will reach: commanded × motor_gain × (1, 1 + ε)
    scale = params.motor_gain * np.array([1.0, 1.0 + params.mismatch])
    check_motor_speeds(table * scale, "voltages (through eq 20)" if omegas is None else "omegas")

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
        n_in = table.shape[0]
        if n_in > 1 and n_in * steps_per_sample < n_steps:
            name = "voltages" if omegas is None else "omegas"
            raise ParameterError(
                f"{name} has {n_in} samples of sample_period = {sample_period:g} s ({n_in * sample_period:g} s) "
                f"but t_end = {t_end:g} s; allowed: at least {math.ceil(n_steps / steps_per_sample)} samples, or "
                f"t_end <= {n_in * sample_period:g} s (a sequence is not extended by holding its last value)"
            )

    if state is None:
        phase_e = check_phase("phases[0]", phases[0])
        phase_d = check_phase("phases[1]", phases[1])
        s = plant.initial_state((phase_e, phase_d))
    elif tuple(float(v) for v in phases) != (0.0, 0.0):
        raise ParameterError(
            f"phases = {tuple(phases)!r} with a state: the state holds the motor angles; allowed: phases left at "
            "(0, 0) when state is given"
        )
    else:
        s = np.array(state, dtype=np.float64)
        lengths = plant.N_STATE_ACCEPTED
        if s.shape not in [(n,) for n in lengths] or not np.all(np.isfinite(s)):
            raise ParameterError(
                f"state must be {', '.join(map(str, lengths[:-1]))} or {lengths[-1]} finite numbers (a result's "
                f"final_state, or the shorter layouts of earlier versions); got shape {s.shape}"
            )
        s = plant.complete_state(s)

    n_rec = n_steps // record_every + 1
    out = np.empty((n_rec, loops.N_RECORD))
    _integrate_chunked(
        s, plant.pack_params(params), table, steps_per_sample, n_steps, dt, record_every, out, CHUNK_STEPS
    )
    check_unloaded(out[:, 8:11])

    t = np.arange(n_rec, dtype=np.float64) * (record_every * dt)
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
