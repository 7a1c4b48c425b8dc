"""Ctrl-C held over a step that must not be cut (stickslip.common.interrupts.deferring_ctrl_c)."""

from __future__ import annotations

import os
import signal

import pytest

from stickslip.common.interrupts import deferring_ctrl_c, interrupt_seen, noticing_ctrl_c


def test_a_ctrl_c_inside_the_block_is_raised_at_its_end_not_in_its_middle() -> None:
    steps = []
    with noticing_ctrl_c(), pytest.raises(KeyboardInterrupt):
        with deferring_ctrl_c():
            os.kill(os.getpid(), signal.SIGINT)
            steps.append("after the signal")  # the block runs on to its end
        steps.append("never")
    assert steps == ["after the signal"]


def test_the_handler_in_force_still_notices_it() -> None:
    with noticing_ctrl_c():
        with pytest.raises(KeyboardInterrupt), deferring_ctrl_c():
            os.kill(os.getpid(), signal.SIGINT)
        assert interrupt_seen()


def test_no_signal_no_raise_and_an_ignored_sigint_stays_ignored() -> None:
    with deferring_ctrl_c():
        pass
    previous = signal.signal(signal.SIGINT, signal.SIG_IGN)
    try:
        with deferring_ctrl_c():
            os.kill(os.getpid(), signal.SIGINT)
        assert signal.getsignal(signal.SIGINT) is signal.SIG_IGN
    finally:
        signal.signal(signal.SIGINT, previous)
