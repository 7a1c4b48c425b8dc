"""The robot's closed loop of the paper's Fig. 11, compiled: two PID loops, identifiers, filter, allocation.

Per controller sample k (period T_c; the plant integrates at Δt in between, inputs held: zero-order hold):

    x̄(k), φ̄(k)      measured outputs: x (eq 21) and φ averaged over the last motor period (plant.md T13):
                     while both motors turn at one speed the window is that motor period, so the ripple
                     averages out at every voltage; otherwise a fixed window (40.6 ms, the 3 V period)
    e_t = x_d − x̄,  e_r = φ_d − φ̄                               eqs 22–23
    identifier_t.observe(x̄), identifier_r.observe(φ̄)
    controller_t.learn(e_t, J_t(k−1)), controller_r.learn(e_r, J_r(k−1))
    u_t = controller_t(e_t),  u_r = controller_r(e_r)            eq 5, saturated ±3 V, anti-windup
    ŷ_t, J_t = identifier_t.predict(u_t);  ŷ_r, J_r = identifier_r.predict(u_r)
    (V_e, V_d) = allocation(u_t, u_r)                            mixer (plant.md §1.6) or motion primitives
    plant: T_c / Δt steps at ω = Ω(V) (eq 20)

Allocation ``MIXER``: V_e = sat₃(u_t + u_r), V_d = sat₃(−u_t + u_r), optionally followed by a dead-zone inverse
that maps |V| ∈ (0, 3] onto (V_min, 3] (with V_min ≈ 2.05 V, where the translation speed changes sign,
plant.md T7), so that a small controller output moves the robot slowly forward instead of not at all or
backwards.  Allocation ``PRIMITIVES``: each loop's
output, as a fraction of its limit, asks for a forward speed and a yaw rate; the primitive (a constant voltage
pair with a known steady forward speed and yaw rate, read off the motion map) nearest to that request in
normalised rate space is applied, and held at least ``dwell`` samples.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from .actuator import motor_speed_scalar
from .controller import pid_control, pid_learn
from .identifier import id_observe, id_predict
from .plant import step

__all__ = [
    "LOG_COLUMNS",
    "MIXER",
    "PRIMITIVES",
    "closed_loop_kernel",
    "deadzone_inverse",
    "filter_output",
    "filter_window",
    "filtered_advance",
    "mix",
    "saturate",
]

MIXER = 0
PRIMITIVES = 1

LOG_COLUMNS = (
    "t", "x_d", "x", "phi_d", "phi", "X", "Y", "x_raw", "phi_raw", "e_t", "e_r", "u_t", "u_r", "V_e", "V_d",
    "Kp_t", "Ki_t", "Kd_t", "Kp_r", "Ki_r", "Kd_r", "J_t", "J_r", "y_hat_t", "y_hat_r", "sat_t", "sat_r",
)  # fmt: skip
"""Columns of the closed-loop log, one row per controller sample (see :class:`~stickslip.closed_loop`)."""
_COL = {name: i for i, name in enumerate(LOG_COLUMNS)}
N_LOG = len(LOG_COLUMNS)

# Where a non-finite value was found: (signal, block) codes returned by the kernel.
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
)


@njit(cache=True)
def filtered_advance(s, p, w_e, w_d, n_steps, dt, aux, ring, filt):  # type: ignore[no-untyped-def]
    """Advance ``n_steps`` plant steps, keeping running sums of x (eq 21) and φ for the moving-average filter.

    ``ring`` (L, 2) holds the running sums Σx, Σφ after each of the last L steps; ``filt`` = [head, steps so
    far, Σx, Σφ, window, adaptive, fixed window] (see :meth:`~stickslip.LoopSettings.new_filter`). With
    ``adaptive`` set, the window becomes :func:`filter_window` of the speeds applied here. :func:`filter_output`
    reads the mean over the last ``window`` steps.
    """
    n_ring = ring.shape[0]
    if filt[5] > 0.0:
        filt[4] = filter_window(w_e, w_d, dt, filt[6], n_ring - 1)
    for _ in range(n_steps):
        step(s, p, w_e, w_d, dt, aux)
        head = int(filt[0])
        filt[2] += s[0] * s[14] + s[1] * s[15]
        filt[3] += s[2]
        ring[head, 0] = filt[2]
        ring[head, 1] = filt[3]
        filt[0] = (head + 1) % n_ring
        filt[1] += 1.0


@njit(cache=True)
def filter_output(ring, filt, j):  # type: ignore[no-untyped-def]
    """Mean of signal ``j`` (0: x, 1: φ) over the last ``filt[4]`` steps (all steps so far if fewer)."""
    n_ring = ring.shape[0]
    count = int(filt[1])
    window = min(int(filt[4]), n_ring - 1)
    total = filt[2 + j]
    if count <= window:
        return total / count
    return (total - ring[(int(filt[0]) - 1 - window) % n_ring, j]) / window


@njit(cache=True)
def filter_window(w_e, w_d, dt, fallback, n_max):  # type: ignore[no-untyped-def]
    """Filter window [steps]: one motor period when both motors turn at one speed, else ``fallback`` steps.

    With unequal speeds the force pattern repeats only at the beat period, so no single motor period removes
    the ripple; the fixed window is used then, and when no motor turns.
    """
    w = max(abs(w_e), abs(w_d))
    if w <= 0.0 or abs(abs(w_e) - abs(w_d)) > 1e-9 * w:
        return fallback
    return min(max(1.0, round(2.0 * math.pi / (w * dt))), n_max)


@njit(cache=True)
def saturate(v, lim):  # type: ignore[no-untyped-def]
    """``v`` clipped to [−lim, lim]."""
    return lim if v > lim else (-lim if v < -lim else v)


@njit(cache=True)
def deadzone_inverse(v, lim, v_min):  # type: ignore[no-untyped-def]
    """Map |v| ∈ (0, lim] onto (v_min, lim], skipping the motors' dead and reversing band; 0 stays 0."""
    if v_min <= 0.0 or v == 0.0:
        return v
    a = v_min + (lim - v_min) * abs(v) / lim
    return a if v > 0.0 else -a


@njit(cache=True)
def mix(u_t, u_r, lim, v_min):  # type: ignore[no-untyped-def]
    """The mixer: (V_e, V_d) = (sat(u_t + u_r), sat(−u_t + u_r)), each through the dead-zone inverse."""
    return (
        deadzone_inverse(saturate(u_t + u_r, lim), lim, v_min),
        deadzone_inverse(saturate(-u_t + u_r, lim), lim, v_min),
    )


@njit(cache=True)
def closed_loop_kernel(  # type: ignore[no-untyped-def]
    s, p_before, p_after, k_change, dt, n_sub, x_d, phi_d, ring, filt,
    cfg_t, mem_t, gains_t, W1_t, W2_t, x_t, o1_t, o2_t, adaptive_t, scr_t3, scr_t3b, dW1_t, dW2_t,
    cfg_r, mem_r, gains_r, W1_r, W2_r, x_r, o1_r, o2_r, adaptive_r, scr_r3, scr_r3b, dW1_r, dW2_r,
    icfg_t, imem_t, hu_t, hy_t, iW1_t, iW2_t, z_t, io1_t, io2_t, id1_t, idl_t, idW1_t, idW2_t,
    icfg_r, imem_r, hu_r, hy_r, iW1_r, iW2_r, z_r, io1_r, io2_r, id1_r, idl_r, idW1_r, idW2_r,
    allocation, v_limit, v_min, prims, dwell, log,
):  # fmt: skip
    """Run the closed loop for ``x_d.size`` controller samples; fills ``log`` (n, N_LOG).

    Returns (samples completed, fault code): fault 0 means the run finished; otherwise :data:`FAULTS` names
    the signal and block that became non-finite at the returned sample, and rows before it are valid.
    """
    n = x_d.size
    aux = np.zeros(5)
    jac_t = 0.0
    jac_r = 0.0
    prim = 0
    held = 0
    ts = n_sub * dt
    for k in range(n):
        p = p_before if k < k_change else p_after
        x_raw = s[0] * s[14] + s[1] * s[15]
        phi_raw = s[2]
        xm = filter_output(ring, filt, 0) if filt[1] > 0 else x_raw
        phim = filter_output(ring, filt, 1) if filt[1] > 0 else phi_raw
        if not math.isfinite(xm):
            return k, 1
        if not math.isfinite(phim):
            return k, 2
        e_t = x_d[k] - xm
        e_r = phi_d[k] - phim
        id_observe(icfg_t, imem_t, hu_t, hy_t, iW1_t, iW2_t, z_t, io1_t, io2_t, id1_t, idl_t, idW1_t, idW2_t, xm)
        id_observe(icfg_r, imem_r, hu_r, hy_r, iW1_r, iW2_r, z_r, io1_r, io2_r, id1_r, idl_r, idW1_r, idW2_r, phim)
        if k > 0:
            if adaptive_t:
                pid_learn(cfg_t, mem_t, W1_t, W2_t, x_t, o1_t, o2_t, scr_t3, scr_t3b, dW1_t, dW2_t, e_t, jac_t)
            if adaptive_r:
                pid_learn(cfg_r, mem_r, W1_r, W2_r, x_r, o1_r, o2_r, scr_r3, scr_r3b, dW1_r, dW2_r, e_r, jac_r)
        u_t = pid_control(cfg_t, mem_t, gains_t, W1_t, W2_t, x_t, o1_t, o2_t, adaptive_t, e_t)
        u_r = pid_control(cfg_r, mem_r, gains_r, W1_r, W2_r, x_r, o1_r, o2_r, adaptive_r, e_r)
        if not math.isfinite(u_t):
            return k, 3
        if not math.isfinite(u_r):
            return k, 4
        if not math.isfinite(gains_t[0]):
            return k, 7
        if not math.isfinite(gains_r[0]):
            return k, 8
        yhat_t = id_predict(icfg_t, imem_t, hu_t, hy_t, iW1_t, iW2_t, z_t, io1_t, io2_t, u_t)
        yhat_r = id_predict(icfg_r, imem_r, hu_r, hy_r, iW1_r, iW2_r, z_r, io1_r, io2_r, u_r)
        jac_t = imem_t[1]
        jac_r = imem_r[1]
        if not math.isfinite(jac_t) or not math.isfinite(yhat_t):
            return k, 5
        if not math.isfinite(jac_r) or not math.isfinite(yhat_r):
            return k, 6

        if allocation == MIXER:
            v_e, v_d = mix(u_t, u_r, v_limit, v_min)
        else:
            if held <= 0:
                want_v = u_t / cfg_t[1]
                want_r = u_r / cfg_r[1]
                best = 1e300
                for i in range(prims.shape[0]):
                    dv = prims[i, 2] - want_v
                    dr = prims[i, 3] - want_r
                    cost = dv * dv + dr * dr
                    if cost < best:
                        best = cost
                        prim = i
                held = dwell
            held -= 1
            v_e = prims[prim, 0]
            v_d = prims[prim, 1]

        row = log[k]
        row[0] = k * ts
        row[1] = x_d[k]
        row[2] = xm
        row[3] = phi_d[k]
        row[4] = phim
        row[5] = s[0]
        row[6] = s[1]
        row[7] = x_raw
        row[8] = phi_raw
        row[9] = e_t
        row[10] = e_r
        row[11] = u_t
        row[12] = u_r
        row[13] = v_e
        row[14] = v_d
        row[15] = gains_t[0]
        row[16] = gains_t[1]
        row[17] = gains_t[2]
        row[18] = gains_r[0]
        row[19] = gains_r[1]
        row[20] = gains_r[2]
        row[21] = jac_t
        row[22] = jac_r
        row[23] = yhat_t
        row[24] = yhat_r
        row[25] = mem_t[6]
        row[26] = mem_r[6]

        w_e = motor_speed_scalar(v_e)
        w_d = motor_speed_scalar(v_d)
        filtered_advance(s, p, w_e, w_d, n_sub, dt, aux, ring, filt)
    return n, 0
