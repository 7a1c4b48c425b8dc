"""PID controllers: the paper's neural self-tuning PID (§2-2, eqs 1–16; spec control.md §1) and a fixed-gain PID.

Both share one compiled control law (eq 5) with the same saturation and anti-windup:

    e(k) = y_d(k) − y(k),   Σe(k) = Σe(k−1) + e(k) T_c,   Δe(k) = (e(k) − e(k−1)) / T_c
    u(k) = sat(Kp e + Ki Σe + Kd Δe, ±u_limit)

Anti-windup (the paper is silent): conditional integration, Σe is frozen while the last output was saturated and
the error has the sign that drives it further into saturation.

The neural PID computes its gains each sample from an MLP (:mod:`stickslip.nn`) fed with the normalised inputs
[e / e_scale, Σe / i_scale, Δe / d_scale]:  K = K_max ⊙ (1 + o2) / 2 ∈ (0, K_max).  It learns online by gradient
descent on E = ½ (e(k+1) / y_scale)² (eq 10), back-propagated through the plant with the identifier's Jacobian
J_m = ∂ŷ(k+1)/∂u(k) (eq 16), through ∂u/∂K = [e, Σe, Δe] and both sigmoids (the full chain rule; eqs 12–15 as
printed drop ∂u/∂K and f′). Signals are normalised (ũ = u / u_scale, J̃ = J_m / jacobian_scale), so η is
dimensionless:  ∂E/∂o2_j = −(e(k+1)/y_scale) · J̃ · (term_j / u_scale) · K_max,j / 2.
While the output is saturated ∂u/∂K = 0 and the network does not learn; optionally it waits ``learn_after``
samples for the identifier to learn first.
"""

from __future__ import annotations

from collections import namedtuple
from dataclasses import dataclass
from typing import Any

import numpy as np
from numba import njit
from numpy.typing import NDArray

from . import nn
from .validation import ParameterError, check_int, check_real

__all__ = [
    "FixedPID",
    "FixedPIDConfig",
    "NeuralPID",
    "NeuralPIDConfig",
    "PIDBlock",
    "PIDState",
    "pid_block_control",
    "pid_block_learn",
    "pid_limit",
    "pid_saturated",
]

# Packed configuration vector of the compiled law.
_TS, _ULIM, _ETA, _ESC, _ISC, _DSC, _KP, _KI, _KD, _YSC, _USC, _JSC, _WARM, _JSIGN = range(14)
N_CFG = 14
# Memory vector.
_EPREV, _INTEG, _DERIV, _E, _URAW, _U, _SAT, _STARTED, _COUNT = range(9)
N_MEM = 9


@njit(cache=True)
def pid_control(cfg, mem, gains, W1, W2, x, o1, o2, adaptive, e):  # type: ignore[no-untyped-def]
    """One sample of the control law for error ``e``; returns the saturated output u. Updates ``mem``/``gains``."""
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
        for j in range(3):
            gains[j] = cfg[_KP + j] * 0.5 * (1.0 + o2[j])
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
def pid_learn(cfg, mem, W1, W2, x, o1, o2, scratch3, delta2, dW1, dW2, e_next, jac):  # type: ignore[no-untyped-def]
    """Gradient step on ½ (e(k+1)/y_scale)² for the last control sample, with plant Jacobian ``jac`` [y/u]."""
    if mem[_STARTED] == 0.0 or mem[_SAT] > 0.0 or mem[_COUNT] <= cfg[_WARM]:
        return
    if cfg[_JSIGN] != 0.0 and jac * cfg[_JSIGN] < 0.0:
        return  # the Jacobian contradicts the known sign of the plant gain: do not learn from it
    g = -(e_next / cfg[_YSC]) * (jac / cfg[_JSC])  # ∂E/∂ũ with ũ = u / u_scale and J̃ = J / jacobian_scale
    terms0 = mem[_E]
    terms1 = mem[_INTEG]
    terms2 = mem[_DERIV]
    scratch3[0] = g * (terms0 / cfg[_USC]) * 0.5 * cfg[_KP]  # ∂E/∂o2_j = ∂E/∂ũ · ∂ũ/∂K_j · ∂K_j/∂o2_j
    scratch3[1] = g * (terms1 / cfg[_USC]) * 0.5 * cfg[_KI]
    scratch3[2] = g * (terms2 / cfg[_USC]) * 0.5 * cfg[_KD]
    nn.gradients(W1, W2, x, o1, o2, False, scratch3, delta2, dW1, dW2)
    nn.sgd(W1, dW1, cfg[_ETA])
    nn.sgd(W2, dW2, cfg[_ETA])


PIDBlock = namedtuple("PIDBlock", "cfg mem gains W1 W2 x o1 o2 adaptive d3 delta2 dW1 dW2")
"""A PID as one record for the compiled loops: packed config, the state arrays (shared with the controller,
so the loop updates its state in place), ``adaptive`` and scratch buffers. Build it with ``controller.block()``."""


@njit(cache=True)
def pid_block_control(b, e):  # type: ignore[no-untyped-def]
    """:func:`pid_control` on a :data:`PIDBlock`: one sample for error ``e``; returns the saturated u."""
    return pid_control(b.cfg, b.mem, b.gains, b.W1, b.W2, b.x, b.o1, b.o2, b.adaptive, e)


@njit(cache=True)
def pid_block_learn(b, e_next, jac):  # type: ignore[no-untyped-def]
    """:func:`pid_learn` on a :data:`PIDBlock` (no-op for a fixed PID)."""
    if b.adaptive:
        pid_learn(b.cfg, b.mem, b.W1, b.W2, b.x, b.o1, b.o2, b.d3, b.delta2, b.dW1, b.dW2, e_next, jac)


@njit(cache=True)
def pid_limit(b):  # type: ignore[no-untyped-def]
    """The output limit u_limit of a :data:`PIDBlock` [u]."""
    return b.cfg[_ULIM]


@njit(cache=True)
def pid_saturated(b):  # type: ignore[no-untyped-def]
    """1.0 if the last output of a :data:`PIDBlock` was saturated, else 0.0."""
    return b.mem[_SAT]


@dataclass
class PIDState:
    """Explicit, copyable state of a PID (weights, memory, last gains and the network's last pass).

    Attributes:
        W1, W2: network weights (neural PID; empty for the fixed one).
        mem: [e(k−1), Σe, Δe, e, u_raw, u, saturated, started, samples].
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
        ts: sample period T_c [s]; u_limit: output saturation |u| ≤ u_limit [u].
    """

    kp: float
    ki: float
    kd: float
    ts: float = 1e-3
    u_limit: float = 3.0

    def __post_init__(self) -> None:
        for name in ("kp", "ki", "kd"):
            check_real(f"FixedPIDConfig.{name}", getattr(self, name), low=0.0)
        check_real("FixedPIDConfig.ts", self.ts, low=0.0, low_open=True)
        check_real("FixedPIDConfig.u_limit", self.u_limit, low=0.0, low_open=True)

    def packed(self) -> NDArray[np.float64]:
        """Configuration vector of the compiled law."""
        cfg = np.ones(N_CFG)
        cfg[_TS], cfg[_ULIM], cfg[_ETA] = self.ts, self.u_limit, 0.0
        cfg[_KP], cfg[_KI], cfg[_KD] = self.kp, self.ki, self.kd
        return cfg


@dataclass(frozen=True)
class NeuralPIDConfig:
    """Settings of the neural self-tuning PID (spec control.md §1). Units: y is the controlled output, u the input.

    Attributes:
        kp_max, ki_max, kd_max: gain scales K_max; gains lie in (0, K_max) [u/y, u/(y s), u s/y].
        ts: sample period T_c [s].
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
    """

    kp_max: float
    ki_max: float
    kd_max: float
    ts: float = 1e-3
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

    def __post_init__(self) -> None:
        if self.jacobian_scale is not None:
            check_real("NeuralPIDConfig.jacobian_scale", self.jacobian_scale, low=0.0, low_open=True)
        for name in ("kp_max", "ki_max", "kd_max", "eta"):
            check_real(f"NeuralPIDConfig.{name}", getattr(self, name), low=0.0)
        for name in ("ts", "u_limit", "e_scale", "i_scale", "d_scale", "y_scale", "u_scale"):
            check_real(f"NeuralPIDConfig.{name}", getattr(self, name), low=0.0, low_open=True)
        check_real("NeuralPIDConfig.init_scale", self.init_scale, low=0.0, high=10.0)
        check_int("NeuralPIDConfig.hidden", self.hidden, low=1, high=256)
        check_int("NeuralPIDConfig.learn_after", self.learn_after, low=0)
        check_int("NeuralPIDConfig.jacobian_sign", self.jacobian_sign, low=-1, high=1)
        check_int("NeuralPIDConfig.seed", self.seed, low=0)

    def packed(self) -> NDArray[np.float64]:
        """Configuration vector of the compiled law."""
        cfg = np.empty(N_CFG)
        cfg[_TS], cfg[_ULIM], cfg[_ETA] = self.ts, self.u_limit, self.eta
        cfg[_ESC], cfg[_ISC], cfg[_DSC] = self.e_scale, self.i_scale, self.d_scale
        cfg[_KP], cfg[_KI], cfg[_KD] = self.kp_max, self.ki_max, self.kd_max
        cfg[_YSC], cfg[_USC] = self.y_scale, self.u_scale
        cfg[_JSC] = self.y_scale / self.u_scale if self.jacobian_scale is None else self.jacobian_scale
        cfg[_WARM] = self.learn_after
        cfg[_JSIGN] = self.jacobian_sign
        return cfg


class _PIDBase:
    adaptive: bool
    config: Any

    def __init__(self) -> None:
        self._cfg = self.config.packed()
        self.state = self.initial_state()
        self._scratch = (np.zeros(3), np.zeros(3), np.zeros_like(self.state.W1), np.zeros_like(self.state.W2))

    def initial_state(self) -> PIDState:  # pragma: no cover - overridden
        raise NotImplementedError

    def reset(self, seed: int | None = None) -> None:
        """Start again from the initial state (neural: weights redrawn from ``seed``, default the config's)."""
        self.state = self.initial_state() if seed is None else self._initial_state_for(seed)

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

    def block(self) -> PIDBlock:
        """This controller as a :data:`PIDBlock` for the compiled loops (its arrays are the live state)."""
        s = self.state
        return PIDBlock(self._cfg, s.mem, s.gains, s.W1, s.W2, s.x, s.o1, s.o2, self.adaptive, *self._scratch)

    @property
    def ts(self) -> float:
        """The sample period T_c [s] this controller was built for."""
        return float(self.config.ts)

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
        state.gains[:] = np.array([c.kp_max, c.ki_max, c.kd_max]) * 0.5 * (1.0 + state.o2)
        return state
