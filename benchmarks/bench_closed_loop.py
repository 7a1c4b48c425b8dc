"""Wall time of a 20 s closed-loop run of the robot (paper Fig. 11), after warm-up, on one core.

    python benchmarks/bench_closed_loop.py

Runs the `translate` scenario (x_d = 20 mm) with the neural controllers and identifiers, and with fixed PIDs,
through the phase-aware allocation (default) and the mixer: 2 000 controller samples, 2·10⁶ plant steps each.
Prints the best of 5 and the cost per plant step.
"""

from __future__ import annotations

import time

from stickslip import RobotParams
from stickslip.control.design import default_design, make_controllers
from stickslip.studies.scenarios import SCENARIOS, run_once, scenario_settings


def main() -> None:
    sc = SCENARIOS["translate"]
    params = RobotParams()
    design = default_design()
    for allocation in ("phase", "mixer"):
        settings = scenario_settings(sc, params, design.ts, allocation=allocation)
        _bench(sc, params, design, settings, allocation)


def _bench(sc, params, design, settings, allocation) -> None:  # type: ignore[no-untyped-def]
    for kind in ("neural", "fixed"):
        run_once(sc, params, settings, design, make_controllers(design, kind), 1.0)  # warm-up
        best = float("inf")
        for _ in range(5):
            pair = make_controllers(design, kind)
            t0 = time.perf_counter()
            run_once(sc, params, settings, design, pair, 20.0)
            best = min(best, time.perf_counter() - t0)
        steps = 20.0 / settings.dt
        print(
            f"{allocation:>6} allocation, {kind:>6}: 20 s closed loop in {best:.3f} s wall "
            f"({best / steps * 1e9:.0f} ns per plant step)"
        )


if __name__ == "__main__":
    main()
