"""Peak memory of a 60 s recorded closed-loop run, above the interpreter's baseline after imports.

    python benchmarks/bench_memory.py [--t-end 60] [--json out.json]

The run: the ``translate`` scenario (:data:`stickslip.studies.scenarios.SCENARIOS`) with the neural
controller, its default loop settings (phase-aware allocation) and its default recording (the loop log, one
row per controller sample), for ``--t-end`` seconds, twice in one fresh interpreter after ``import stickslip``.
Before the first run a 0.1 ms ``simulate`` initialises Numba (its first compiled call costs tens of MB, for
any compiled function, independent of the run) and is measured on its own; the first run also loads the loop's
compiled code from Numba's cache and builds (or loads) the allocator's phase map; the second is the run alone.
Two measures of each:

- resident set size: the process's peak (``VmHWM`` in ``/proc/self/status``) minus its resident size after
  the imports (first run) or at the run's start (second), which counts every allocation (Python, NumPy,
  Numba's loaded code, the C runtime); the first run's figure is the one compared with the issue's target
  (≤ 50 MB above the baseline after imports);
- ``tracemalloc``: the peak of memory allocated through Python's allocators (NumPy arrays included) during the
  run, above what was allocated at its start.
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import textwrap

_CHILD = textwrap.dedent(
    """
    import json, sys, tracemalloc

    def status(key):
        with open("/proc/self/status") as fh:
            for line in fh:
                if line.startswith(key + ":"):
                    return int(line.split()[1]) * 1024
        raise KeyError(key)

    import stickslip  # noqa: F401
    from stickslip.control.design import default_design, make_controllers
    from stickslip.studies.scenarios import SCENARIOS, run_once, scenario_settings
    from stickslip.robot.params import RobotParams

    t_end = float(sys.argv[1])

    def run(t):
        sc = SCENARIOS["translate"]
        design = default_design(seed=0)
        params = sc.plant(RobotParams())
        settings = scenario_settings(sc, params, design.ts)
        return run_once(sc, params, settings, design, make_controllers(design, "neural"), t)

    def measured(t):
        rss = status("VmRSS")
        tracemalloc.start()
        before, _ = tracemalloc.get_traced_memory()
        result = run(t)
        _, peak = tracemalloc.get_traced_memory()
        tracemalloc.stop()
        return {"rss_before_bytes": rss, "hwm_bytes": status("VmHWM"), "tracemalloc_peak_bytes": peak - before,
                "samples": int(result.n), "signals_bytes": int(sum(a.nbytes for a in result.signals.values()))}

    imported = status("VmRSS")
    stickslip.simulate(voltages=(3.0, -3.0), t_end=1e-4)  # one step loop: initialises Numba, loads the plant
    numba_ready = status("VmRSS")
    first = measured(t_end)  # loads the compiled code from Numba's cache and builds (or loads) the phase map
    second = measured(t_end)  # the run alone
    print(json.dumps({"t_end_s": t_end, "rss_after_imports_bytes": imported, "rss_numba_ready_bytes": numba_ready,
                      "first": first, "second": second}))
    """
)


def measure(t_end: float) -> dict:
    out = subprocess.run([sys.executable, "-c", _CHILD, str(t_end)], capture_output=True, text=True, check=True)
    return json.loads(out.stdout.strip().splitlines()[-1])


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--t-end", type=float, default=60.0, help="simulated time [s] (default 60)")
    parser.add_argument("--json", help="also write the figures to this JSON file")
    args = parser.parse_args()
    r = measure(args.t_end)
    mb = 1e6
    first, second = r["first"], r["second"]
    base = r["rss_after_imports_bytes"]
    r["first_rss_peak_above_imports_bytes"] = first["hwm_bytes"] - base
    r["numba_init_bytes"] = r["rss_numba_ready_bytes"] - base
    r["second_rss_peak_above_its_start_bytes"] = second["hwm_bytes"] - second["rss_before_bytes"]
    print(
        f"translate scenario, {r['t_end_s']:g} s closed loop ({first['samples']} logged samples, "
        f"{first['signals_bytes'] / mb:.2f} MB of signals), fresh interpreter, RSS {base / mb:.1f} MB "
        "after imports"
    )
    print(
        f"first run : peak RSS {r['first_rss_peak_above_imports_bytes'] / mb:6.2f} MB above the baseline after "
        f"imports (tracemalloc peak {first['tracemalloc_peak_bytes'] / mb:.2f} MB)"
    )
    print(
        f"            of which {r['numba_init_bytes'] / mb:.2f} MB is Numba's initialisation at the first "
        "compiled call (a 0.1 ms simulate before the run)"
    )
    print(
        f"second run: peak RSS {r['second_rss_peak_above_its_start_bytes'] / mb:6.2f} MB above its start "
        f"(tracemalloc peak {second['tracemalloc_peak_bytes'] / mb:.2f} MB): the run alone"
    )
    if args.json:
        with open(args.json, "w") as fh:
            json.dump(r, fh, indent=2)


if __name__ == "__main__":
    main()
