"""Estimators of the plant gain beside the paper's neural identifier: compact-form MFAC and RLS (issue 9, item 3).

Both run inside an :data:`~stickslip.control.identifier.IdentifierBlock` (the record the compiled loops already
pass around; the kind code sits in its ``cfg``), so the closed-loop kernel and
:func:`~stickslip.control.siso.run_siso` use them unchanged: each sample ``observe(y(k))`` learns,
``predict(u(k))`` returns ŷ(k+1) and sets the Jacobian J(k) = ∂ŷ(k+1)/∂u(k) [y/u] that the controller's learning
uses in place of the network's (eq 16).

Output. With ``residual=False`` the estimators model the output level y; with ``residual=True`` (integrating
plants, the robot's position) they model its increment v(k) = y(k) − y(k−1), whose response to u has one sign:
for x̄ the meaningful gain is that of u(k) on Δx̄(k+1) [m/V], the one-sample speed gain.

MFAC, compact-form dynamic linearisation (Hou & Jin): the output change is Δy(k+1) = φ(k) Δu(k) with a
pseudo-partial derivative φ [y/u] estimated by

    φ̂(k) = φ̂(k−1) + η Δu(k−1) / (μ + Δu(k−1)²) · (Δy(k) − φ̂(k−1) Δu(k−1)),

reset to φ̂(1) (the initial value, whose sign is the plant's known sign) when |φ̂(k)| ≤ ε_φ, |Δu(k−1)| ≤ ε_u or
sign φ̂(k) ≠ sign φ̂(1). Prediction ŷ(k+1) = y(k) + φ̂ Δu(k) (residual: ŷ(k+1) = y(k) + v(k) + φ̂ Δu(k), with
Δy the change of the increment), J = φ̂. Units: η dimensionless, μ [u²], ε_φ [y/u], ε_u [u].

RLS with forgetting λ on normalised signals ũ = u / u_scale and the output normalised by ``out_scale``
(``dy_scale`` when residual, else ``y_scale``):

    residual:  Δy(k+1) / dy_scale = θ₁ ũ(k) + θ₀                  (θ₁: the speed gain; θ₀: drift/offset)
    level:     y(k+1) / y_scale   = θ₁ ũ(k) + θ_y y(k) / y_scale + θ₀

After each update θ₁ is projected onto the known sign with a floor (s θ₁ ≥ floor, s = ±1; s = 0: no
projection), and the covariance P (dimensionless) is bounded: whenever trace P exceeds ``p_max`` it is scaled
back to ``p_max`` (forgetting without excitation would otherwise let P grow as λ^−k: wind-up). J = θ₁ ·
out_scale / u_scale [y/u].
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from numba import njit

from stickslip.common.validation import ParameterError, check_real

__all__ = ["ESTIMATORS", "GainEstimatorConfig", "estimator_code"]

ESTIMATORS = ("neural", "mfac", "rls")
"""Estimator kinds of an identifier (``estimator = NAME``)."""

# Positions in the identifier's packed cfg after its 7 neural settings (see identifier.py).
C_KIND, C_ETA, C_MU, C_EPS_PHI, C_EPS_DU, C_PHI0, C_LAM, C_P0, C_PMAX, C_SIGN, C_FLOOR = range(7, 18)
N_EST_CFG = 11
# Positions in the identifier's mem after its 5 neural entries.
M_PHI, M_PHI1, M_U1, M_U2, M_RESETS, M_TH1, M_TH0, M_THY = range(5, 13)
M_P = 13  # 3 × 3 covariance, row-major, 13 … 21
N_EST_MEM = 17


def estimator_code(name: str) -> int:
    """Kind code of the estimator ``name`` (0 neural, 1 mfac, 2 rls); an unknown name lists the allowed ones."""
    if name not in ESTIMATORS:
        raise ParameterError(f"estimator = {name!r}; allowed: {', '.join(ESTIMATORS)}")
    return ESTIMATORS.index(name)


@dataclass(frozen=True)
class GainEstimatorConfig:
    """Settings of the MFAC and RLS estimators (module docstring).

    Attributes:
        phi0: initial gain φ̂(1) = θ̂₁(0) [y/u]; its sign is the plant's known sign (MFAC's reset rule). Nonzero.
        eta: MFAC step η (0, 2).
        mu: MFAC regularisation μ [u²] (> 0).
        eps_phi: MFAC reset threshold ε_φ on |φ̂| [y/u] (≥ 0).
        eps_du: MFAC reset threshold ε_u on |Δu(k−1)| [u] (≥ 0; 0: reset only when u did not change at all).
        forgetting: RLS forgetting factor λ (0, 1].
        p0: RLS initial covariance P(0) = p0 I (dimensionless, normalised signals) (> 0).
        p_max: RLS bound on trace P (≥ p0).
        sign: RLS projection: the known sign of the gain (+1, −1, or 0 for none).
        floor: RLS floor on s θ₁ [y/u] (≥ 0): the projected gain is never smaller in magnitude.
    """

    phi0: float = 1.0
    eta: float = 0.5
    mu: float = 1.0
    eps_phi: float = 0.0
    eps_du: float = 1e-5
    forgetting: float = 0.99
    p0: float = 10.0
    p_max: float = 1e3
    sign: int = 1
    floor: float = 0.0

    def __post_init__(self) -> None:
        check_real("GainEstimatorConfig.phi0", self.phi0)
        if self.phi0 == 0.0:
            raise ParameterError(
                "GainEstimatorConfig.phi0 = 0.0; allowed: a nonzero gain (its sign is the known sign)"
            )
        check_real("GainEstimatorConfig.eta", self.eta, low=0.0, high=2.0, low_open=True, high_open=True)
        check_real("GainEstimatorConfig.mu", self.mu, low=0.0, low_open=True)
        check_real("GainEstimatorConfig.eps_phi", self.eps_phi, low=0.0)
        check_real("GainEstimatorConfig.eps_du", self.eps_du, low=0.0)
        check_real("GainEstimatorConfig.forgetting", self.forgetting, low=0.0, high=1.0, low_open=True)
        check_real("GainEstimatorConfig.p0", self.p0, low=0.0, low_open=True)
        check_real("GainEstimatorConfig.p_max", self.p_max, low=self.p0)
        if self.sign not in (-1, 0, 1) or isinstance(self.sign, bool):
            raise ParameterError(f"GainEstimatorConfig.sign = {self.sign!r}; allowed: -1, 0 or 1")
        check_real("GainEstimatorConfig.floor", self.floor, low=0.0)
        if self.sign != 0 and self.floor > abs(self.phi0):
            raise ParameterError(
                f"GainEstimatorConfig.floor = {self.floor!r} is above |phi0| = {abs(self.phi0)!r}; allowed: "
                "0 <= floor <= |phi0|"
            )

    def packed(self, kind: int) -> list[float]:
        """The estimator's part of the identifier's cfg vector (kind code first)."""
        return [float(kind), self.eta, self.mu, self.eps_phi, self.eps_du, self.phi0, self.forgetting, self.p0,
                self.p_max, float(self.sign), self.floor]  # fmt: skip


@njit(cache=True)
def est_init(cfg, mem, out_scale):  # type: ignore[no-untyped-def]
    """Estimator state at the start: φ̂ = φ̂(1) = phi0, θ₁ = phi0 (normalised), θ₀ = θ_y = 0, P = p0 I."""
    mem[M_PHI] = cfg[C_PHI0]
    mem[M_PHI1] = cfg[C_PHI0]
    mem[M_U1] = 0.0
    mem[M_U2] = 0.0
    mem[M_RESETS] = 0.0
    mem[M_TH1] = cfg[C_PHI0] * cfg[1] / out_scale  # cfg[1]: u_scale
    mem[M_TH0] = 0.0
    mem[M_THY] = 0.0
    for i in range(9):
        mem[M_P + i] = 0.0
    for i in range(3):
        mem[M_P + 4 * i] = cfg[C_P0]


@njit(cache=True)
def mfac_update(cfg, mem, dy):  # type: ignore[no-untyped-def]
    """One CFDL step from the output change ``dy`` = Δy(k) and Δu(k−1) = u(k−1) − u(k−2), with the reset rule."""
    du = mem[M_U1] - mem[M_U2]
    phi = mem[M_PHI]
    phi = phi + cfg[C_ETA] * du / (cfg[C_MU] + du * du) * (dy - phi * du)
    phi1 = mem[M_PHI1]
    if abs(phi) <= cfg[C_EPS_PHI] or abs(du) <= cfg[C_EPS_DU] or (phi > 0.0) != (phi1 > 0.0):
        if phi != phi1:
            mem[M_RESETS] += 1.0
        phi = phi1
    mem[M_PHI] = phi


@njit(cache=True)
def rls_update(cfg, mem, target, u_prev, y_prev, n):  # type: ignore[no-untyped-def]
    """One RLS step on the regressor [ũ(k−1), 1, Ỹ(k−1)] (first ``n`` used) with forgetting, the projection of
    θ₁ onto the known sign with its floor (normalised), and the bound on trace P."""
    lam = cfg[C_LAM]
    r0 = u_prev
    r1 = 1.0
    r2 = y_prev if n > 2 else 0.0
    p = mem[M_P : M_P + 9]
    # P r
    q0 = p[0] * r0 + p[1] * r1 + p[2] * r2
    q1 = p[3] * r0 + p[4] * r1 + p[5] * r2
    q2 = p[6] * r0 + p[7] * r1 + p[8] * r2
    denom = lam + r0 * q0 + r1 * q1 + r2 * q2
    err = target - (mem[M_TH1] * r0 + mem[M_TH0] * r1 + mem[M_THY] * r2)
    k0 = q0 / denom
    k1 = q1 / denom
    k2 = q2 / denom
    mem[M_TH1] += k0 * err
    mem[M_TH0] += k1 * err
    if n > 2:
        mem[M_THY] += k2 * err
    # P ← (P − k qᵀ) / λ (P symmetric, so rᵀP = qᵀ); kept symmetric; the y row/column stays 0 when n = 2.
    trace = 0.0
    for i in range(3):
        ki = k0 if i == 0 else (k1 if i == 1 else k2)
        for j in range(3):
            qj = q0 if j == 0 else (q1 if j == 1 else q2)
            p[3 * i + j] = (p[3 * i + j] - ki * qj) / lam
        trace += p[4 * i]
    for i in range(3):
        for j in range(i + 1, 3):
            a = 0.5 * (p[3 * i + j] + p[3 * j + i])
            p[3 * i + j] = a
            p[3 * j + i] = a
    if n <= 2:
        for i in range(3):
            p[3 * i + 2] = 0.0
            p[6 + i] = 0.0
        trace = p[0] + p[4]
    if trace > cfg[C_PMAX] or not math.isfinite(trace):
        scale = cfg[C_PMAX] / trace if math.isfinite(trace) and trace > 0.0 else 0.0
        for i in range(9):
            p[i] *= scale
        if scale == 0.0:
            for i in range(n if n < 3 else 3):
                p[4 * i] = cfg[C_P0]


@njit(cache=True)
def rls_project(cfg, mem, floor_n):  # type: ignore[no-untyped-def]
    """θ₁ onto the known sign with its floor (both normalised)."""
    s = cfg[C_SIGN]
    if s != 0.0 and s * mem[M_TH1] < floor_n:
        mem[M_TH1] = s * floor_n
