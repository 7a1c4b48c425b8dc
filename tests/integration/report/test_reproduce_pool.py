"""reproduce's pool of experiments when one of its worker processes dies: the experiments it held run again on a
new pool, and none is reported failed for it (before, one kill failed every experiment still to run)."""

from __future__ import annotations

import os
import signal
import threading
import time
from pathlib import Path

import pytest

from stickslip.report import reproduce as rp
from tests import helpers

pytestmark = [pytest.mark.integration, pytest.mark.skipif(not Path("/proc").is_dir(), reason="needs /proc")]


def test_a_killed_worker_of_reproduce_loses_no_experiment(tmp_path: Path, capsys: pytest.CaptureFixture) -> None:
    steps = [rp.Step("drive"), rp.Step("friction"), rp.Step("eccentric-mass"), rp.Step("base-length")]
    killed: list[int] = []

    def killer() -> None:  # once an experiment is running in a worker, kill that worker
        deadline = time.monotonic() + 120
        while time.monotonic() < deadline and not killed:
            running = [p for p in tmp_path.glob("*/run.json") if '"running"' in p.read_text(errors="replace")]
            workers = helpers.pool_workers(os.getpid())
            if running and workers:
                time.sleep(0.3)
                os.kill(workers[0], signal.SIGKILL)
                killed.append(workers[0])
            time.sleep(0.05)

    thread = threading.Thread(target=killer, daemon=True)
    thread.start()
    results: dict[str, rp.StepResult] = {}
    interrupted = rp._run_all(steps, tmp_path, True, 2, False, False, results)
    thread.join()
    assert killed and not interrupted
    assert {n: r.status for n, r in results.items()} == {s.name: "complete" for s in steps}
    assert "a worker process died" in capsys.readouterr().out
