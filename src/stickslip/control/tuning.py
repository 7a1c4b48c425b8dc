"""Offline tuning of the fixed-gain PID baseline: scipy.optimize on the scenario's own cost.

Procedure: minimise the scenario's IAE (of the loop being tuned, on the nominal plant) over (Kp, Ki, Kd) ≥ 0
with Nelder–Mead in log10-gain space, from a start point given by hand, for at most ``max_evals`` closed-loop
runs. Gains are clipped to [1e-3 · start, 1e3 · start]; a run that diverges costs +inf. This is the offline,
scenario-specific tuning the paper argues against; the experiments report how it compares.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from scipy.optimize import minimize

__all__ = ["TuningResult", "tune_gains"]


@dataclass(frozen=True)
class TuningResult:
    """Outcome of :func:`tune_gains`: best gains, their cost, the start and its cost, and the runs used."""

    gains: tuple[float, float, float]
    cost: float
    start: tuple[float, float, float]
    start_cost: float
    evaluations: int


def tune_gains(
    cost: Callable[[tuple[float, float, float]], float],
    start: tuple[float, float, float],
    max_evals: int = 60,
) -> TuningResult:
    """Minimise ``cost((kp, ki, kd))`` by Nelder–Mead over log10 gains from ``start`` (all > 0)."""
    x0 = np.log10(np.asarray(start, dtype=float))
    lo, hi = x0 - 3.0, x0 + 3.0
    seen: dict[tuple[float, ...], float] = {}

    def f(z: np.ndarray) -> float:
        z = np.clip(z, lo, hi)
        key = tuple(np.round(z, 12))
        if key not in seen:
            try:
                seen[key] = float(cost(tuple(10.0**z)))
            except (ArithmeticError, RuntimeError):
                seen[key] = float("inf")
        return seen[key]

    start_cost = f(x0)
    res = minimize(f, x0, method="Nelder-Mead", options={"maxfev": max_evals, "xatol": 0.01, "fatol": 1e-9})
    z = np.clip(res.x, lo, hi)
    best = f(z)
    if best > start_cost:
        z, best = x0, start_cost
    gains = tuple(float(g) for g in 10.0**z)
    return TuningResult(gains, best, tuple(float(s) for s in start), start_cost, len(seen))  # type: ignore[arg-type]
