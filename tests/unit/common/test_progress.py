"""The progress bar of long experiments and the progress line of sweeps: drawn on a terminal only (the sweep's
line every 10 s otherwise), the ETA from the first finished case, the line erased at the end."""

from __future__ import annotations

import io
import sys

import pytest

from stickslip.common import progress
from stickslip.runs.dispatch import Progress


class _Terminal(io.StringIO):
    def isatty(self) -> bool:
        return True


def test_the_bar_is_drawn_on_a_terminal_only_and_erased_at_the_end() -> None:
    tty = _Terminal()
    with progress.bar("translate", 1000, stream=tty) as b:
        assert b is not None
        b.t0 -= 10.0  # 10 s ago
        b._last = -1e9
        progress.advance(250)  # a quarter in 10 s: 30 s to go
    text = tty.getvalue()
    assert "translate [########......................]  25% ETA 30" in text, text
    assert text.endswith("\r" + " " * (len("translate") + 60) + "\r")
    progress.advance(10)  # no bar open: nothing, no error
    plain = io.StringIO()
    with progress.bar("translate", 1000, stream=plain) as b:
        assert b is None
        progress.advance(500)
    assert plain.getvalue() == ""


def test_the_sweeps_eta_starts_at_the_first_finished_case(monkeypatch: pytest.MonkeyPatch) -> None:
    now = [100.0]
    monkeypatch.setattr("stickslip.runs.dispatch.time.monotonic", lambda: now[0])
    p = Progress("sweep", total=10, done=0, enabled=False)
    now[0] = 160.0  # the workers took a minute to start: not counted
    p.update(failed=False)
    assert p.text(now[0]).endswith("1/10 cases, ETA ?")
    now[0] = 170.0
    p.update(failed=True)  # one case in 10 s since the first: 8 left, 80 s
    assert p.text(now[0]) == "sweep 2/10 cases, 1 failed, ETA 80 s"


def test_off_a_terminal_the_sweep_writes_a_line_every_10_s(monkeypatch: pytest.MonkeyPatch) -> None:
    err = io.StringIO()
    monkeypatch.setattr(sys, "stderr", err)
    now = [0.0]
    monkeypatch.setattr("stickslip.runs.dispatch.time.monotonic", lambda: now[0])
    p = Progress("sweep", total=3, done=0, enabled=True)
    for t in (20.0, 25.0, 26.0):  # the first draws (10 s since start), the second is too soon, the last is the end
        now[0] = t
        p.update(failed=False)
    assert err.getvalue().count("\n") == 2 and "\r" not in err.getvalue()
    assert err.getvalue().splitlines()[-1].startswith("sweep 3/3 cases")
