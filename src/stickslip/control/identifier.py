"""The online neural identifier (paper §2-2, eq 16; spec control.md §2).

A one-hidden-layer MLP (bipolar sigmoid hidden layer, linear output) runs in parallel with the plant and learns
sample by sample, by gradient descent on ½ ((y(k+1) − ŷ(k+1)) / out_scale)², to predict the next output

    ŷ(k+1) = N(u(k), …, u(k−n_u+1), Y(k), …, Y(k−n_y+1))

with inputs normalised by ``u_scale`` and Y = y / y_scale (``residual=False``), or, for integrating plants such
as the robot's position, ŷ(k+1) = y(k) + dy_scale · N(…) with Y(j) = (y(j) − y(j−1)) / dy_scale
(``residual=True``). Its Jacobian J_m(k) = ∂ŷ(k+1)/∂u(k) comes from the chain rule through the network every
sample and feeds the controller's learning (eq 16).

Other estimators of the plant gain (:mod:`stickslip.control.estimators`: compact-form MFAC, RLS with forgetting
projected onto the known sign) run in the same record, chosen by ``estimator`` (``neural`` | ``mfac`` | ``rls``);
the compiled functions below dispatch on its kind code, so the loops that call them do not change.

Shape as an estimator: the config holds settings only; learning happens in :meth:`NeuralIdentifier.observe`;
learned quantities end in ``_``; asking for a prediction before the first sample raises a clear error.
"""

from __future__ import annotations

from collections import namedtuple
from dataclasses import dataclass

import numpy as np
from numba import njit
from numpy.typing import ArrayLike, NDArray

from stickslip.common.validation import ParameterError, check_int, check_real
from stickslip.control import nn
from stickslip.control.estimators import (
    C_FLOOR,
    C_KIND,
    ESTIMATORS,
    M_PHI,
    M_RESETS,
    M_TH0,
    M_TH1,
    M_THY,
    M_U1,
    M_U2,
    N_EST_CFG,
    N_EST_MEM,
    GainEstimatorConfig,
    est_init,
    estimator_code,
    mfac_update,
    rls_project,
    rls_update,
)

__all__ = [
    "IdentifierBlock",
    "IdentifierState",
    "NeuralIdentifier",
    "NeuralIdentifierConfig",
    "NotFittedError",
    "id_block_jacobian",
    "id_block_observe",
    "id_block_predict",
]

_ETA, _USC, _YSC, _DYSC, _RESID, _NU, _NY = range(7)
N_CFG = 7 + N_EST_CFG
_YHAT, _JAC, _STARTED, _NSEEN, _ERR = range(5)
N_MEM = 5 + N_EST_MEM
NEURAL, MFAC, RLS = range(3)


class NotFittedError(RuntimeError):
    """The identifier was asked for a prediction before it observed any sample."""


@njit(cache=True)
def _inputs(cfg, hist_u, hist_y, z):  # type: ignore[no-untyped-def]
    n_u = int(cfg[_NU])
    n_y = int(cfg[_NY])
    for i in range(n_u):
        z[i] = hist_u[i] / cfg[_USC]
    for i in range(n_y):
        if cfg[_RESID] > 0.0:
            z[n_u + i] = (hist_y[i] - hist_y[i + 1]) / cfg[_DYSC]
        else:
            z[n_u + i] = hist_y[i] / cfg[_YSC]


@njit(cache=True)
def id_observe(cfg, mem, hist_u, hist_y, net, scratch, y):  # type: ignore[no-untyped-def]
    """Take the plant's output ``y`` = y(k): learn from the prediction made at k−1, then shift it into history.

    ``net`` = (W1, W2, z, o1, o2): the network's weights and its last pass (input, hidden, output), as for
    :func:`id_predict`; ``scratch`` = (output error (1), output delta (1), ∂E/∂W1, ∂E/∂W2) buffers.
    """
    W1, W2, z, o1, o2 = net
    d1, delta, dW1, dW2 = scratch
    if mem[_STARTED] > 0.0:
        resid = cfg[_RESID] > 0.0
        out_scale = cfg[_DYSC] if resid else cfg[_YSC]
        err = mem[_YHAT] - y
        mem[_ERR] = err
        kind = int(cfg[C_KIND])
        if kind == NEURAL:
            d1[0] = err / out_scale
            nn.gradients(W1, W2, z, o1, o2, True, d1, delta, dW1, dW2)
            nn.sgd(W1, dW1, cfg[_ETA])
            nn.sgd(W2, dW2, cfg[_ETA])
        elif kind == MFAC:  # Δ of the level, or of the increment when residual
            dy = (y - hist_y[0]) - (hist_y[0] - hist_y[1]) if resid else y - hist_y[0]
            mfac_update(cfg, mem, dy)
        else:  # RLS on Δy(k) (residual) or y(k), regressors from sample k−1
            target = (y - hist_y[0]) / cfg[_DYSC] if resid else y / cfg[_YSC]
            rls_update(cfg, mem, target, mem[M_U1] / cfg[_USC], hist_y[0] / cfg[_YSC], 2 if resid else 3)
            rls_project(cfg, mem, cfg[C_FLOOR] * cfg[_USC] / out_scale)
        for i in range(hist_y.shape[0] - 1, 0, -1):
            hist_y[i] = hist_y[i - 1]
        hist_y[0] = y
    else:
        for i in range(hist_y.shape[0]):
            hist_y[i] = y  # no motion before the first sample
    mem[_NSEEN] += 1.0


@njit(cache=True)
def id_predict(cfg, mem, hist_u, hist_y, net, u):  # type: ignore[no-untyped-def]
    """Given u(k), predict ŷ(k+1) and J_m(k) = ∂ŷ(k+1)/∂u(k) (into ``mem``); returns ŷ(k+1).

    ``net`` = (W1, W2, z, o1, o2): the network's weights and the vectors of its pass, filled here.
    """
    W1, W2, z, o1, o2 = net
    for i in range(hist_u.shape[0] - 1, 0, -1):
        hist_u[i] = hist_u[i - 1]
    hist_u[0] = u
    kind = int(cfg[C_KIND])
    if kind != NEURAL:
        resid = cfg[_RESID] > 0.0
        base = hist_y[0] + (hist_y[0] - hist_y[1] if resid else 0.0)
        if kind == MFAC:
            jac = mem[M_PHI]
            yhat = base + jac * (u - mem[M_U1])
        else:
            out_scale = cfg[_DYSC] if resid else cfg[_YSC]
            jac = mem[M_TH1] * out_scale / cfg[_USC]
            pred = mem[M_TH1] * u / cfg[_USC] + mem[M_TH0]
            if resid:
                yhat = hist_y[0] + out_scale * pred
            else:
                yhat = out_scale * (pred + mem[M_THY] * hist_y[0] / cfg[_YSC])
        mem[M_U2] = mem[M_U1]
        mem[M_U1] = u
        mem[_YHAT] = yhat
        mem[_JAC] = jac
        mem[_STARTED] = 1.0
        return yhat
    mem[M_U2] = mem[M_U1]
    mem[M_U1] = u
    _inputs(cfg, hist_u, hist_y, z)
    nn.forward(W1, W2, z, o1, o2, True)
    if cfg[_RESID] > 0.0:
        yhat = hist_y[0] + cfg[_DYSC] * o2[0]
        jac = cfg[_DYSC] * nn.input_gradient(W1, W2, o1, o2, True, 0, 0) / cfg[_USC]
    else:
        yhat = cfg[_YSC] * o2[0]
        jac = cfg[_YSC] * nn.input_gradient(W1, W2, o1, o2, True, 0, 0) / cfg[_USC]
    mem[_YHAT] = yhat
    mem[_JAC] = jac
    mem[_STARTED] = 1.0
    return yhat


IdentifierBlock = namedtuple("IdentifierBlock", "cfg mem hist_u hist_y W1 W2 z o1 o2 d1 delta dW1 dW2")
"""An identifier as one record for the compiled loops (its arrays are the live state); ``identifier.block()``."""


@njit(cache=True)
def id_block_observe(b, y):  # type: ignore[no-untyped-def]
    """:func:`id_observe` on an :data:`IdentifierBlock`."""
    id_observe(b.cfg, b.mem, b.hist_u, b.hist_y, (b.W1, b.W2, b.z, b.o1, b.o2), (b.d1, b.delta, b.dW1, b.dW2), y)


@njit(cache=True)
def id_block_predict(b, u):  # type: ignore[no-untyped-def]
    """:func:`id_predict` on an :data:`IdentifierBlock`; returns ŷ(k+1)."""
    return id_predict(b.cfg, b.mem, b.hist_u, b.hist_y, (b.W1, b.W2, b.z, b.o1, b.o2), u)


@njit(cache=True)
def id_block_jacobian(b):  # type: ignore[no-untyped-def]
    """J_m(k) = ∂ŷ(k+1)/∂u(k) of the last prediction of an :data:`IdentifierBlock` [y/u]."""
    return b.mem[_JAC]


@dataclass(frozen=True)
class NeuralIdentifierConfig:
    """Settings of the neural identifier (spec control.md §2).

    Attributes:
        n_u: lags of the input u in the network's input (≥ 1; the first is u(k)).
        n_y: lags of the output (levels, or increments when ``residual``) (≥ 1).
        hidden: hidden neurons.
        eta: learning rate.
        u_scale: input normalisation [u]; y_scale: output-level normalisation [y].
        residual: predict the increment y(k+1) − y(k) (for integrating plants) instead of the level.
        dy_scale: increment normalisation [y] (used when ``residual``).
        init_scale: initial weights uniform in ±init_scale.
        seed: seed of the numpy Generator that draws the initial weights.
        estimator: ``"neural"`` (this network, the paper's), ``"mfac"`` or ``"rls"``
            (:mod:`stickslip.control.estimators`; they use ``u_scale``, ``y_scale``, ``dy_scale`` and ``residual``
            too, not the network).
        gain: the MFAC/RLS settings (None: :class:`~stickslip.control.estimators.GainEstimatorConfig` defaults).
    """

    n_u: int = 2
    n_y: int = 2
    hidden: int = 8
    eta: float = 0.05
    u_scale: float = 1.0
    y_scale: float = 1.0
    residual: bool = False
    dy_scale: float = 1.0
    init_scale: float = 0.3
    seed: int = 0
    estimator: str = "neural"
    gain: GainEstimatorConfig | None = None

    def __post_init__(self) -> None:
        if not isinstance(self.estimator, str) or self.estimator not in ESTIMATORS:
            raise ParameterError(f"estimator = {self.estimator!r}; allowed: {', '.join(ESTIMATORS)}")
        if self.gain is not None and not isinstance(self.gain, GainEstimatorConfig):
            raise ParameterError(f"NeuralIdentifierConfig.gain must be a GainEstimatorConfig, got {self.gain!r}")
        check_int("NeuralIdentifierConfig.n_u", self.n_u, low=1, high=64)
        check_int("NeuralIdentifierConfig.n_y", self.n_y, low=1, high=64)
        check_int("NeuralIdentifierConfig.hidden", self.hidden, low=1, high=256)
        check_int("NeuralIdentifierConfig.seed", self.seed, low=0)
        check_real("NeuralIdentifierConfig.eta", self.eta, low=0.0)
        for name in ("u_scale", "y_scale", "dy_scale"):
            check_real(f"NeuralIdentifierConfig.{name}", getattr(self, name), low=0.0, low_open=True)
        check_real("NeuralIdentifierConfig.init_scale", self.init_scale, low=0.0, high=10.0)
        if not isinstance(self.residual, bool):
            raise ParameterError(f"NeuralIdentifierConfig.residual = {self.residual!r}; allowed: True or False")

    def packed(self) -> NDArray[np.float64]:
        """Configuration vector of the compiled kernels."""
        gain = GainEstimatorConfig() if self.gain is None else self.gain
        return np.array(
            [self.eta, self.u_scale, self.y_scale, self.dy_scale, float(self.residual), self.n_u, self.n_y,
             *gain.packed(estimator_code(self.estimator))],
            dtype=np.float64,
        )  # fmt: skip


@dataclass
class IdentifierState:
    """Explicit, copyable state: weights, input/output history, last prediction and Jacobian, scratch of the pass.

    ``mem`` = [ŷ(k+1), J_m(k), started, samples seen, last prediction error ŷ(k) − y(k), then the MFAC/RLS state
    (:mod:`stickslip.control.estimators`: φ̂, φ̂(1), u(k−1), u(k−2), resets, θ₁, θ₀, θ_y, P)].
    """

    W1: NDArray[np.float64]
    W2: NDArray[np.float64]
    mem: NDArray[np.float64]
    hist_u: NDArray[np.float64]
    hist_y: NDArray[np.float64]
    z: NDArray[np.float64]
    o1: NDArray[np.float64]
    o2: NDArray[np.float64]

    def arrays(self) -> tuple[NDArray[np.float64], ...]:
        """The arrays in field order."""
        return (self.W1, self.W2, self.mem, self.hist_u, self.hist_y, self.z, self.o1, self.o2)

    def copy(self) -> IdentifierState:
        """A deep copy."""
        return IdentifierState(*(a.copy() for a in self.arrays()))


class NeuralIdentifier:
    """Online neural model of a SISO plant, and its Jacobian ∂ŷ(k+1)/∂u(k) (eq 16).

    Each sample: :meth:`observe` (y(k), learns from the last prediction), then :meth:`predict` (u(k) → ŷ(k+1),
    also sets :attr:`jacobian_`).
    """

    def __init__(self, config: NeuralIdentifierConfig | None = None) -> None:
        config = NeuralIdentifierConfig() if config is None else config
        if not isinstance(config, NeuralIdentifierConfig):
            raise ParameterError(f"config must be a NeuralIdentifierConfig, got {type(config).__name__}")
        self.config = config
        self._cfg = config.packed()
        self.reset()

    def reset(self, seed: int | None = None) -> None:
        """Forget everything: weights redrawn from ``seed`` (default: the config's), history cleared."""
        c = self.config
        rng = np.random.default_rng(c.seed if seed is None else seed)
        n_in = c.n_u + c.n_y
        W1, W2 = nn.init_weights(rng, n_in, c.hidden, 1, c.init_scale)
        self.state = IdentifierState(
            W1,
            W2,
            np.zeros(N_MEM),
            np.zeros(c.n_u),
            np.zeros(c.n_y + 1),
            np.zeros(n_in),
            np.zeros(c.hidden),
            np.zeros(1),
        )
        est_init(self._cfg, self.state.mem, c.dy_scale if c.residual else c.y_scale)
        self._scratch = (np.zeros(1), np.zeros(1), np.zeros_like(W1), np.zeros_like(W2))

    def block(self) -> IdentifierBlock:
        """This identifier as an :data:`IdentifierBlock` for the compiled loops (its arrays are the live state)."""
        s = self.state
        return IdentifierBlock(self._cfg, s.mem, s.hist_u, s.hist_y, s.W1, s.W2, s.z, s.o1, s.o2, *self._scratch)

    def get_state(self) -> IdentifierState:
        """A copy of the current state."""
        return self.state.copy()

    def set_state(self, state: IdentifierState) -> None:
        """Restore a state from :meth:`get_state` (copied)."""
        for a, b in zip(state.arrays(), self.state.arrays(), strict=True):
            if a.shape != b.shape:
                raise ParameterError(f"state arrays have shapes that do not fit this identifier ({a.shape})")
        self.state = state.copy()

    def observe(self, y: float) -> None:
        """Take y(k): learn from the prediction ŷ(k) made last sample, then keep y(k) in the history."""
        id_block_observe(self.block(), float(y))

    def predict(self, u: float) -> float:
        """Given u(k), return ŷ(k+1); also sets :attr:`jacobian_` = ∂ŷ(k+1)/∂u(k)."""
        if self.state.mem[_NSEEN] == 0.0:
            raise NotFittedError("NeuralIdentifier.predict called before observe(y): no plant output seen yet")
        return float(id_block_predict(self.block(), float(u)))

    @property
    def jacobian_(self) -> float:
        """J_m(k) = ∂ŷ(k+1)/∂u(k) of the last prediction [y/u]."""
        self._check_started()
        return float(self.state.mem[_JAC])

    @property
    def prediction_(self) -> float:
        """The last prediction ŷ(k+1) [y]."""
        self._check_started()
        return float(self.state.mem[_YHAT])

    @property
    def resets_(self) -> int:
        """How many times the MFAC reset rule has set φ̂ back to φ̂(1) (0 for the other estimators)."""
        return int(self.state.mem[M_RESETS])

    def _check_started(self) -> None:
        if self.state.mem[_STARTED] == 0.0:
            raise NotFittedError("the identifier has made no prediction yet: call observe(y) then predict(u)")

    def free_run(self, u: ArrayLike, y0: float) -> NDArray[np.float64]:
        """Simulate the learned model on inputs ``u`` from output ``y0``, feeding back its own predictions.

        Does not learn and leaves the identifier's state untouched. Returns ŷ(1..n) for u(0..n−1).
        """
        saved = self.get_state()
        try:
            u = np.asarray(u, dtype=np.float64)
            s = self.state
            s.hist_u[:] = 0.0
            s.hist_y[:] = y0
            out = np.empty(u.size)
            for k in range(u.size):
                out[k] = id_predict(self._cfg, s.mem, s.hist_u, s.hist_y, (s.W1, s.W2, s.z, s.o1, s.o2), u[k])
                s.hist_y[1:] = s.hist_y[:-1].copy()
                s.hist_y[0] = out[k]
            return out
        finally:
            self.state = saved
