"""PID controllers: the paper's neural self-tuning PID (§2-2, eqs 1–16; spec control.md §1) and a fixed-gain PID.

Both share one compiled control law (eq 5) with the same saturation and anti-windup, at the sample period T_c
the closed loop owns (``LoopSettings.ts``; a PID's own ``ts`` acts alone: :mod:`stickslip.control.sampling`):

    e(k) = y_d(k) − y(k),   Σe(k) = Σe(k−1) + e(k) T_c,   Δe(k) = (e(k) − e(k−1)) / T_c
    u(k) = sat(Kp e + Ki Σe + Kd Δe, ±u_limit)

Anti-windup (the paper is silent): conditional integration, Σe is frozen while the last output was saturated and
the error has the sign that drives it further into saturation.

The neural PID computes its gains each sample from an MLP (:mod:`stickslip.control.nn`) fed with the normalised
inputs [e / e_scale, Σe / i_scale, Δe / d_scale]:  K = K_max ⊙ (1 + o2) / 2 ∈ (0, K_max).  It learns online by
gradient descent on E = ½ (e(k+1) / y_scale)² (eq 10), back-propagated through the plant with the identifier's
Jacobian J_m = ∂ŷ(k+1)/∂u(k) (eq 16), through ∂u/∂K = [e, Σe, Δe] and both sigmoids (the full chain rule; eqs 12–15
as printed drop ∂u/∂K and f′). Signals are normalised (ũ = u / u_scale, J̃ = J_m / jacobian_scale), so η is
dimensionless:  ∂E/∂o2_j = −(e(k+1)/y_scale) · J̃ · (term_j / u_scale) · K_max,j / 2. While the output is saturated
∂u/∂K = 0 and the network does not learn; optionally it waits ``learn_after`` samples for the identifier to learn
first.

Safe adaptation (issue 9, item 4; each an option of :class:`NeuralPIDConfig`, all off by default, so the default
and the paper's design are unchanged):

- gain bounds: K = K_min + (K_max − K_min) ⊙ (1 + o2)/2 ∈ [K_min, K_max], with K_min ≥ 0 (e.g. Kp_min > 0 so the
  loop never loses its proportional action); the gradient uses ∂K/∂o2 = (K_max − K_min)/2;
- normalised gradient: ∂E/∂o2 divided by 1 + ‖φ‖², φ_j = J̃ · (term_j / u_scale) · (K_max − K_min)_j / 2, the
  normalised-LMS step that bounds the update whatever the size of the error's regressor;
- leakage (σ-modification): W ← W − η (∂E/∂W + σ (W − W₀)), pulling the weights back to their initial values W₀
  (so the gains drift back to the design's start when the error carries no information);
- dead band: no learning while |e(k+1)| < ``dead_band`` [y] (noise and the ripple left by the filter are not
  learned from);
- gain-rate limit: each gain moves by at most ``gain_rate`` × K_max,j per sample; a gain held by the limit gets
  no gradient that sample (∂K/∂o2 = 0 there).

The law records for each sample the largest gain change as a fraction of K_max (``pid_gain_jump``) and the
largest |o2| (``pid_output_peak``): the issue's safety measures, logged by the closed loop.
"""

from __future__ import annotations

import math
from collections import namedtuple
from dataclasses import dataclass
from typing import Any

import numpy as np
from numba import njit
from numpy.typing import NDArray

from stickslip.common.validation import ParameterError, check_int, check_real
from stickslip.control import nn
from stickslip.control.sampling import pid_period

__all__ = [
    "FixedPID",
    "FixedPIDConfig",
    "NeuralPID",
    "NeuralPIDConfig",
    "PIDBlock",
    "PIDState",
    "pid_block_control",
    "pid_block_learn",
    "pid_gain_jump",
    "pid_limit",
    "pid_output_peak",
    "pid_saturated",
]

# Packed configuration vector of the compiled law.
_TS, _ULIM, _ETA, _ESC, _ISC, _DSC, _KP, _KI, _KD, _YSC, _USC, _JSC, _WARM, _JSIGN = range(14)
_KMIN, _NORM, _LEAK, _DEADB, _RATE = 14, 17, 18, 19, 20  # K_min occupies 14..16 (Kp, Ki, Kd)
N_CFG = 21
# Memory vector.
_EPREV, _INTEG, _DERIV, _E, _URAW, _U, _SAT, _STARTED, _COUNT = range(9)
_HELD, _JUMP, _OPEAK = 9, 12, 13  # _HELD occupies 9..11: gain j held by the rate limit this sample
N_MEM = 14


@njit(cache=True)
def pid_control(cfg, mem, gains, net, adaptive, e):  # type: ignore[no-untyped-def]
    """One sample of the control law for error ``e``; returns the saturated output u. Updates ``mem``/``gains``.

    ``net`` = (W1, W2, x, o1, o2): the network's weights and its pass (input, hidden and output vectors), which
    the neural PID's gains come from (eqs 6–9); unused when not ``adaptive``.
    """
    W1, W2, x, o1, o2 = net
    ts = cfg[_TS]
    deriv = (e - mem[_EPREV]) / ts if mem[_STARTED] > 0.0 else 0.0
    if not (mem[_SAT] > 0.0 and e * mem[_URAW] > 0.0):  # conditional integration (anti-windup)
        mem[_INTEG] += e * ts
    integ = mem[_INTEG]
    if adaptive:
        x[0] = e / cfg[_ESC]
        x[1] = integ / cfg[_ISC]
        x[2] = deriv / cfg[_DSC]
        nn.forward(W1, W2, x, o1, o2, False)
        jump = 0.0
        peak = 0.0
        for j in range(3):
            k_max = cfg[_KP + j]
            k_new = cfg[_KMIN + j] + (k_max - cfg[_KMIN + j]) * 0.5 * (1.0 + o2[j])
            mem[_HELD + j] = 0.0
            if cfg[_RATE] > 0.0:
                step = cfg[_RATE] * k_max
                if k_new > gains[j] + step:
                    k_new = gains[j] + step
                    mem[_HELD + j] = 1.0
                elif k_new < gains[j] - step:
                    k_new = gains[j] - step
                    mem[_HELD + j] = 1.0
            if k_max > 0.0 and mem[_STARTED] > 0.0:
                jump = max(jump, abs(k_new - gains[j]) / k_max)
            peak = max(peak, abs(o2[j]))
            gains[j] = k_new
        mem[_JUMP] = jump
        mem[_OPEAK] = peak
    u_raw = gains[0] * e + gains[1] * integ + gains[2] * deriv
    lim = cfg[_ULIM]
    u = u_raw
    sat = 0.0
    if u > lim:
        u = lim
        sat = 1.0
    elif u < -lim:
        u = -lim
        sat = 1.0
    mem[_EPREV] = e
    mem[_DERIV] = deriv
    mem[_E] = e
    mem[_URAW] = u_raw
    mem[_U] = u
    mem[_SAT] = sat
    mem[_STARTED] = 1.0
    mem[_COUNT] += 1.0
    return u


@njit(cache=True)
def _leak(W, W0, dW, sigma):  # type: ignore[no-untyped-def]
    for a in range(W.shape[0]):
        for b in range(W.shape[1]):
            dW[a, b] += sigma * (W[a, b] - W0[a, b])


@njit(cache=True)
def pid_learn(cfg, mem, net, scratch, w0, e_next, jac):  # type: ignore[no-untyped-def]
    """Gradient step on ½ (e(k+1)/y_scale)² for the last control sample, with plant Jacobian ``jac`` [y/u]
    (eqs 10–16, with the safe-adaptation options of the module docstring).

    ``net`` = (W1, W2, x, o1, o2) as for :func:`pid_control` (updated in place); ``scratch`` = (∂E/∂o2 (3),
    output deltas (3), ∂E/∂W1, ∂E/∂W2) buffers; ``w0`` = (W1_0, W2_0), the initial weights (the leakage's
    target).
    """
    W1, W2, x, o1, o2 = net
    scratch3, delta2, dW1, dW2 = scratch
    W1_0, W2_0 = w0
    if mem[_STARTED] == 0.0 or mem[_SAT] > 0.0 or mem[_COUNT] <= cfg[_WARM]:
        return
    if cfg[_JSIGN] != 0.0 and jac * cfg[_JSIGN] < 0.0:
        return  # the Jacobian contradicts the known sign of the plant gain: do not learn from it
    if abs(e_next) < cfg[_DEADB]:
        return  # inside the dead band: nothing to learn
    jt = jac / cfg[_JSC]  # J̃ = J / jacobian_scale
    g = -(e_next / cfg[_YSC]) * jt  # ∂E/∂ũ with ũ = u / u_scale
    norm = 1.0
    for j in range(3):
        span = cfg[_KP + j] - cfg[_KMIN + j]
        term = mem[_E] if j == 0 else (mem[_INTEG] if j == 1 else mem[_DERIV])
        # ∂E/∂o2_j = ∂E/∂ũ · ∂ũ/∂K_j · ∂K_j/∂o2_j (0 for a gain held by the rate limit); the product in the
        # order of the release before these options, so that results without them stay bit for bit
        held = mem[_HELD + j] > 0.0
        t = term / cfg[_USC]  # ∂ũ/∂K_j
        scratch3[j] = 0.0 if held else g * t * 0.5 * span
        d = 0.0 if held else t * 0.5 * span  # ∂ũ/∂o2_j
        norm += (jt * d) * (jt * d)
    if cfg[_NORM] > 0.0:
        for j in range(3):
            scratch3[j] /= norm
    nn.gradients(W1, W2, x, o1, o2, False, scratch3, delta2, dW1, dW2)
    if cfg[_LEAK] > 0.0:
        _leak(W1, W1_0, dW1, cfg[_LEAK])
        _leak(W2, W2_0, dW2, cfg[_LEAK])
    nn.sgd(W1, dW1, cfg[_ETA])
    nn.sgd(W2, dW2, cfg[_ETA])


PIDBlock = namedtuple("PIDBlock", "cfg mem gains W1 W2 x o1 o2 adaptive d3 delta2 dW1 dW2 W1_0 W2_0")
"""A PID as one record for the compiled loops: packed config, the state arrays (shared with the controller,
so the loop updates its state in place), ``adaptive``, scratch buffers and the initial weights (the leakage's
target). Build it with ``controller.block()``."""


@njit(cache=True)
def pid_block_control(b, e):  # type: ignore[no-untyped-def]
    """:func:`pid_control` on a :data:`PIDBlock`: one sample for error ``e``; returns the saturated u."""
    return pid_control(b.cfg, b.mem, b.gains, (b.W1, b.W2, b.x, b.o1, b.o2), b.adaptive, e)


@njit(cache=True)
def pid_block_learn(b, e_next, jac):  # type: ignore[no-untyped-def]
    """:func:`pid_learn` on a :data:`PIDBlock` (no-op for a fixed PID)."""
    if b.adaptive:
        pid_learn(b.cfg, b.mem, (b.W1, b.W2, b.x, b.o1, b.o2), (b.d3, b.delta2, b.dW1, b.dW2), (b.W1_0, b.W2_0),
                  e_next, jac)  # fmt: skip


@njit(cache=True)
def pid_limit(b):  # type: ignore[no-untyped-def]
    """The output limit u_limit of a :data:`PIDBlock` [u]."""
    return b.cfg[_ULIM]


@njit(cache=True)
def pid_saturated(b):  # type: ignore[no-untyped-def]
    """1.0 if the last output of a :data:`PIDBlock` was saturated, else 0.0."""
    return b.mem[_SAT]


@njit(cache=True)
def pid_gain_jump(b):  # type: ignore[no-untyped-def]
    """The largest |ΔK_j| / K_max,j of the last sample of a :data:`PIDBlock` [1] (0 for a fixed PID)."""
    return b.mem[_JUMP]


@njit(cache=True)
def pid_output_peak(b):  # type: ignore[no-untyped-def]
    """The largest |o2_j| of the network's last output [1]; NaN for a fixed PID (it has no network)."""
    return b.mem[_OPEAK] if b.adaptive else math.nan


@dataclass
class PIDState:
    """Explicit, copyable state of a PID (weights, memory, last gains and the network's last pass).

    Attributes:
        W1, W2: network weights (neural PID; empty for the fixed one).
        mem: [e(k−1), Σe, Δe, e, u_raw, u, saturated, started, samples, 3 × gain held by the rate limit,
            largest |ΔK|/K_max of the last sample, largest |o2| of the last sample].
        gains: last (Kp, Ki, Kd).
        x, o1, o2: the network's last input, hidden and output vectors (needed by the next learning step).
    """

    W1: NDArray[np.float64]
    W2: NDArray[np.float64]
    mem: NDArray[np.float64]
    gains: NDArray[np.float64]
    x: NDArray[np.float64]
    o1: NDArray[np.float64]
    o2: NDArray[np.float64]

    def copy(self) -> PIDState:
        """A deep copy."""
        return PIDState(*(a.copy() for a in self.arrays()))

    def arrays(self) -> tuple[NDArray[np.float64], ...]:
        """The arrays in field order."""
        return (self.W1, self.W2, self.mem, self.gains, self.x, self.o1, self.o2)


@dataclass(frozen=True)
class FixedPIDConfig:
    """Fixed-gain PID with the same law, saturation and anti-windup as the neural one.

    Attributes:
        kp: proportional gain [u/y]; ki: integral gain [u/(y s)]; kd: derivative gain [u s/y] (all ≥ 0).
        ts: sample period T_c [s]; None (default): the loop's, 10 ms alone (:mod:`stickslip.control.sampling`).
        u_limit: output saturation |u| ≤ u_limit [u].
    """

    kp: float
    ki: float
    kd: float
    ts: float | None = None
    u_limit: float = 3.0

    def __post_init__(self) -> None:
        for name in ("kp", "ki", "kd"):
            check_real(f"FixedPIDConfig.{name}", getattr(self, name), low=0.0)
        if self.ts is not None:
            check_real("FixedPIDConfig.ts", self.ts, low=0.0, low_open=True)
        check_real("FixedPIDConfig.u_limit", self.u_limit, low=0.0, low_open=True)

    def packed(self) -> NDArray[np.float64]:
        """Configuration vector of the compiled law (at the PID's own period; a loop sets its own)."""
        cfg = np.ones(N_CFG)
        cfg[_KMIN:] = 0.0  # no gain bounds, no safe-adaptation options: a fixed PID does not learn
        cfg[_TS], cfg[_ULIM], cfg[_ETA] = pid_period("FixedPIDConfig", self.ts), self.u_limit, 0.0
        cfg[_KP], cfg[_KI], cfg[_KD] = self.kp, self.ki, self.kd
        return cfg


@dataclass(frozen=True)
class NeuralPIDConfig:
    """Settings of the neural self-tuning PID (spec control.md §1). Units: y is the controlled output, u the input.

    Attributes:
        kp_max, ki_max, kd_max: gain scales K_max; gains lie in (0, K_max) [u/y, u/(y s), u s/y].
        ts: sample period T_c [s]; None (default): the loop's, 10 ms alone (:mod:`stickslip.control.sampling`).
        u_limit: output saturation [u].
        hidden: hidden neurons H (paper: unstated).
        eta: learning rate η (paper: 0.01).
        e_scale, i_scale, d_scale: normalisation of the inputs e [y], Σe [y s], Δe [y/s].
        y_scale: output scale of the cost E = ½ (e/y_scale)² [y]; u_scale: scale of u in ∂u/∂K [u].
        jacobian_scale: scale of the identifier's Jacobian J_m [y/u]; the learning uses J̃ = J_m / jacobian_scale
            (default y_scale / u_scale, the consistent normalisation). It only sets the step size together with
            η: J_m of a closed-loop-trained identifier can be orders of magnitude below the plant's true gain.
        learn_after: the network learns only after this many samples, so that the identifier has learned
            something before its Jacobian steers the gains (0: from the first sample).
        jacobian_sign: the known sign of the plant gain ∂y/∂u (+1 or −1), or 0 (unknown: use J_m as it
            comes). With a sign, samples whose J_m has the other sign are not learned from.
        init_scale: initial weights uniform in ±init_scale.
        seed: seed of the numpy Generator that draws the initial weights.
        kp_min, ki_min, kd_min: lower gain bounds K_min (0 ≤ K_min < K_max); gains lie in [K_min, K_max].
        normalised: normalised-gradient learning (∂E/∂o2 divided by 1 + ‖φ‖², module docstring).
        leakage: σ of the leakage (σ-modification) towards the initial weights [1] (0: off).
        dead_band: no learning while |e(k+1)| is below this [y] (0: off).
        gain_rate: largest change of each gain per sample, as a fraction of its K_max [1] (0: no limit).
    """

    kp_max: float
    ki_max: float
    kd_max: float
    ts: float | None = None
    u_limit: float = 3.0
    hidden: int = 6
    eta: float = 0.01
    e_scale: float = 1.0
    i_scale: float = 1.0
    d_scale: float = 1.0
    y_scale: float = 1.0
    u_scale: float = 1.0
    jacobian_scale: float | None = None
    learn_after: int = 0
    jacobian_sign: int = 0
    init_scale: float = 0.5
    seed: int = 0
    kp_min: float = 0.0
    ki_min: float = 0.0
    kd_min: float = 0.0
    normalised: bool = False
    leakage: float = 0.0
    dead_band: float = 0.0
    gain_rate: float = 0.0

    def __post_init__(self) -> None:
        for name in ("ts", "jacobian_scale"):  # None: the loop's period, and y_scale / u_scale
            if getattr(self, name) is not None:
                check_real(f"NeuralPIDConfig.{name}", getattr(self, name), low=0.0, low_open=True)
        for name in ("kp_max", "ki_max", "kd_max", "eta"):
            check_real(f"NeuralPIDConfig.{name}", getattr(self, name), low=0.0)
        for name in ("u_limit", "e_scale", "i_scale", "d_scale", "y_scale", "u_scale"):
            check_real(f"NeuralPIDConfig.{name}", getattr(self, name), low=0.0, low_open=True)
        check_real("NeuralPIDConfig.init_scale", self.init_scale, low=0.0, high=10.0)
        check_int("NeuralPIDConfig.hidden", self.hidden, low=1, high=256)
        check_int("NeuralPIDConfig.learn_after", self.learn_after, low=0)
        check_int("NeuralPIDConfig.jacobian_sign", self.jacobian_sign, low=-1, high=1)
        check_int("NeuralPIDConfig.seed", self.seed, low=0)
        for low, high in (("kp_min", "kp_max"), ("ki_min", "ki_max"), ("kd_min", "kd_max")):
            k_max = getattr(self, high)
            check_real(f"NeuralPIDConfig.{low}", getattr(self, low), low=0.0, high=k_max, high_open=k_max > 0)
        if not isinstance(self.normalised, bool):
            raise ParameterError(f"NeuralPIDConfig.normalised = {self.normalised!r}; allowed: True or False")
        check_real("NeuralPIDConfig.leakage", self.leakage, low=0.0, high=1e6)
        check_real("NeuralPIDConfig.dead_band", self.dead_band, low=0.0)
        check_real("NeuralPIDConfig.gain_rate", self.gain_rate, low=0.0, high=1.0)

    def packed(self) -> NDArray[np.float64]:
        """Configuration vector of the compiled law (at the PID's own period; a loop sets its own)."""
        cfg = np.empty(N_CFG)
        cfg[_TS], cfg[_ULIM], cfg[_ETA] = pid_period("NeuralPIDConfig", self.ts), self.u_limit, self.eta
        cfg[_ESC], cfg[_ISC], cfg[_DSC] = self.e_scale, self.i_scale, self.d_scale
        cfg[_KP], cfg[_KI], cfg[_KD] = self.kp_max, self.ki_max, self.kd_max
        cfg[_YSC], cfg[_USC] = self.y_scale, self.u_scale
        cfg[_JSC] = self.y_scale / self.u_scale if self.jacobian_scale is None else self.jacobian_scale
        cfg[_WARM] = self.learn_after
        cfg[_JSIGN] = self.jacobian_sign
        cfg[_KMIN], cfg[_KMIN + 1], cfg[_KMIN + 2] = self.kp_min, self.ki_min, self.kd_min
        cfg[_NORM] = float(self.normalised)
        cfg[_LEAK], cfg[_DEADB], cfg[_RATE] = self.leakage, self.dead_band, self.gain_rate
        return cfg


class _PIDBase:
    adaptive: bool
    config: Any

    def __init__(self) -> None:
        self._cfg = self.config.packed()
        self.state = self.initial_state()
        self._scratch = (np.zeros(3), np.zeros(3), np.zeros_like(self.state.W1), np.zeros_like(self.state.W2))
        self._w0 = (self.state.W1.copy(), self.state.W2.copy())

    def initial_state(self) -> PIDState:  # pragma: no cover - overridden
        raise NotImplementedError

    def reset(self, seed: int | None = None) -> None:
        """Start again from the initial state (neural: weights redrawn from ``seed``, default the config's)."""
        self.state = self.initial_state() if seed is None else self._initial_state_for(seed)
        self._w0 = (self.state.W1.copy(), self.state.W2.copy())

    def _initial_state_for(self, seed: int) -> PIDState:
        return self.initial_state()

    def get_state(self) -> PIDState:
        """A copy of the current state (to save, or to restore later with :meth:`set_state`)."""
        return self.state.copy()

    def set_state(self, state: PIDState) -> None:
        """Restore a state from :meth:`get_state` (copied)."""
        ref = self.initial_state()
        for a, b, name in zip(
            state.arrays(), ref.arrays(), ("W1", "W2", "mem", "gains", "x", "o1", "o2"), strict=True
        ):
            if a.shape != b.shape:
                raise ParameterError(f"state.{name} has shape {a.shape}; this controller needs {b.shape}")
        self.state = state.copy()

    def block(self, ts: float | None = None, name: str = "controller") -> PIDBlock:
        """This controller as a :data:`PIDBlock` for the compiled loops (its arrays are the live state), at its
        own period, or for a loop at period ``ts`` [s] (:meth:`period_for`; ``name`` names it in errors)."""
        s, cfg = self.state, self._cfg
        period = cfg[_TS] if ts is None else self.period_for(ts, name)
        if period != cfg[_TS]:
            cfg = cfg.copy()  # the loop's period in this block only: on its own the PID keeps its own
            cfg[_TS] = period
        return PIDBlock(cfg, s.mem, s.gains, s.W1, s.W2, s.x, s.o1, s.o2, self.adaptive, *self._scratch, *self._w0)

    @property
    def ts(self) -> float:
        """The sample period T_c [s] this controller runs at on its own: its config's ``ts``, or 10 ms
        (:data:`~stickslip.control.sampling.TS`) when that is None. In a loop it runs at the loop's."""
        return float(self._cfg[_TS])

    def period_for(self, loop_ts: float, name: str = "controller") -> float:
        """The period [s] this controller runs at in a loop at ``loop_ts`` [s]: the loop's; refused (with a
        :class:`~stickslip.ParameterError` naming ``name`` and both periods) when its config's ``ts`` differs."""
        return pid_period(name, self.config.ts, loop_ts)

    @property
    def gains(self) -> tuple[float, float, float]:
        """The last (Kp, Ki, Kd)."""
        g = self.state.gains
        return float(g[0]), float(g[1]), float(g[2])

    def control(self, e: float) -> float:
        """One control sample for error ``e`` = y_d − y; returns u (saturated)."""
        return float(pid_block_control(self.block(), float(e)))

    def learn(self, e_next: float, jacobian: float) -> None:
        """Learning step after the plant answered the last u with error ``e_next`` (no-op for a fixed PID)."""
        pid_block_learn(self.block(), float(e_next), float(jacobian))


class FixedPID(_PIDBase):
    """Fixed-gain PID (eq 5 with constant gains), same saturation and anti-windup as :class:`NeuralPID`."""

    adaptive = False

    def __init__(self, config: FixedPIDConfig) -> None:
        if not isinstance(config, FixedPIDConfig):
            raise ParameterError(f"config must be a FixedPIDConfig, got {type(config).__name__}")
        self.config = config
        super().__init__()

    def initial_state(self) -> PIDState:
        """Zero memory, the configured gains, no network."""
        e = np.zeros((0, 0))
        c = self.config
        return PIDState(
            e, e.copy(), np.zeros(N_MEM), np.array([c.kp, c.ki, c.kd]), np.zeros(3), np.zeros(1), np.zeros(3)
        )


class NeuralPID(_PIDBase):
    """The paper's neural self-tuning PID (one per loop). Seeded: the same seed gives the same run, bit for bit.

    Use :meth:`control` each sample, then :meth:`learn` once the plant's answer is known; or hand it to
    :func:`stickslip.run_siso` or the robot's closed loop, which do this in the right order.
    """

    adaptive = True

    def __init__(self, config: NeuralPIDConfig) -> None:
        if not isinstance(config, NeuralPIDConfig):
            raise ParameterError(f"config must be a NeuralPIDConfig, got {type(config).__name__}")
        self.config = config
        super().__init__()

    def initial_state(self) -> PIDState:
        """Weights drawn from the config's seed, zero memory."""
        return self._initial_state_for(self.config.seed)

    def _initial_state_for(self, seed: int) -> PIDState:
        c = self.config
        W1, W2 = nn.init_weights(np.random.default_rng(seed), 3, c.hidden, 3, c.init_scale)
        state = PIDState(W1, W2, np.zeros(N_MEM), np.zeros(3), np.zeros(3), np.zeros(c.hidden), np.zeros(3))
        nn.forward(W1, W2, state.x, state.o1, state.o2, False)
        k_min = np.array([c.kp_min, c.ki_min, c.kd_min])
        state.gains[:] = k_min + (np.array([c.kp_max, c.ki_max, c.kd_max]) - k_min) * 0.5 * (1.0 + state.o2)
        return state
