"""Steady-motion maps of the robot: what the motors' voltages and phase relation make it do.

Two maps, both of steady body-frame rates (forward speed, lateral speed [m/s], yaw rate [rad/s]) computed by
running the compiled plant from rest in parallel over cases (Numba ``prange``):

- :func:`motion_map` over the (V_e, V_d) square within ±3 V, averaged over whole beat periods where the motors
  turn at different speeds (their phase relation then drifts through every value);
- :func:`phase_map` over the motors' *phase relation* at equal speeds, the robot's main actuator
  (plant.md §1.7). The relation that stays constant while both motors turn at one speed is

      ψ = θ_d − θ_e   for equal spin (both motors turning the same way, sign ω_e = sign ω_d),
      ψ = θ_d + θ_e   for opposite spin (sign ω_e = −sign ω_d, the translation mode of plant.md §1.6),

  i.e. ψ = θ_d − s θ_e with s = sign ω_e · sign ω_d; it moves at ψ̇ = ω_d − s ω_e, so a short speed difference
  between the motors steers it. Started with ``phases = (0, ψ)`` both spins have relation ψ.
"""

from __future__ import annotations

import dataclasses
import functools
import math
from typing import Any

import numpy as np
import xarray as xr
from numba import njit, prange
from numpy.typing import NDArray

from stickslip.robot.actuator import motor_speed
from stickslip.robot.params import RobotParams
from stickslip.robot.plant import (
    N_AUX,
    N_STATE,
    PLANT_DT,
    S_COS_PHI,
    S_OMEGA_D,
    S_OMEGA_E,
    S_PHIDOT,
    S_SIN_PHI,
    S_XDOT,
    S_YDOT,
    initial_state,
    lag_factor,
    motor_targets,
    motors_follow,
    pack_params,
    step,
)

__all__ = [
    "SPINS", "batch_rates", "cached_motion_map", "cached_phase_map", "map_steps", "measuring_windows",
    "motion_map", "phase_map", "preload_phase_map", "relation",
]  # fmt: skip

SPINS: dict[str, tuple[int, int]] = {"++": (1, 1), "--": (-1, -1), "+-": (1, -1), "-+": (-1, 1)}
"""Spin directions (sign of ω_e, sign of ω_d) by name: equal spin ``++``/``--``, opposite spin ``+-``/``-+``
(``+-`` with V_e > 0 > V_d is plant.md's forward translation)."""


def relation(theta_e: float, theta_d: float, sign_e: int, sign_d: int) -> float:
    """The phase relation ψ ∈ [0, 2π) [rad] of motor angles ``theta_e``, ``theta_d`` [rad] for the spin signs."""
    return (theta_d - sign_e * sign_d * theta_e) % (2.0 * math.pi)


CHUNK_STEPS = 4_000_000
"""Plant steps (summed over the cases) per call of the compiled batch, so that Ctrl-C acts between calls."""


@njit(cache=True, parallel=True)
def _rates_span(p, omegas, n_settle, n_measure, k0, k1, dt, states, acc):  # type: ignore[no-untyped-def]
    """Advance every case from step ``k0`` to ``k1`` (of its n_settle + n_measure[i]), in parallel over cases.

    ``states`` (n, N_STATE) and ``acc`` (n, 4: Hann weight sum, forward, lateral, yaw accumulators) carry each
    case between calls; the arithmetic per case is the same sequence as one uninterrupted loop. The motors'
    lag, mismatch and gain act as in :func:`stickslip.robot.loops.drive`.
    """
    lag = lag_factor(p, dt)
    for i in prange(omegas.shape[0]):
        s = states[i]
        aux = np.zeros(N_AUX)
        t_e, t_d = motor_targets(p, omegas[i, 0], omegas[i, 1])
        nm = n_measure[i]
        end = min(k1, n_settle + nm)
        for k in range(k0, end):
            motors_follow(s, t_e, t_d, lag)
            step(s, p, s[S_OMEGA_E], s[S_OMEGA_D], dt, aux)
            if k >= n_settle:
                n = k - n_settle
                w = 1.0 - math.cos(2.0 * math.pi * (n + 0.5) / nm)
                c = s[S_COS_PHI]
                sn = s[S_SIN_PHI]
                acc[i, 1] += w * (s[S_XDOT] * c + s[S_YDOT] * sn)
                acc[i, 2] += w * (-s[S_XDOT] * sn + s[S_YDOT] * c)
                acc[i, 3] += w * s[S_PHIDOT]
                acc[i, 0] += w


def batch_rates(params: RobotParams, omegas: NDArray[np.float64], phases: NDArray[np.float64], t_settle: float,
                windows: NDArray[np.float64], dt: float = PLANT_DT,
                chunk_steps: int = CHUNK_STEPS) -> NDArray[np.float64]:  # fmt: skip
    """Steady body-frame rates (n, 3) [m/s, m/s, rad/s] for constant commanded motor speeds ``omegas`` (n, 2)
    [rad/s], each case from rest with motor angles ``phases`` (n, 2) [rad].

    Each case settles for ``t_settle`` [s] and is averaged with a Hann window (which suppresses the motor
    ripple) over ``windows[i]`` [s]. The compiled batch runs in slices of about ``chunk_steps`` steps in all
    (Ctrl-C acts between them); the numbers equal those of one uninterrupted loop.
    """
    from stickslip.common import progress
    from stickslip.robot.simulation import check_stable

    check_stable(params, dt)
    n_cases = omegas.shape[0]
    n_settle = int(round(t_settle / dt))
    n_measure = np.round(np.asarray(windows, dtype=np.float64) / dt).astype(np.int64)
    states = np.empty((n_cases, N_STATE))
    for i in range(n_cases):
        states[i] = initial_state((float(phases[i, 0]), float(phases[i, 1])))
    acc = np.zeros((n_cases, 4))
    total = n_settle + int(n_measure.max(initial=0))
    span = max(1000, chunk_steps // max(n_cases, 1))
    p = pack_params(params)
    om = np.ascontiguousarray(omegas, dtype=np.float64)
    for k0 in range(0, total, span):
        k1 = min(k0 + span, total)
        _rates_span(p, om, n_settle, n_measure, k0, k1, dt, states, acc)
        active = np.minimum(n_settle + n_measure, k1) - np.minimum(n_settle + n_measure, k0)
        progress.advance(float(active.sum()))
    with np.errstate(invalid="ignore", divide="ignore"):
        return acc[:, 1:] / acc[:, :1]


def map_steps(n: int, t_settle: float, t_measure: float, t_max: float, v_max: float = 3.0) -> float:
    """Plant steps of an ``n`` × ``n`` motion map (summed over cases)."""
    v = np.linspace(-v_max, v_max, n)
    ve, vd = np.meshgrid(v, v, indexing="ij")
    omegas = motor_speed(np.column_stack([ve.ravel(), vd.ravel()]))
    # motor_speed of an array is an array (its type says float | array). No cast: this module's code keys the map
    # cache (map_cache._SOURCES), and a change to it would make every cached and seeded map stale.
    return float(
        np.sum(t_settle + measuring_windows(omegas, t_measure, t_max)) / PLANT_DT  # type: ignore[arg-type]
    )


def measuring_windows(omegas: NDArray[np.float64], t_measure: float, t_max: float) -> NDArray[np.float64]:
    """Averaging window [s] per case: ``t_measure``, or whole beat periods (≥ 2), capped at ``t_max``."""
    a = np.abs(omegas)
    dw = np.abs(a[:, 0] - a[:, 1])
    beating = (dw > 1e-9) & (a.min(axis=1) > 0.0)
    t_beat = np.where(beating, 2.0 * np.pi / np.where(beating, dw, 1.0), 0.0)
    m = np.maximum(2, np.ceil(t_measure / np.where(beating, t_beat, 1.0)))
    return np.where(beating, np.minimum(m * t_beat, max(t_max, t_measure)), t_measure)


def _param_attrs(params: RobotParams) -> dict[str, float]:
    return {f"param_{f}": val for f, val in dataclasses.asdict(params).items()}


def motion_map(
    params: RobotParams,
    *,
    n: int = 31,
    v_max: float = 3.0,
    t_settle: float = 0.5,
    t_measure: float = 1.0,
    t_max: float = 20.0,
    phases: tuple[float, float] = (0.0, 0.0),
    dt: float = PLANT_DT,
) -> xr.Dataset:
    """Steady body-frame rates on an ``n`` × ``n`` grid of constant (V_e, V_d) in [−v_max, v_max]² [V].

    Each case starts at rest, settles for ``t_settle`` [s] and is averaged with a Hann window over at least
    ``t_measure`` [s]. Motors at different speeds drift through every relative phase, once per beat period
    T_b = 2π / ||ω_e| − |ω_d||, and the motion changes with that phase (plant.md §1.7): for those cases the
    window is a whole number (≥ 2) of beat periods, at most ``t_max`` [s], so the map shows the long-run mean.
    On the two diagonals |V_e| = |V_d| the phase stays locked at ``phases``.
    """
    v = np.linspace(-v_max, v_max, n)
    ve, vd = np.meshgrid(v, v, indexing="ij")
    volts = np.column_stack([ve.ravel(), vd.ravel()])
    omegas = np.ascontiguousarray(motor_speed(volts))
    windows = measuring_windows(omegas, t_measure, t_max)
    out = batch_rates(params, omegas, np.tile(np.asarray(phases, float), (omegas.shape[0], 1)), t_settle, windows,
                      dt)  # fmt: skip
    shape = (n, n)
    dims = ("V_e", "V_d")
    return xr.Dataset(
        {
            "forward_speed": (dims, out[:, 0].reshape(shape), {"units": "m/s", "long_name": "forward speed"}),
            "lateral_speed": (dims, out[:, 1].reshape(shape), {"units": "m/s", "long_name": "lateral speed"}),
            "yaw_rate": (dims, out[:, 2].reshape(shape), {"units": "rad/s", "long_name": "yaw rate"}),
            "window": (dims, windows.reshape(shape), {"units": "s", "long_name": "averaging window"}),
        },
        coords={
            "V_e": ("V_e", v, {"units": "V", "long_name": "voltage of motor e"}),
            "V_d": ("V_d", v, {"units": "V", "long_name": "voltage of motor d"}),
        },
        attrs={
            "t_settle": t_settle,
            "t_measure": t_measure,
            "dt": dt,
            "averaging": "Hann-weighted mean of body-frame velocities over whole beat periods (see window)",
            "phase_mismatch": phases[1] - phases[0],
            **_param_attrs(params),
        },
    )


PHASE_MAP_VOLTAGES = (2.2, 2.4, 2.6, 2.8, 3.0)
"""Motor voltage magnitudes [V] of the default phase map (below ≈ 2.1 V the translation speed changes sign,
plant.md T7)."""


def phase_map(
    params: RobotParams,
    *,
    voltages: tuple[float, ...] = PHASE_MAP_VOLTAGES,
    n_relation: int = 48,
    relations: tuple[float, ...] | None = None,
    spins: tuple[str, ...] = tuple(SPINS),
    t_settle: float = 0.3,
    t_measure: float = 0.5,
    dt: float = PLANT_DT,
) -> xr.Dataset:
    """Steady rates against the motors' phase relation ψ, for each spin and voltage magnitude.

    Both motors get |V| (signs from the spin, ``SPINS``), start at rest with angles (0, ψ) and keep the
    relation ψ of the module docstring. The map is of a relation that stays put, so it is computed with matched
    motors without lag: ``tau_m`` and ``mismatch`` of ``params`` change how the relation evolves, not what it
    does, and are set to 0 here (the experiment refuses them); ``motor_gain`` scales the motors' speeds and
    forces and is applied. Rates are Hann-weighted means over ``t_measure`` [s] after ``t_settle`` [s].
    ``relations`` [rad] overrides the uniform grid of ``n_relation`` values on [0, 2π).

    Returns a Dataset with ``forward_speed``, ``lateral_speed`` [m/s] and ``yaw_rate`` [rad/s] over
    (spin, voltage, relation), and ``omega`` [rad/s], the motor speed of each voltage.
    """
    from stickslip.common.validation import ParameterError, check_real

    if not isinstance(params, RobotParams):
        raise ParameterError(f"phase_map params must be a RobotParams, got {type(params).__name__}")
    check_real("phase_map t_settle", t_settle, low=0.0, high=1e3)
    check_real("phase_map t_measure", t_measure, low=0.0, low_open=True, high=1e3)
    unknown = [s for s in spins if s not in SPINS]
    if unknown or not spins:
        raise ParameterError(f"phase_map spins = {spins!r}; allowed: a non-empty subset of {tuple(SPINS)}")
    try:
        volts = np.asarray(voltages, dtype=float)
    except (TypeError, ValueError):
        raise ParameterError(f"phase_map voltages = {voltages!r}; allowed: magnitudes in (0.2, 3] V") from None
    if volts.size == 0 or np.any(~np.isfinite(volts)) or np.any(volts <= 0.2) or np.any(volts > 3.0):
        raise ParameterError(f"phase_map voltages = {voltages!r}; allowed: magnitudes in (0.2, 3] V")
    if relations is None:
        if not 4 <= int(n_relation) <= 720:
            raise ParameterError(f"phase_map n_relation = {n_relation!r}; allowed: an integer in [4, 720]")
        psi = np.arange(int(n_relation)) * (2.0 * np.pi / int(n_relation))
    else:
        psi = np.asarray(relations, dtype=float)
        if psi.ndim != 1 or psi.size == 0 or not np.all(np.isfinite(psi)):
            raise ParameterError("phase_map relations must be a non-empty sequence of finite angles [rad]")
    ideal = dataclasses.replace(params, tau_m=0.0, mismatch=0.0)
    w = np.asarray(motor_speed(volts), dtype=float)
    sg = np.array([SPINS[s] for s in spins], dtype=float)
    S, V, R = np.meshgrid(np.arange(len(spins)), np.arange(volts.size), np.arange(psi.size), indexing="ij")
    omegas = np.column_stack([sg[S.ravel(), 0] * w[V.ravel()], sg[S.ravel(), 1] * w[V.ravel()]])
    phases = np.column_stack([np.zeros(S.size), psi[R.ravel()]])
    out = batch_rates(ideal, omegas, phases, t_settle, np.full(S.size, t_measure), dt)
    shape = (len(spins), volts.size, psi.size)
    dims = ("spin", "voltage", "relation")
    return xr.Dataset(
        {
            "forward_speed": (dims, out[:, 0].reshape(shape), {"units": "m/s", "long_name": "forward speed"}),
            "lateral_speed": (dims, out[:, 1].reshape(shape), {"units": "m/s", "long_name": "lateral speed"}),
            "yaw_rate": (dims, out[:, 2].reshape(shape), {"units": "rad/s", "long_name": "yaw rate"}),
            "omega": ("voltage", w, {"units": "rad/s", "long_name": "motor speed at |V| (eq 20)"}),
        },
        coords={
            "spin": ("spin", list(spins), {"long_name": "spin signs of motors e and d"}),
            "voltage": ("voltage", volts, {"units": "V", "long_name": "motor voltage magnitude |V_e| = |V_d|"}),
            "relation": ("relation", psi, {"units": "rad", "long_name": "phase relation theta_d - s theta_e"}),
        },
        attrs={
            "t_settle": t_settle,
            "t_measure": t_measure,
            "dt": dt,
            "relation_definition": "theta_d - s*theta_e, s = sign(omega_e)*sign(omega_d)",
            **_param_attrs(ideal),
        },
    )


def cached_phase_map(params: RobotParams, voltages: tuple[float, ...] = PHASE_MAP_VOLTAGES,
                     n_relation: int = 48) -> xr.Dataset:  # fmt: skip
    """:func:`phase_map` with the default timing, cached per (robot, grid): the allocator asks for it often.

    Kept in memory (this process) and on disk (every process and run: :mod:`stickslip.robot.map_cache`).
    Robots that differ only in ``tau_m`` or ``mismatch`` share one entry (the map sets both to 0)."""
    return _cached_phase_map(dataclasses.replace(params, tau_m=0.0, mismatch=0.0), voltages, n_relation)


_PRELOADED: dict[tuple[RobotParams, tuple[float, ...], int], xr.Dataset] = {}


def preload_phase_map(ds: xr.Dataset, params: RobotParams, voltages: tuple[float, ...] = PHASE_MAP_VOLTAGES,
                      n_relation: int = 48) -> None:  # fmt: skip
    """Hand :func:`cached_phase_map` a map computed elsewhere (``ds``, from :func:`phase_map` with these
    arguments, e.g. by a parent process), so that this process does not compute it again."""
    _PRELOADED[(dataclasses.replace(params, tau_m=0.0, mismatch=0.0), tuple(voltages), int(n_relation))] = ds


@functools.lru_cache(maxsize=32)
def _cached_phase_map(params: RobotParams, voltages: tuple[float, ...], n_relation: int) -> xr.Dataset:
    from stickslip.robot import map_cache

    given = _PRELOADED.get((params, tuple(voltages), int(n_relation)))
    if given is not None:
        return given
    return map_cache.cached("phase-map", _phase_map, params, voltages=tuple(voltages), n_relation=int(n_relation))


def _phase_map(params: RobotParams, **grid: Any) -> xr.Dataset:
    return phase_map(params, **grid)  # looked up when called, so that a test can stand in for phase_map


@functools.lru_cache(maxsize=8)
def cached_motion_map(params: RobotParams, n: int = 13, v_max: float = 3.0, t_measure: float = 1.0,
                      t_max: float = 8.0) -> xr.Dataset:  # fmt: skip
    """:func:`motion_map` cached per (robot, grid), in memory and on disk (:mod:`stickslip.robot.map_cache`)."""
    from stickslip.robot import map_cache

    grid = {"n": int(n), "v_max": float(v_max), "t_measure": float(t_measure), "t_max": float(t_max)}
    return map_cache.cached("motion-map", _motion_map, params, **grid)


def _motion_map(params: RobotParams, **grid: Any) -> xr.Dataset:
    return motion_map(params, **grid)
