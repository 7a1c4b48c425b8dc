"""Start-up time of the command line: each command run as a whole process several times (median, min) [s].

    python benchmarks/startup.py            # --version, --help, params, list; 5 runs each
    python benchmarks/startup.py --runs 10

``--version``, ``--help`` and ``params`` load neither NumPy, Numba nor xarray (``import stickslip`` is lazy);
``list`` loads the experiments' catalogue, and with it the numerical stack.
"""

from __future__ import annotations

import argparse
import statistics
import subprocess
import sys
import time

COMMANDS = (["--version"], ["--help"], ["params"], ["list"])


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=5, help="runs per command (1-100)")
    a = ap.parse_args()
    if not 1 <= a.runs <= 100:
        ap.error(f"--runs {a.runs}: allowed 1 ... 100")
    for cmd in COMMANDS:
        times = []
        for _ in range(a.runs):
            t0 = time.perf_counter()
            subprocess.run([sys.executable, "-m", "stickslip.cli", *cmd], check=True, capture_output=True)
            times.append(time.perf_counter() - t0)
        print(f"stickslip {' '.join(cmd):10s} median {statistics.median(times):.3f} s  min {min(times):.3f} s")


if __name__ == "__main__":
    main()
