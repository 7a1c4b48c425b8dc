"""``stickslip reproduce --quick`` end to end on worker processes: Ctrl-C, then ``--resume``."""

import json

import pytest

import stickslip.experiments  # noqa: F401  (registers every experiment)
from stickslip.report.reproduce import RECORD


@pytest.mark.slow
def test_ctrl_c_of_a_real_quick_run_on_worker_processes_then_resume(tmp_path):
    """Ctrl-C (SIGINT to the process group, as a terminal sends it) stops a real ``reproduce --quick`` on 2
    workers with 130, the finished experiments kept; ``--resume`` then runs only the others, exit 0."""
    import os
    import signal
    import subprocess
    import sys
    import time

    out = tmp_path / "r"
    cmd = [sys.executable, "-m", "stickslip.cli", "reproduce", "--quick", "--workers", "2", "--out", str(out)]
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, start_new_session=True)
    deadline = time.monotonic() + 300
    while time.monotonic() < deadline and len(list(out.glob("*/run.json"))) < 6:
        time.sleep(0.5)
    time.sleep(2.0)
    os.killpg(proc.pid, signal.SIGINT)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 130, err[-2000:]
    rec = json.loads((out / RECORD).read_text())
    done = [n for n, s in rec["steps"].items() if s["status"] == "complete"]
    assert rec["status"] == "interrupted" and done and rec["missing"]
    res = subprocess.run([*cmd, "--resume"], capture_output=True, text=True, timeout=900, check=False)
    assert res.returncode == 0, res.stderr[-2000:]
    rec = json.loads((out / RECORD).read_text())
    assert rec["status"] == "complete" and all(rec["steps"][n]["status"] == "kept" for n in done)
    assert "Nothing: every experiment completed" in (out / "report.html").read_text()
