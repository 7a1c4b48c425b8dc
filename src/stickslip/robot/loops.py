"""The loops built on the plant's one step (:func:`stickslip.robot.plant.step`): held inputs over many steps.

- :func:`drive`: ``n`` steps toward constant motor target speeds, the motors following with their lag;
- :func:`advance`: one controller period at constant commanded speeds, returning the mean of x (eq 21);
- :func:`integrate`: a sample-and-hold table of commanded speeds, recorded every ``record_every`` steps (the
  open loop of :func:`stickslip.simulate`).

Each is compiled and allocation-free in its step loop; the step itself is inlined into them.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from stickslip.robot.plant import (
    N_AUX,
    S_OMEGA_D,
    S_OMEGA_E,
    S_THETA_D,
    body_x,
    initial_aux,
    lag_factor,
    motor_targets,
    motors_follow,
    step,
)

__all__ = ["N_RECORD", "advance", "drive", "integrate"]


@njit(cache=True, nogil=True)
def drive(s, p, t_e, t_d, lag, n_steps, dt, aux):  # type: ignore[no-untyped-def]
    """``n_steps`` steps toward motor target speeds ``t_e``, ``t_d`` [rad/s]
    (:func:`~stickslip.robot.plant.motor_targets`): the motor speeds (slots S_OMEGA_E, S_OMEGA_D) follow with
    the per-step factor ``lag`` (:func:`~stickslip.robot.plant.lag_factor`; 1: at once), then
    :func:`~stickslip.robot.plant.step`. Hoisting the targets out of the step loop keeps the cost of ideal
    motors at that of the step."""
    if lag >= 1.0:
        s[S_OMEGA_E] = t_e
        s[S_OMEGA_D] = t_d
        for _ in range(n_steps):
            step(s, p, t_e, t_d, dt, aux)
    else:
        for _ in range(n_steps):
            s[S_OMEGA_E] += lag * (t_e - s[S_OMEGA_E])
            s[S_OMEGA_D] += lag * (t_d - s[S_OMEGA_D])
            step(s, p, s[S_OMEGA_E], s[S_OMEGA_D], dt, aux)


@njit(cache=True, nogil=True)
def advance(s, p, w_e, w_d, n_steps, dt, aux):  # type: ignore[no-untyped-def]
    """Advance ``s`` in place by ``n_steps`` steps at constant commanded motor speeds; returns the mean of x
    (eq 21) [m] over the post-step states of the interval, the sampled-data measurement a controller sees.
    """
    acc = 0.0
    lag = lag_factor(p, dt)
    t_e, t_d = motor_targets(p, w_e, w_d)
    motors_follow(s, t_e, t_d, lag)
    for n in range(n_steps):
        if n > 0 and lag < 1.0:
            motors_follow(s, t_e, t_d, lag)
        step(s, p, s[S_OMEGA_E], s[S_OMEGA_D], dt, aux)
        acc += body_x(s)
    return acc / n_steps if n_steps > 0 else body_x(s)


@njit(cache=True)
def _record(s, aux, row, out):  # type: ignore[no-untyped-def]
    for j in range(S_THETA_D + 1):  # pose, velocities, motor angles: slots 0-7
        out[row, j] = s[j]
    for j in range(N_AUX):
        out[row, 8 + j] = aux[j]
    out[row, 13] = s[S_OMEGA_E]
    out[row, 14] = s[S_OMEGA_D]


N_RECORD = 15
"""Columns of :func:`integrate`'s record: state 0–7, aux 0–4, motor speeds ω_e, ω_d."""


@njit(cache=True, nogil=True)
def integrate(s, p, omegas, steps_per_sample, n_steps, dt, record_every, out):  # type: ignore[no-untyped-def]
    """Run ``n_steps`` steps from ``s`` (in place) with sample-and-hold commanded motor speeds.

    ``omegas`` is (n_samples, 2) [rad/s]; sample j is held for ``steps_per_sample`` steps and the last one
    after the end. Row r of ``out`` ((n_steps // record_every + 1, :data:`N_RECORD`)) is the state after
    r·record_every steps; row 0 is the initial state with its normal forces. Ideal motors (τ_m = 0) are at
    their commanded speed from t = 0; lagging ones start from the speeds in ``s`` (0 at rest).
    """
    aux = np.zeros(N_AUX)
    n_samples = omegas.shape[0]
    lag = lag_factor(p, dt)
    if lag >= 1.0:
        s[S_OMEGA_E], s[S_OMEGA_D] = motor_targets(p, omegas[0, 0], omegas[0, 1])
    initial_aux(s, p, aux)  # the initial normal forces include the motors' vertical forces at t = 0
    _record(s, aux, 0, out)
    row = 1
    n = 0
    while n < n_steps:
        j = min(n // steps_per_sample, n_samples - 1)
        t_e, t_d = motor_targets(p, omegas[j, 0], omegas[j, 1])
        # steps until the next record or the next input sample, whichever comes first
        stop = min(n_steps, (n // record_every + 1) * record_every)
        if j < n_samples - 1:
            stop = min(stop, (j + 1) * steps_per_sample)
        drive(s, p, t_e, t_d, lag, stop - n, dt, aux)
        n = stop
        if n % record_every == 0:
            _record(s, aux, row, out)
            row += 1
