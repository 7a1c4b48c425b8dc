"""Speed of the plant stepper: compiled vs plain Python, a 10 s run, and start-up from the Numba cache.

    python benchmarks/bench_plant.py [--json out.json]

Measures, in one run on one core (the stepper is single-threaded):
  1. ns per plant step of the compiled stepper (``loops.advance``, 10⁶ steps, best of 5, after warm-up);
  2. ns per plant step of the same algorithm run by the Python interpreter (``plant.step.py_func``, with the
     ``py_func`` of every compiled helper it calls), on plain Python lists (the fastest way to run it
     interpreted) and on NumPy arrays, and the ratios; also the interpreted step that calls sin/cos every step
     (``plant.step_exact``, which is faster interpreted: the recurrence's arithmetic costs the interpreter more
     than two C calls);
  3. wall time of ``simulate`` for 10 s of simulated time (10⁶ steps, recording every 1 ms) after warm-up;
  4. a fresh interpreter importing stickslip and running a short simulation twice in a row: wall time and
     Numba cache hits/misses of the second one (it must load from the cache, not recompile).
"""

from __future__ import annotations

import argparse
import contextlib
import json
import operator
import os
import subprocess
import sys
import textwrap
import time

import numpy as np
from numba.core.registry import CPUDispatcher

from stickslip import RobotParams, motor_speed, simulate
from stickslip.robot import loops, plant


def best_of(fn, repeats: int) -> float:
    best = float("inf")
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t0)
    return best


def compiled_ns_per_step(n_steps: int = 1_000_000) -> float:
    p = plant.pack_params(RobotParams())
    w = float(motor_speed(3.0))
    aux = np.zeros(plant.N_AUX)
    s = plant.initial_state()
    loops.advance(s, p, w, -w, 10, plant.PLANT_DT, aux)  # warm-up (loads or compiles)

    def run() -> None:
        loops.advance(plant.initial_state(), p, w, -w, n_steps, plant.PLANT_DT, aux)

    return best_of(run, 5) / n_steps * 1e9


@contextlib.contextmanager
def interpreted(module, names):
    """Within the block, the compiled functions ``names`` of ``module`` and every compiled function of the module
    they call are replaced by their ``py_func``, and the module's ``_divide`` by ``/``: the whole step runs in
    the interpreter, as plain Python would write it."""
    saved = {}
    todo = list(names)
    while todo:
        name = todo.pop()
        obj = getattr(module, name, None)
        if name in saved or not isinstance(obj, CPUDispatcher):
            continue
        saved[name] = obj
        todo.extend(obj.py_func.__code__.co_names)
    divide = getattr(module, "_divide", None)
    try:
        for name, obj in saved.items():
            setattr(module, name, obj.py_func)
        if divide is not None:  # the ufunc the compiled step divides with is slow on Python floats: use /
            module._divide = operator.truediv
        yield {name: getattr(module, name) for name in names}
    finally:
        for name, obj in saved.items():
            setattr(module, name, obj)
        if divide is not None:
            module._divide = divide


def python_ns_per_step(n_steps: int = 20_000, lists: bool = True, name: str = "step") -> float:
    p = plant.pack_params(RobotParams())
    w = float(motor_speed(3.0))
    aux = np.zeros(plant.N_AUX)
    s = plant.initial_state()
    if lists:  # plain Python lists index faster than NumPy arrays in the interpreter
        p, aux, s = p.tolist(), aux.tolist(), s.tolist()
    dt = plant.PLANT_DT
    with interpreted(plant, [name]) as funcs:
        step = funcs[name]

        def run() -> None:
            for _ in range(n_steps):
                step(s, p, w, -w, dt, aux)

        return best_of(run, 3) / n_steps * 1e9


def simulate_10s_wall() -> float:
    simulate(voltages=(3.0, -3.0), t_end=0.01, record_every=100)  # warm-up
    return best_of(lambda: simulate(voltages=(3.0, -3.0), t_end=10.0, record_every=100), 3)


_FRESH = textwrap.dedent(
    """
    import json, time
    t0 = time.perf_counter()
    import stickslip
    from stickslip.robot import loops
    t1 = time.perf_counter()
    stickslip.simulate(voltages=(3.0, -3.0), t_end=0.01)
    t2 = time.perf_counter()
    s = loops.integrate.stats
    print(json.dumps({"import_s": t1 - t0, "first_call_s": t2 - t1,
                      "cache_hits": sum(s.cache_hits.values()), "cache_misses": sum(s.cache_misses.values())}))
    """
)


def fresh_process() -> dict[str, float]:
    env = dict(os.environ)
    out = {}
    for attempt in ("first", "second"):
        t0 = time.perf_counter()
        res = subprocess.run([sys.executable, "-c", _FRESH], capture_output=True, text=True, env=env, check=True)
        info = json.loads(res.stdout.strip().splitlines()[-1])
        info["process_wall_s"] = time.perf_counter() - t0
        out[attempt] = info
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--json", help="also write the figures to this JSON file")
    args = parser.parse_args()

    compiled = compiled_ns_per_step()
    python = python_ns_per_step()
    python_numpy = python_ns_per_step(5_000, lists=False)
    python_exact = python_ns_per_step(name="step_exact")
    wall10 = simulate_10s_wall()
    fresh = fresh_process()
    results = {
        "compiled_ns_per_step": compiled,
        "python_ns_per_step": python,
        "python_numpy_ns_per_step": python_numpy,
        "speedup": python / compiled,
        "python_sincos_ns_per_step": python_exact,
        "speedup_vs_sincos": python_exact / compiled,
        "simulate_10s_wall_s": wall10,
        "fresh_process": fresh,
    }
    print(f"compiled stepper      : {compiled:8.1f} ns/step")
    print(f"plain-Python stepper  : {python:8.1f} ns/step   ({python / compiled:.0f}x slower; Python lists)")
    print(f"same, on NumPy arrays : {python_numpy:8.1f} ns/step   ({python_numpy / compiled:.0f}x slower)")
    print(
        f"plain Python, sin/cos every step (step_exact): {python_exact:8.1f} ns/step   "
        f"({python_exact / compiled:.0f}x slower; Python lists)"
    )
    print(f"simulate 10 s (1e6 steps, record every 1 ms): {wall10:.3f} s wall")
    for k, v in fresh.items():
        print(
            f"fresh process ({k}): import {v['import_s']:.2f} s, first simulate {v['first_call_s']:.3f} s, "
            f"Numba cache hits {v['cache_hits']}, misses {v['cache_misses']}, process {v['process_wall_s']:.2f} s"
        )
    if args.json:
        with open(args.json, "w") as fh:
            json.dump(results, fh, indent=2)


if __name__ == "__main__":
    main()
