"""The robot's closed loop of the paper's Fig. 11, compiled, built from named blocks.

Per controller sample k (period T_c = n_sub Δt; the plant integrates at Δt in between, inputs held):

    x̄, φ̄, X̄, Ȳ = filter(plant)                                 measurement (stickslip.control.measurement)
    x_d, φ_d    = guidance(X̄, Ȳ, φ̄, x̄)  or the reference series    outer loop (stickslip.control.guidance)
    e_t = x_d − x̄,  e_r = φ_d − φ̄                                  eqs 22–23
    identifier_t.observe(x̄);  identifier_r.observe(φ̄)              learns from ŷ(k)
    controller_t.learn(e_t, J_t(k−1));  controller_r.learn(e_r, J_r(k−1))     eqs 10–16
    u_t = controller_t(e_t) + δu_t(k);  u_r = controller_r(e_r) + δu_r(k)    eq 5 (δu: test perturbation)
    ŷ_t, J_t = identifier_t.predict(u_t);  ŷ_r, J_r = identifier_r.predict(u_r)
    V_e, V_d    = allocation(u_t, u_r, encoder)                    stickslip.control.allocation
    plant: n_sub steps at commanded ω = Ω(V) (eq 20; the motors' lag and mismatch act in the plant)
    encoder.update(plant)

Every block is a named record (a namedtuple of arrays and numbers) made by its own module; its state is
updated in place, so :func:`closed_loop_kernel` can run a horizon in chunks (Ctrl-C between chunks) and a
run can be continued or replayed from a copy of the blocks. :data:`SIGNALS` is the one table of the logged
signals, their units and descriptions, from which the log columns, the NetCDF attributes and the plot labels
come.
"""

from __future__ import annotations

import math
from collections import namedtuple

from numba import njit

from stickslip.control.allocation import allocate, allocation_entry
from stickslip.control.controller import (
    pid_block_control,
    pid_block_learn,
    pid_gain_jump,
    pid_limit,
    pid_output_peak,
    pid_saturated,
)
from stickslip.control.guidance import guide
from stickslip.control.identifier import id_block_jacobian, id_block_observe, id_block_predict
from stickslip.control.map_learning import error_scale
from stickslip.control.measurement import (
    PHI,
    X_BODY,
    X_WORLD,
    Y_WORLD,
    encoder_update,
    filter_output,
    filter_push,
    filter_set_window,
)
from stickslip.control.tracking import track
from stickslip.robot.actuator import motor_speed_scalar
from stickslip.robot.plant import (
    S_OMEGA_D,
    S_OMEGA_E,
    S_PHI,
    S_THETA_D,
    S_THETA_E,
    S_X,
    S_Y,
    body_x,
    lag_factor,
    motor_targets,
    motors_follow,
    step,
)

__all__ = [
    "COL",
    "FAULTS",
    "LOG_COLUMNS",
    "SIGNALS",
    "PlantBlock",
    "ReferenceBlock",
    "closed_loop_kernel",
    "plant_advance",
]

SIGNALS: dict[str, tuple[str, str]] = {
    "t": ("s", "time of the controller sample"),
    "x_d": ("m", "translation reference x_d"),
    "x": ("m", "measured x (eq 21), averaged over the last motor period"),
    "phi_d": ("rad", "rotation reference phi_d"),
    "phi": ("rad", "measured yaw, averaged over the last motor period"),
    "X": ("m", "world X (instantaneous)"),
    "Y": ("m", "world Y (instantaneous)"),
    "X_m": ("m", "measured world X, averaged over the last motor period"),
    "Y_m": ("m", "measured world Y, averaged over the last motor period"),
    "x_raw": ("m", "x of eq 21 (instantaneous)"),
    "phi_raw": ("rad", "yaw (instantaneous)"),
    "e_t": ("m", "translation error x_d - x (eq 22)"),
    "e_r": ("rad", "rotation error phi_d - phi (eq 23)"),
    "u_t": ("V", "translation controller output"),
    "u_r": ("V", "rotation controller output"),
    "V_e": ("V", "voltage of motor e"),
    "V_d": ("V", "voltage of motor d"),
    "w_e": ("rad/s", "speed of motor e at the sample"),
    "w_d": ("rad/s", "speed of motor d at the sample"),
    "theta_e": ("rad", "angle of motor e's eccentric at the sample"),
    "theta_d": ("rad", "angle of motor d's eccentric at the sample"),
    "Kp_t": ("V/m", "translation proportional gain"),
    "Ki_t": ("V/(m s)", "translation integral gain"),
    "Kd_t": ("V s/m", "translation derivative gain"),
    "Kp_r": ("V/rad", "rotation proportional gain"),
    "Ki_r": ("V/(rad s)", "rotation integral gain"),
    "Kd_r": ("V s/rad", "rotation derivative gain"),
    "J_t": ("m/V", "translation identifier Jacobian dx(k+1)/du_t(k)"),
    "J_r": ("rad/V", "rotation identifier Jacobian dphi(k+1)/du_r(k)"),
    "y_hat_t": ("m", "translation identifier prediction of x(k+1)"),
    "y_hat_r": ("rad", "rotation identifier prediction of phi(k+1)"),
    "sat_t": ("1", "translation controller output saturated (1) or not (0)"),
    "sat_r": ("1", "rotation controller output saturated (1) or not (0)"),
    "entry": ("1", "allocation entry in use: primitive or phase-map row (-1: motors off, or the mixer)"),
    "jump_t": ("1", "largest change of a translation gain this sample, as a fraction of its K_max"),
    "jump_r": ("1", "largest change of a rotation gain this sample, as a fraction of its K_max"),
    "o_t": ("1", "largest |o2| of the translation network's outputs (NaN: fixed PID)"),
    "o_r": ("1", "largest |o2| of the rotation network's outputs (NaN: fixed PID)"),
}
"""Every logged signal: name → (unit, description). One row of the log per controller sample."""
LOG_COLUMNS = tuple(SIGNALS)
"""Columns of the closed-loop log, in order."""
N_LOG = len(LOG_COLUMNS)
_Columns = namedtuple("_Columns", LOG_COLUMNS)  # type: ignore[misc]
COL = _Columns(*range(N_LOG))
"""Column index of each signal by name (``COL.x``), usable in compiled code."""

PlantBlock = namedtuple("PlantBlock", "s p_before p_after k_change dt n_sub aux")
"""The plant for the compiled loop: state ``s`` (updated in place), packed parameters before and after sample
``k_change`` (robustness runs), step ``dt`` [s], steps per sample ``n_sub`` and an aux buffer. ``dt`` and
``n_sub`` are copies of ``LoopSettings.dt`` and ``steps_per_sample`` (the settings own the timing); the kernel's
period n_sub · dt follows from them."""
ReferenceBlock = namedtuple("ReferenceBlock", "x_d phi_d du_t du_r")
"""Per-sample reference series [m], [rad] (used without guidance) and additive perturbations of u_t, u_r [V]."""

FAULTS = (
    ("", ""),
    ("x", "plant"),
    ("phi", "plant"),
    ("u_t", "translation controller"),
    ("u_r", "rotation controller"),
    ("J_t", "translation identifier"),
    ("J_r", "rotation identifier"),
    ("Kp_t", "translation controller"),
    ("Kp_r", "rotation controller"),
    ("V_e", "allocation"),
)
"""Where a non-finite value was found: (signal, block), by the fault code the kernel returns."""


@njit(cache=True)
def _measured(f, j, raw):  # type: ignore[no-untyped-def]
    v = filter_output(f, j)
    return raw if math.isnan(v) else v


@njit(cache=True)
def plant_advance(plant, p, filt, enc, v_e, v_d):  # type: ignore[no-untyped-def]
    """One controller period of the plant at voltages ``v_e``, ``v_d`` [V] (zero-order hold): commanded speeds
    Ω(V) (eq 20), n_sub steps through the motors and the plant, each step into the filter; then the encoder."""
    w_e = motor_speed_scalar(v_e)
    w_d = motor_speed_scalar(v_d)
    lag = lag_factor(p, plant.dt)
    t_e, t_d = motor_targets(p, w_e, w_d)
    filter_set_window(filt, w_e, w_d, plant.dt)
    s = plant.s
    motors_follow(s, t_e, t_d, lag)
    for n in range(plant.n_sub):
        if n > 0 and lag < 1.0:
            motors_follow(s, t_e, t_d, lag)
        step(s, p, s[S_OMEGA_E], s[S_OMEGA_D], plant.dt, plant.aux)
        filter_push(filt, s)
    encoder_update(enc, plant.s, w_e, w_d, plant.n_sub * plant.dt)


@njit(cache=True, nogil=True)
def closed_loop_kernel(plant, filt, enc, controllers, identifiers, alloc, guidance, ref, k0, k1, log):  # type: ignore[no-untyped-def]
    """Run controller samples ``k0`` … ``k1 − 1``, filling rows of ``log`` (n, :data:`N_LOG`).

    ``controllers`` = (translation, rotation) :data:`~stickslip.control.controller.PIDBlock`, ``identifiers``
    the same pair of :data:`~stickslip.control.identifier.IdentifierBlock`. The blocks carry the whole state,
    so consecutive calls continue one run. Returns (next sample, fault):
    fault 0 means samples up to ``k1`` finished; otherwise :data:`FAULTS` names the signal and block that became
    non-finite at the returned sample, and the rows before it are valid.
    """
    ctl_t, ctl_r = controllers
    id_t, id_r = identifiers
    s = plant.s
    ts = plant.n_sub * plant.dt
    for k in range(k0, k1):
        p = plant.p_before if k < plant.k_change else plant.p_after
        # Measurement.
        x_raw = body_x(s)
        phi_raw = s[S_PHI]
        x_m = _measured(filt, X_BODY, x_raw)
        phi_m = _measured(filt, PHI, phi_raw)
        X_m = _measured(filt, X_WORLD, s[S_X])
        Y_m = _measured(filt, Y_WORLD, s[S_Y])
        if not math.isfinite(x_m) or not math.isfinite(X_m):
            return k, 1
        if not math.isfinite(phi_m):
            return k, 2
        # Guidance, errors (eqs 22-23).
        if guidance.active and guidance.mode == 0:
            x_d, phi_d = guide(guidance, X_m, Y_m, phi_m, x_m)
        elif guidance.active:
            x_d, phi_d = track(guidance, X_m, Y_m, phi_m, x_m)
        else:
            x_d = ref.x_d[k]
            phi_d = ref.phi_d[k]
        e_t = x_d - x_m
        e_r = phi_d - phi_m
        # Identifiers learn from their last prediction; controllers from the last Jacobian (eq 16).
        id_block_observe(id_t, x_m)
        id_block_observe(id_r, phi_m)
        e_c = e_t / error_scale(alloc)  # the translation error the controller sees (map learning, item 6)
        if k > 0:
            pid_block_learn(ctl_t, e_c, id_block_jacobian(id_t))
            pid_block_learn(ctl_r, e_r, id_block_jacobian(id_r))
        # plus the tracking law's feedforward (0 without one), as fractions of the loops' full outputs
        u_t = pid_block_control(ctl_t, e_c) + ref.du_t[k] + guidance.mem[3] * pid_limit(ctl_t)
        u_r = pid_block_control(ctl_r, e_r) + ref.du_r[k] + guidance.mem[4] * pid_limit(ctl_r)
        if not math.isfinite(u_t):
            return k, 3
        if not math.isfinite(u_r):
            return k, 4
        if not math.isfinite(ctl_t.gains[0]):
            return k, 7
        if not math.isfinite(ctl_r.gains[0]):
            return k, 8
        yhat_t = id_block_predict(id_t, u_t)
        yhat_r = id_block_predict(id_r, u_r)
        if not math.isfinite(id_block_jacobian(id_t)) or not math.isfinite(yhat_t):
            return k, 5
        if not math.isfinite(id_block_jacobian(id_r)) or not math.isfinite(yhat_r):
            return k, 6
        # Allocation to the motors.
        v_e, v_d = allocate(
            alloc, u_t, u_r, pid_limit(ctl_t), pid_limit(ctl_r), enc, ts, guidance.mem[2], abs(e_t)
        )
        if not (math.isfinite(v_e) and math.isfinite(v_d)):
            return k, 9

        row = log[k]
        row[COL.t] = k * ts
        row[COL.x_d] = x_d
        row[COL.x] = x_m
        row[COL.phi_d] = phi_d
        row[COL.phi] = phi_m
        row[COL.X] = s[S_X]
        row[COL.Y] = s[S_Y]
        row[COL.X_m] = X_m
        row[COL.Y_m] = Y_m
        row[COL.x_raw] = x_raw
        row[COL.phi_raw] = phi_raw
        row[COL.e_t] = e_t
        row[COL.e_r] = e_r
        row[COL.u_t] = u_t
        row[COL.u_r] = u_r
        row[COL.V_e] = v_e
        row[COL.V_d] = v_d
        row[COL.w_e] = s[S_OMEGA_E]
        row[COL.w_d] = s[S_OMEGA_D]
        row[COL.theta_e] = s[S_THETA_E]
        row[COL.theta_d] = s[S_THETA_D]
        row[COL.Kp_t] = ctl_t.gains[0]
        row[COL.Ki_t] = ctl_t.gains[1]
        row[COL.Kd_t] = ctl_t.gains[2]
        row[COL.Kp_r] = ctl_r.gains[0]
        row[COL.Ki_r] = ctl_r.gains[1]
        row[COL.Kd_r] = ctl_r.gains[2]
        row[COL.J_t] = id_block_jacobian(id_t)
        row[COL.J_r] = id_block_jacobian(id_r)
        row[COL.y_hat_t] = yhat_t
        row[COL.y_hat_r] = yhat_r
        row[COL.sat_t] = pid_saturated(ctl_t)
        row[COL.sat_r] = pid_saturated(ctl_r)
        row[COL.entry] = allocation_entry(alloc)
        row[COL.jump_t] = pid_gain_jump(ctl_t)
        row[COL.jump_r] = pid_gain_jump(ctl_r)
        row[COL.o_t] = pid_output_peak(ctl_t)
        row[COL.o_r] = pid_output_peak(ctl_r)

        plant_advance(plant, p, filt, enc, v_e, v_d)
    return k1, 0
