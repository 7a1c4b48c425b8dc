"""Plausibility warnings: input the model accepts but that no real robot of this kind would see.

They are warnings, not errors (:class:`PlausibilityWarning`, a ``UserWarning``): the computation runs and says
what is suspicious. Silence one on purpose with :func:`allowing` (the paper's 455.6 rad/s runs do).
"""

from __future__ import annotations

import contextlib
import warnings
from collections.abc import Iterator

import numpy as np
from numpy.typing import NDArray

__all__ = [
    "OMEGA_MAX",
    "OMEGA_TOLERANCE",
    "UNLOADED_FRACTION",
    "PlausibilityWarning",
    "allowing",
    "check_motor_speeds",
    "check_unloaded",
]

OMEGA_MAX = 154.76
"""Motor speed eq 20 gives at 3 V [rad/s]."""
OMEGA_TOLERANCE = 1.05
"""Speeds above ``OMEGA_MAX × OMEGA_TOLERANCE`` warn."""
UNLOADED_FRACTION = 0.5
"""A run whose recorded samples have some leg at N = 0 more often than this fraction warns."""


class PlausibilityWarning(UserWarning):
    """Input or a result outside what the real robot can do (the run still completes)."""


MOTOR_SPEED = "motor speed"
UNLOADED = "unloaded leg"


def check_motor_speeds(omegas: NDArray[np.float64], name: str = "omegas", stacklevel: int = 3) -> None:
    """Warn when any |ω| exceeds what eq 20 gives within ±3 V."""
    top = float(np.max(np.abs(omegas))) if omegas.size else 0.0
    if top > OMEGA_MAX * OMEGA_TOLERANCE:
        warnings.warn(
            f"{MOTOR_SPEED}: {name} reach |omega| = {top:.6g} rad/s, beyond the {OMEGA_MAX} rad/s eq 20 gives "
            "at the motors' 3 V limit",
            PlausibilityWarning,
            stacklevel=stacklevel,
        )


def check_unloaded(normal_forces: NDArray[np.float64], stacklevel: int = 3) -> float:
    """Warn when some leg has N = 0 in more than :data:`UNLOADED_FRACTION` of the samples; returns the fraction.

    ``normal_forces`` is (n_samples, 3) [N].
    """
    if normal_forces.size == 0:
        return 0.0
    frac = float(np.mean(np.any(normal_forces <= 0.0, axis=1)))
    if frac > UNLOADED_FRACTION:
        warnings.warn(
            f"{UNLOADED}: some leg has no ground contact (N = 0) in {frac:.2%} of the recorded samples "
            f"(warning above {UNLOADED_FRACTION:.0%}); the robot hops, check h, M and the motor speeds",
            PlausibilityWarning,
            stacklevel=stacklevel,
        )
    return frac


@contextlib.contextmanager
def allowing(*kinds: str) -> Iterator[None]:
    """Silence the plausibility warnings whose message starts with one of ``kinds`` (e.g. ``MOTOR_SPEED``)."""
    with warnings.catch_warnings():
        for kind in kinds:
            warnings.filterwarnings("ignore", message=f"{kind}:", category=PlausibilityWarning)
        yield
