"""Discrete SISO benchmark plants for :func:`stickslip.run_siso` (issue 9, item 6).

Each plant is a plain callable that keeps its own state: ``plant(u(k))`` applies u(k) and returns y(k+1); the
sample index k counts calls from 0. y and u are dimensionless. Each also gives its true one-step Jacobian
∂y(k+1)/∂u(k) at the state it is in (:meth:`jacobian`, before the call), so that an identifier's J_m (eq 16)
can be set beside it.

- ``narendra``: y(k+1) = y(k) / (1 + y(k)²) + u(k)³ (Narendra & Parthasarathy 1990; the README's example).
- ``time-varying``: y(k+1) = a(k) y(k) / (1 + y(k)²) + u(k), a(k) = 1.2 (1 − 0.8 e^(−0.1 k)).
- ``gain-step``: the first-order lag y(k+1) = 0.8 y(k) + b(k) u(k), with b = 0.2 for k < k_step and
  b = 0.6 (3×, same sign) from k_step on (the suite sets k_step to half the run). DC gain 1, then 3.
"""

from __future__ import annotations

import math
from collections.abc import Callable

from stickslip.common.validation import check_int

__all__ = ["PLANTS", "GainStep", "Narendra", "TimeVarying", "make_plant"]


class Narendra:
    """y(k+1) = y(k) / (1 + y(k)²) + u(k)³ (Narendra & Parthasarathy 1990). Dimensionless."""

    equation = "y(k+1) = y(k)/(1 + y(k)^2) + u(k)^3"

    def __init__(self, y0: float = 0.0) -> None:
        self.y = float(y0)
        self.k = 0

    def jacobian(self, u: float) -> float:
        """True ∂y(k+1)/∂u(k) = 3 u² at the current state."""
        return 3.0 * u * u

    def __call__(self, u: float) -> float:
        self.y = self.y / (1.0 + self.y**2) + u**3
        self.k += 1
        return self.y


class TimeVarying:
    """y(k+1) = a(k) y(k) / (1 + y(k)²) + u(k), a(k) = 1.2 (1 − 0.8 e^(−0.1 k)). Dimensionless."""

    equation = "y(k+1) = a(k) y(k)/(1 + y(k)^2) + u(k), a(k) = 1.2 (1 - 0.8 exp(-0.1 k))"

    def __init__(self, y0: float = 0.0) -> None:
        self.y = float(y0)
        self.k = 0

    @staticmethod
    def a(k: int) -> float:
        """The time-varying coefficient a(k) = 1.2 (1 − 0.8 e^(−0.1 k))."""
        return 1.2 * (1.0 - 0.8 * math.exp(-0.1 * k))

    def jacobian(self, u: float) -> float:
        """True ∂y(k+1)/∂u(k) = 1."""
        return 1.0

    def __call__(self, u: float) -> float:
        self.y = self.a(self.k) * self.y / (1.0 + self.y**2) + u
        self.k += 1
        return self.y


class GainStep:
    """First-order lag y(k+1) = 0.8 y(k) + b(k) u(k); b = 0.2 before ``k_step``, 0.6 (3×) from it on."""

    equation = "y(k+1) = 0.8 y(k) + b(k) u(k), b = 0.2 for k < k_step, 0.6 after"
    pole = 0.8
    b_before = 0.2
    b_after = 0.6

    def __init__(self, k_step: int, y0: float = 0.0) -> None:
        self.k_step = check_int("GainStep.k_step", k_step, low=0)
        self.y = float(y0)
        self.k = 0

    def b(self, k: int) -> float:
        """The input gain b(k)."""
        return self.b_before if k < self.k_step else self.b_after

    def jacobian(self, u: float) -> float:
        """True ∂y(k+1)/∂u(k) = b(k)."""
        return self.b(self.k)

    def __call__(self, u: float) -> float:
        self.y = self.pole * self.y + self.b(self.k) * u
        self.k += 1
        return self.y


PLANTS: dict[str, Callable[[int], Narendra | TimeVarying | GainStep]] = {
    "narendra": lambda n: Narendra(),
    "time-varying": lambda n: TimeVarying(),
    "gain-step": lambda n: GainStep(n // 2),
}
"""Plant name -> factory of a fresh plant for a run of n samples (the gain step sits at n // 2)."""


def make_plant(name: str, n: int) -> Narendra | TimeVarying | GainStep:
    """A fresh plant ``name`` (one of :data:`PLANTS`) for a run of ``n`` samples."""
    from stickslip.common.validation import ParameterError

    if name not in PLANTS:
        raise ParameterError(f"plant = {name!r}; allowed: {', '.join(PLANTS)}")
    return PLANTS[name](n)
