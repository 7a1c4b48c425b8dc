"""Ctrl-C bookkeeping shared by every long run: notice a SIGINT even where a library swallows it.

A KeyboardInterrupt raised inside a C callback or a compiled extension can come back as some other exception,
or not at all; :func:`noticing_ctrl_c` remembers that one arrived, and :func:`from_interrupt` tells whether an
exception was caused by it, so a run stops (exit 130) instead of recording a failure.
"""

from __future__ import annotations

import contextlib
import signal
import sys
from collections.abc import Iterator
from typing import Any

__all__ = ["deferring_ctrl_c", "from_interrupt", "interrupt_seen", "noticing_ctrl_c"]

_interrupt = {"seen": False}


def interrupt_seen() -> bool:
    """Whether a Ctrl-C arrived inside the current :func:`noticing_ctrl_c` block."""
    return _interrupt["seen"]


def _on_sigint(signum: int, frame: object) -> None:
    """SIGINT handler: remember it (a library may swallow the KeyboardInterrupt), then raise it."""
    _interrupt["seen"] = True
    raise KeyboardInterrupt


@contextlib.contextmanager
def noticing_ctrl_c() -> Iterator[None]:
    """Install a SIGINT handler that remembers the Ctrl-C for the block (main thread only), restoring the
    previous handler."""
    _interrupt["seen"] = False
    try:
        previous = signal.signal(signal.SIGINT, _on_sigint)
    except ValueError:  # not the main thread
        yield
        return
    previous_hook = sys.unraisablehook

    def quiet(unraisable: Any) -> None:
        # A Ctrl-C that landed inside a callback Python cannot raise from (a weakref or GC callback) is printed as
        # "Exception ignored in ..." with a traceback; it is ours and already noticed through _interrupt.
        if isinstance(unraisable.exc_value, KeyboardInterrupt) and _interrupt["seen"]:
            return
        previous_hook(unraisable)

    sys.unraisablehook = quiet
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, previous)
        sys.unraisablehook = previous_hook


@contextlib.contextmanager
def deferring_ctrl_c() -> Iterator[None]:
    """Hold a Ctrl-C that arrives inside the block until its end, then raise it (main thread only; elsewhere a
    plain block). For steps that must not be cut in the middle: a local pool starting a worker process, whose
    fork server has forked it by then, would leave it unregistered, alive, and reading the pool's semaphores
    after this process had unlinked them."""
    held: list[int] = []

    def hold(signum: int, frame: object) -> None:
        held.append(signum)

    try:
        previous = signal.signal(signal.SIGINT, hold)
    except ValueError:  # not the main thread
        yield
        return
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, previous)
    if held and previous is not signal.SIG_IGN:
        if callable(previous):
            previous(signal.SIGINT, None)  # the handler that was in force: it remembers, then raises
        raise KeyboardInterrupt


def from_interrupt(err: BaseException) -> bool:
    """Whether ``err`` was raised because of a Ctrl-C: caused by a KeyboardInterrupt (e.g. an ImportError of a C
    extension cut short), or raised after one arrived and was swallowed (e.g. inside a C callback)."""
    if _interrupt["seen"]:
        return True
    seen = set()
    e: BaseException | None = err
    while e is not None and id(e) not in seen:
        if isinstance(e, KeyboardInterrupt):
            return True
        seen.add(id(e))
        e = e.__cause__ or e.__context__
    return False
