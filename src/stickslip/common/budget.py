"""Resource estimates before a run: plant steps, wall time and memory, and the memory limit.

The limit is 4 GiB unless the environment variable ``STICKSLIP_MEMORY_LIMIT`` says otherwise (bytes, or with a
binary suffix: ``512M``, ``8G``); the API functions also take ``max_memory`` [bytes].
"""

from __future__ import annotations

import os

from stickslip.common.validation import ParameterError

__all__ = ["DEFAULT_MEMORY_LIMIT", "ENV_MEMORY_LIMIT", "STEP_SECONDS", "format_bytes", "memory_limit"]

DEFAULT_MEMORY_LIMIT = 4 * 1024**3
"""Default memory limit [bytes] (4 GiB)."""
ENV_MEMORY_LIMIT = "STICKSLIP_MEMORY_LIMIT"
"""Environment variable that sets the memory limit."""
STEP_SECONDS = 1e-7
"""Wall time of one plant step on one core [s], for estimates: 57 ns for the bare compiled step
(benchmarks/bench_plant.py), about 1e-7 s with recording and analysis on a shared machine."""

_SUFFIX = {"": 1, "K": 1024, "M": 1024**2, "G": 1024**3, "T": 1024**4}


def memory_limit(max_memory: float | None = None) -> float:
    """The memory limit [bytes]: ``max_memory`` if given, else ``$STICKSLIP_MEMORY_LIMIT``, else 4 GiB."""
    if max_memory is not None:
        if isinstance(max_memory, bool) or not isinstance(max_memory, int | float) or not max_memory > 0:
            raise ParameterError(f"max_memory = {max_memory!r} is out of range; allowed: a number of bytes > 0")
        return float(max_memory)
    text = os.environ.get(ENV_MEMORY_LIMIT, "").strip()
    if not text:
        return float(DEFAULT_MEMORY_LIMIT)
    number, suffix = text.rstrip("BbiI"), ""
    if number and number[-1].upper() in _SUFFIX:
        number, suffix = number[:-1], number[-1].upper()
    try:
        value = float(number) * _SUFFIX[suffix]
    except ValueError:
        value = float("nan")
    if not value > 0 or value == float("inf"):
        raise ParameterError(
            f"{ENV_MEMORY_LIMIT} = {text!r} is not a size; allowed: bytes > 0, optionally with K, M, G or T"
        )
    return value


def format_bytes(n: float) -> str:
    """``n`` bytes as a short human-readable size (binary units)."""
    for unit in ("B", "KiB", "MiB", "GiB"):
        if abs(n) < 1024 or unit == "GiB":
            return f"{n:.3g} {unit}" if unit != "B" else f"{n:.0f} B"
        n /= 1024
    return f"{n:.3g} GiB"  # pragma: no cover


def format_seconds(s: float) -> str:
    """A duration [s] as ``"12 s"``, ``"3.5 min"`` or ``"2.1 h"``."""
    if s < 90:
        return f"{s:.2g} s" if s < 10 else f"{s:.0f} s"
    if s < 5400:
        return f"{s / 60:.2g} min"
    return f"{s / 3600:.2g} h"
