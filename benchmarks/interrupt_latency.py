"""How long `stickslip run` takes to stop after Ctrl-C (SIGINT) in the middle of a long compiled run.

    python benchmarks/interrupt_latency.py

Starts each command, waits until it is computing (a few seconds), sends SIGINT, and prints the time from the
signal to the process's exit, with its exit code and whether the folder's manifest says "failed"
(interrupted) rather than "complete".
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

EXE = Path(sys.executable).with_name("stickslip")
CASES = {
    "friction, 2000 s per case": ["friction", "--opt", "duration=2000", "--opt", "record_interval=0.01"],
    "motion-map, t_measure = 1e5 s": ["motion-map", "--opt", "t_measure=100000", "--opt", "t_max=100000"],
    "translate, t_end = 1e4 s": ["translate", "--opt", "t_end=10000", "--opt", "tune_evals=1"],
}
WAIT = {"translate, t_end = 1e4 s": 8.0}  # the phase map is computed (about 3 s) before the run starts


def measure(args: list[str], wait: float = 4.0) -> tuple[float, int, str]:
    """Seconds from SIGINT to exit, the exit code, and the manifest status."""
    with tempfile.TemporaryDirectory() as tmp:
        proc = subprocess.Popen(
            [str(EXE), "run", *args, "--out", tmp], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL
        )
        time.sleep(wait)
        t0 = time.perf_counter()
        proc.send_signal(signal.SIGINT)
        code = proc.wait()
        dt = time.perf_counter() - t0
        status = json.loads((Path(tmp) / "run.json").read_text())["status"]
    return dt, code, status


if __name__ == "__main__":
    os.environ.setdefault("NUMBA_NUM_THREADS", "2")
    for name, args in CASES.items():
        times = [measure(args, WAIT.get(name, 4.0)) for _ in range(3)]
        worst = max(t for t, _, _ in times)
        print(f"{name:32s} SIGINT -> exit: worst {worst:.3f} s of 3, exit codes {[c for _, c, _ in times]}, "
              f"manifest {[s for _, _, s in times]}")  # fmt: skip
