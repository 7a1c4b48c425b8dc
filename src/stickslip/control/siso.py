"""Closing the loop around any SISO discrete plant: the paper's Fig. 2 with a Python callable as the plant.

Per sample k (the order the blocks of Fig. 2 need):

    e(k) = y_d(k) − y(k)                       (eq 4)
    identifier.observe(y(k))                   learns from its prediction ŷ(k)
    controller.learn(e(k), J_m(k−1))           eqs 10–15 with eq 16
    u(k) = controller.control(e(k))            eq 5, saturated, then u_limits
    ŷ(k+1), J_m(k) = identifier.predict(u(k))
    y(k+1) = plant(u(k))
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from stickslip.common.validation import ParameterError
from stickslip.control.controller import FixedPID, NeuralPID
from stickslip.control.identifier import NeuralIdentifier

__all__ = ["LoopDivergedError", "SISOResult", "run_siso"]


@dataclass(frozen=True)
class SISOResult:
    """Signals of a SISO closed-loop run, one entry per sample k.

    Attributes:
        y_d: reference; y: plant output; e: error y_d − y; u: plant input (after all limits);
        kp, ki, kd: the controller's gains used for u(k); jacobian: J_m(k) = ∂ŷ(k+1)/∂u(k);
        y_hat: the identifier's one-step prediction of y(k), made at k−1 (y(0) at k = 0).
        n: number of samples completed (shorter than the reference if the run diverged).
    """

    y_d: NDArray[np.float64]
    y: NDArray[np.float64]
    e: NDArray[np.float64]
    u: NDArray[np.float64]
    kp: NDArray[np.float64]
    ki: NDArray[np.float64]
    kd: NDArray[np.float64]
    jacobian: NDArray[np.float64]
    y_hat: NDArray[np.float64]

    @property
    def n(self) -> int:
        """Number of samples."""
        return int(self.y.size)


class LoopDivergedError(RuntimeError):
    """A NaN or inf appeared in a closed loop. Names the time, the signal and the block; keeps the partial log.

    Attributes:
        time: when: seconds for the robot's loop, the sample index for :func:`run_siso`.
        signal: the name of the non-finite signal; block: the block that produced it.
        partial: the result logged up to (not including) that sample.
    """

    def __init__(self, time: float, signal: str, block: str, partial: object, unit: str = "s") -> None:
        where = f"t = {time:g} s" if unit == "s" else f"sample {time:g}"
        super().__init__(f"non-finite {signal} from the {block} at {where}; the run stopped, log kept")
        self.time = time
        self.signal = signal
        self.block = block
        self.partial = partial


def run_siso(
    plant: Callable[[float], float],
    reference: ArrayLike,
    controller: NeuralPID | FixedPID,
    identifier: NeuralIdentifier | None = None,
    u_limits: tuple[float, float] | None = None,
    y0: float = 0.0,
) -> SISOResult:
    """Run the closed loop for every sample of ``reference`` around ``plant``.

    Args:
        plant: callable that keeps its own state: ``plant(u(k))`` applies u(k) and returns y(k+1).
        reference: y_d(k) for k = 0 … n−1.
        controller: a :class:`NeuralPID` (needs ``identifier``) or :class:`FixedPID`; used from its current state,
            at its own sample period (its config's ``ts``; 10 ms, :data:`~stickslip.control.sampling.TS`, if None).
        identifier: a :class:`NeuralIdentifier`, used from its current state (optional for a fixed PID).
        u_limits: extra (low, high) limits on u after the controller's own saturation.
        y0: the plant's output before the first input.

    Raises:
        LoopDivergedError: on a NaN or inf, with the log up to then.
    """
    r = np.asarray(reference, dtype=np.float64).ravel()
    if r.size == 0 or not np.all(np.isfinite(r)):
        raise ParameterError("reference must be a non-empty sequence of finite numbers")
    if controller.adaptive and identifier is None:
        raise ParameterError("a NeuralPID needs an identifier for its Jacobian (eq 16); pass identifier=...")
    if u_limits is not None:
        lo, hi = (float(v) for v in u_limits)
        if not (math.isfinite(lo) and math.isfinite(hi) and lo < hi):
            raise ParameterError(f"u_limits = {u_limits!r}; allowed: (low, high) finite with low < high")
    n = r.size
    log = {name: np.full(n, np.nan) for name in ("y", "e", "u", "kp", "ki", "kd", "jacobian", "y_hat")}
    y = float(y0)
    y_hat = y if identifier is not None else math.nan
    jac = 0.0

    def partial(k: int) -> SISOResult:
        return SISOResult(y_d=r[:k].copy(), **{name: a[:k].copy() for name, a in log.items()})

    for k in range(n):
        e = r[k] - y
        if identifier is not None:
            identifier.observe(y)
        if k > 0:
            controller.learn(e, jac)
        u = controller.control(e)
        if u_limits is not None:
            u = min(max(u, lo), hi)
        kp, ki, kd = controller.gains
        if identifier is not None:
            y_next_hat = identifier.predict(u)
            jac = identifier.jacobian_
        else:
            y_next_hat = math.nan
        for name, value, block in (("u", u, "controller"), ("Kp", kp, "controller"), ("J_m", jac, "identifier")):
            if not math.isfinite(value):
                raise LoopDivergedError(k, name, block, partial(k), unit="sample")
        values = (y, e, u, kp, ki, kd, jac, y_hat)
        for a, v in zip(log.values(), values, strict=True):
            a[k] = v
        y_hat = y_next_hat
        y = float(plant(u))
        if not math.isfinite(y):
            raise LoopDivergedError(k + 1, "y", "plant", partial(k + 1), unit="sample")
    return partial(n)
