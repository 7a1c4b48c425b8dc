"""A progress bar with ETA on standard error, fed by the compiled loops' chunks (plant steps done).

Library code calls :func:`advance` after each chunk; it does nothing unless a bar is active (:func:`bar`, which
the command line opens around a long experiment). The bar is drawn only when the stream is a terminal.
"""

from __future__ import annotations

import contextlib
import sys
import time
from collections.abc import Iterator
from typing import TextIO

from stickslip.common.budget import format_seconds

__all__ = ["Bar", "advance", "bar", "clear"]

_active: list[Bar] = []


class Bar:
    """A one-line bar ``label [#####.....] 45 % ETA 12 s`` for ``total`` plant steps, redrawn at most 5 times/s."""

    def __init__(self, label: str, total: float, stream: TextIO) -> None:
        self.label, self.total, self.stream = label, max(float(total), 1.0), stream
        self.done = 0.0
        self.t0 = time.monotonic()
        self._last = 0.0

    def advance(self, steps: float) -> None:
        """Count ``steps`` more plant steps done and redraw if due."""
        self.done += steps
        now = time.monotonic()
        if now - self._last >= 0.2:
            self._last = now
            self.draw(now)

    def draw(self, now: float) -> None:
        """Redraw the bar in place."""
        frac = min(self.done / self.total, 1.0)
        elapsed = now - self.t0
        eta = elapsed * (1.0 - frac) / frac if frac > 0 else float("nan")
        width = 30
        filled = int(round(frac * width))
        eta_text = format_seconds(eta) if eta == eta else "?"
        line = f"\r{self.label} [{'#' * filled}{'.' * (width - filled)}] {frac:4.0%} ETA {eta_text}   "
        with contextlib.suppress(OSError, ValueError):
            self.stream.write(line)
            self.stream.flush()

    def close(self) -> None:
        """Erase the bar's line."""
        with contextlib.suppress(OSError, ValueError):
            self.stream.write("\r" + " " * (len(self.label) + 60) + "\r")
            self.stream.flush()


def clear() -> None:
    """Erase the active bar's line (before printing to the same terminal); the next advance redraws it."""
    if _active:
        _active[-1].close()


def advance(steps: float) -> None:
    """Report ``steps`` plant steps done to the active bar, if any."""
    if _active:
        _active[-1].advance(steps)


@contextlib.contextmanager
def bar(label: str, total: float, *, stream: TextIO | None = None, enabled: bool = True) -> Iterator[Bar | None]:
    """Show a bar for ``total`` plant steps while the block runs, if ``enabled`` and the stream is a terminal."""
    stream = sys.stderr if stream is None else stream
    try:
        tty = stream.isatty()
    except (AttributeError, ValueError):
        tty = False
    if not (enabled and tty):
        yield None
        return
    b = Bar(label, total, stream)
    _active.append(b)
    try:
        yield b
    finally:
        _active.remove(b)
        b.close()
