"""Input checks shared by every public entry point.

Each check raises :class:`ParameterError` naming the parameter, the offending value and the allowed range, so
that bad input is rejected before any simulation work starts.
"""

from __future__ import annotations

import math
import operator
from numbers import Real

__all__ = [
    "MAX_T_END",
    "PHASE_LIMIT",
    "SEED_MAX",
    "ParameterError",
    "check_int",
    "check_phase",
    "check_real",
    "short",
    "shown",
]

SEED_MAX = 2**32 - 1
"""Largest seed accepted by every option and argument that takes one."""
MAX_T_END = 1e6
"""Longest horizon [s] of any run (11.6 days of simulated time, 1e11 plant steps)."""
PHASE_LIMIT = 2.0 * math.pi
"""Largest |initial motor angle| [rad] accepted (an angle beyond one turn is one within it, given imprecisely)."""


class ParameterError(ValueError):
    """A parameter is outside its allowed range (the message names parameter, value and range).

    The message is kept on one line: line breaks inside it (an array's repr) become spaces."""

    def __init__(self, *args: object) -> None:
        if args and isinstance(args[0], str):
            args = (" ".join(part.strip() for part in args[0].splitlines() if part.strip()), *args[1:])
        super().__init__(*args)


def short(value: float) -> str:
    """A number as written by hand: ``1e9``, ``0.0072``, ``1.5e-05`` -> ``1.5e-5``."""
    text = f"{value:g}"
    mant, sep, exp = text.partition("e")
    return f"{mant}e{int(exp)}" if sep else text


def shown(value: object, width: int = 60) -> str:
    """``repr(value)`` on one line, cut to ``width`` characters (an array's repr spans lines)."""
    text = " ".join(repr(value).split())
    return text if len(text) <= width else text[: width - 3] + "..."


def _range_text(low: float | None, high: float | None, low_open: bool, high_open: bool) -> str:
    parts = []
    if low is not None:
        parts.append(f"{'>' if low_open else '>='} {low:g}")
    if high is not None:
        parts.append(f"{'<' if high_open else '<='} {high:g}")
    return "a finite number" + (" " + " and ".join(parts) if parts else "")


def check_real(
    name: str,
    value: object,
    *,
    low: float | None = None,
    high: float | None = None,
    low_open: bool = False,
    high_open: bool = False,
) -> float:
    """Return ``value`` as a float, or raise :class:`ParameterError` if it is not a finite number in range.

    ``low``/``high`` are inclusive bounds unless ``low_open``/``high_open`` make them strict.
    """
    allowed = _range_text(low, high, low_open, high_open)
    if isinstance(value, bool) or not isinstance(value, Real):
        raise ParameterError(f"{name} = {shown(value)} is not a number; allowed: {allowed}")
    v = float(value)
    ok = math.isfinite(v)
    if ok and low is not None:
        ok = v > low if low_open else v >= low
    if ok and high is not None:
        ok = v < high if high_open else v <= high
    if not ok:
        raise ParameterError(f"{name} = {v!r} is out of range; allowed: {allowed}")
    return v


def check_int(name: str, value: object, *, low: int | None = None, high: int | None = None) -> int:
    """Return ``value`` as an int, or raise :class:`ParameterError` if it is not an integer in [low, high]."""
    parts = []
    if low is not None:
        parts.append(f">= {low}")
    if high is not None:
        parts.append(f"<= {high}")
    allowed = "an integer" + (" " + " and ".join(parts) if parts else "")
    try:
        if isinstance(value, bool):
            raise TypeError
        v = operator.index(value)  # type: ignore[arg-type]
    except TypeError:
        raise ParameterError(f"{name} = {shown(value)} is not an integer; allowed: {allowed}") from None
    if (low is not None and v < low) or (high is not None and v > high):
        raise ParameterError(f"{name} = {v!r} is out of range; allowed: {allowed}")
    return v


def check_phase(name: str, value: object) -> float:
    """``value`` as an initial motor angle [rad] in [−2π, 2π], or :class:`ParameterError` naming ``name``."""
    return check_real(name, value, low=-PHASE_LIMIT, high=PHASE_LIMIT)
