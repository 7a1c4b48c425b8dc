"""How long each command takes to stop after Ctrl-C (SIGINT), at several moments of its run, idle or under load.

    python benchmarks/interrupt_latency.py            # every command, idle machine
    python benchmarks/interrupt_latency.py --load 2   # with 2 busy processes beside it (one per core here)
    python benchmarks/interrupt_latency.py --only sweep benchmark --repeat 3

Starts each command in a fresh folder, waits a given time (its start-up, the phase map, the tuning, the sweep
...), sends SIGINT (``--burst 5``: five, 0.1 s apart, as an impatient user does), and prints the time from the
first signal to the process's exit, the exit code, and whether the folder's manifest says "failed"
(interrupted) rather than "complete". A command still running 30 s after the signal is killed and reported
as a hang.
"""

from __future__ import annotations

import argparse
import json
import os
import signal
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

EXE = Path(sys.executable).with_name("stickslip")
BENCH = ["run", "benchmark", "--opt", "robots=4", "--opt", "seeds=1", "--opt", "tune_evals=4", "--opt",
         "oracle_evals=2", "--opt", "train_t_end=5", "--opt", "t_end=10", "--opt", "oracle_robots=1"]  # fmt: skip
COMMANDS: dict[str, tuple[list[str], tuple[float, ...]]] = {  # name: (arguments, moments of the SIGINT [s])
    "run friction (2000 s)": (
        ["run", "friction", "--opt", "duration=2000", "--opt", "record_interval=0.01"],
        (1.0, 4.0),
    ),
    "run translate (1e4 s)": (["run", "translate", "--opt", "t_end=10000", "--opt", "tune_evals=1"], (2.0, 8.0)),
    "run all --quick": (["run", "all", "--quick"], (2.0, 6.0, 12.0)),
    "sweep drive": (
        ["sweep", "drive", "--grid", "mu=0.2:0.45:12", "--opt", "t_end=20", "--workers", "2"],
        (1.0, 2.0, 2.5, 3.0, 3.5, 4.0, 6.0),
    ),
    "run benchmark": (BENCH, (2.0, 4.0, 6.0, 8.0, 15.0)),
    "reproduce --quick": (["reproduce", "--quick", "--workers", "2"], (3.0, 6.0, 10.0, 15.0, 25.0)),
}
HANG = 30.0  # [s]


def measure(args: list[str], wait: float, burst: int) -> tuple[float, int | str, str]:
    """Seconds from the first SIGINT to exit, the exit code (or "hang"), and the manifest status."""
    with tempfile.TemporaryDirectory() as tmp:
        proc = subprocess.Popen([str(EXE), *args, "--out", tmp], stdout=subprocess.DEVNULL,
                                stderr=subprocess.DEVNULL)  # fmt: skip
        time.sleep(wait)
        t0 = time.perf_counter()
        for i in range(burst):
            if proc.poll() is not None:
                break
            proc.send_signal(signal.SIGINT)
            if i + 1 < burst:
                time.sleep(0.1)
        try:
            code: int | str = proc.wait(timeout=HANG)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait()
            code = "hang"
        dt = time.perf_counter() - t0
        manifests = sorted(Path(tmp).rglob("run.json"))
        try:
            status = json.loads(manifests[0].read_text())["status"] if manifests else "none"
        except (OSError, ValueError, KeyError):
            status = "unreadable"
    return dt, code, status


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--load", type=int, default=0, help="busy processes beside the command")
    ap.add_argument("--burst", type=int, default=1, help="SIGINTs per interrupt, 0.1 s apart")
    ap.add_argument("--repeat", type=int, default=1, help="interrupts per moment")
    ap.add_argument("--only", nargs="*", default=None, help="words of the names of the commands to measure")
    a = ap.parse_args()
    os.environ.setdefault("NUMBA_NUM_THREADS", "2")
    hogs = [subprocess.Popen([sys.executable, "-c", "while True: pass"]) for _ in range(a.load)]
    try:
        print(f"SIGINT x{a.burst} -> exit, load {a.load} busy processes, {a.repeat} per moment")
        for name, (args, moments) in COMMANDS.items():
            if a.only and not any(w in name for w in a.only):
                continue
            rows = [(w, *measure(args, w, a.burst)) for w in moments for _ in range(a.repeat)]
            times = [t for _, t, _, _ in rows]
            print(
                f"{name:24s} median {statistics.median(times):.2f} s, worst {max(times):.2f} s; "
                + ", ".join(f"at {w:g} s: {t:.2f} s (exit {c}, {s})" for w, t, c, s in rows),
                flush=True,
            )
    finally:
        for h in hogs:
            h.kill()


if __name__ == "__main__":
    main()
