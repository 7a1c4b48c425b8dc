"""Sweep throughput: serial against 2 local worker processes, and the overhead of Dask per case.

    python benchmarks/bench_sweep.py [--cases 32] [--case-seconds 1.0] [--json out.json]

Measured in one run, on the same cases (open-loop ``drive`` cases, whose length is calibrated so that one case
takes about ``--case-seconds`` of wall time on this machine):
  1. wall time of the sweep run serially in this process (``workers=1``);
  2. the same sweep on 2 local worker processes (``workers=2``, pool start-up included): cases/s, speed-up and
     parallel efficiency (speed-up / 2);
  3. the same sweep on a Dask ``LocalCluster`` of 2 single-threaded worker processes on loopback (cluster
     start-up excluded, reported apart): its wall time against the local pool's, and the overhead per case,
     (wall × workers − Σ case time) / cases, for both.
The three runs must give the same numbers bit for bit (checked here too).
"""

from __future__ import annotations

import argparse
import json
import time

import numpy as np

from stickslip.experiments.drive import drive_rates
from stickslip.robot.params import RobotParams
from stickslip.runs.experiment import get
from stickslip.runs.sweep import sweep


def calibrate(case_seconds: float) -> float:
    """A drive length [s of simulated time] whose case takes about ``case_seconds`` of wall time."""
    opts = get("drive").parse_options({"t_end": 2.0, "t_steady": 0.1})
    drive_rates(RobotParams(), opts)  # warm-up: Numba cache
    t0 = time.perf_counter()
    drive_rates(RobotParams(), opts)
    per_sim_second = (time.perf_counter() - t0) / 2.0
    return round(case_seconds / per_sim_second, 1)


def timed(**kw: object) -> tuple[float, object]:
    t0 = time.perf_counter()
    res = sweep("drive", show_progress=False, **kw)  # type: ignore[arg-type]
    return time.perf_counter() - t0, res


def overhead_per_case(wall: float, workers: int, res: object) -> float:
    """(wall × workers − Σ case wall time) / cases [s]: what running a case costs beyond the case itself."""
    elapsed = np.asarray(res.dataset.elapsed.values, dtype=float)  # type: ignore[attr-defined]
    return (wall * workers - float(np.nansum(elapsed))) / elapsed.size


def same(a: object, b: object) -> bool:
    da, db = a.dataset, b.dataset  # type: ignore[attr-defined]
    names = [v for v in da.data_vars if v not in ("elapsed", "case_id", "status", "error")]
    return all(np.array_equal(da[v].values, db[v].values, equal_nan=True) for v in names)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cases", type=int, default=32)
    ap.add_argument("--case-seconds", type=float, default=1.0)
    ap.add_argument("--json", default=None)
    args = ap.parse_args()

    t_end = calibrate(args.case_seconds)
    kw = {"grid": {"mu": f"0.2:0.5:{args.cases}"}, "options": {"t_end": t_end, "t_steady": 0.1}}
    t_serial, serial = timed(workers=1, **kw)
    t_pool, pooled = timed(workers=2, **kw)
    out = {
        "cases": args.cases,
        "drive_t_end_s": t_end,
        "mean_case_s": float(np.mean(serial.dataset.elapsed.values)),  # type: ignore[attr-defined]
        "serial_s": t_serial,
        "pool2_s": t_pool,
        "pool2_cases_per_s": args.cases / t_pool,
        "serial_cases_per_s": args.cases / t_serial,
        "speedup_2_workers": t_serial / t_pool,
        "parallel_efficiency": t_serial / t_pool / 2,
        "pool_overhead_per_case_s": overhead_per_case(t_pool, 2, pooled),
        "pool_same_numbers": same(serial, pooled),
    }
    try:
        import distributed
    except ImportError:
        print("distributed not installed: the Dask part is skipped (pip install 'stickslip[dask]')")
    else:
        t0 = time.perf_counter()
        cluster = distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, host="127.0.0.1",
                                           dashboard_address=None)  # fmt: skip
        client = distributed.Client(cluster)
        client.run(drive_rates, RobotParams(), get("drive").parse_options({"t_end": 0.2, "t_steady": 0.1}))
        out["dask_cluster_start_s"] = time.perf_counter() - t0
        t_dask, on_dask = timed(executor=client, **kw)
        client.close()
        cluster.close()
        out.update(
            dask_s=t_dask,
            dask_cases_per_s=args.cases / t_dask,
            dask_vs_pool=t_dask / t_pool - 1.0,
            dask_overhead_per_case_s=overhead_per_case(t_dask, 2, on_dask),
            dask_overhead_fraction=overhead_per_case(t_dask, 2, on_dask) / out["mean_case_s"],
            dask_same_numbers=same(serial, on_dask),
        )
    for key, value in out.items():
        print(f"{key:>28}: {value:.4g}" if isinstance(value, float) else f"{key:>28}: {value}")
    if args.json:
        with open(args.json, "w") as fh:
            json.dump(out, fh, indent=2)


if __name__ == "__main__":
    main()
