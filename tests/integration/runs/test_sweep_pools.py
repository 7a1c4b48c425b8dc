"""Sweeps on process pools and Dask: equal numbers on every executor, killed workers, Ctrl-C of the command
line, workers that exit with the sweep (issue 8)."""

from __future__ import annotations

import contextlib
import json
import os
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import numpy as np
import pytest

from stickslip.runs.sweep import CASES, DATASET, load_sweep, sweep
from tests import helpers

DRIVE = {"t_end": 0.3, "t_steady": 0.1}


def _same(a, b) -> None:  # type: ignore[no-untyped-def]
    metrics = [v for v in a.data_vars if v not in ("elapsed", "case_id", "status", "error")]
    assert metrics == [v for v in b.data_vars if v not in ("elapsed", "case_id", "status", "error")]
    for v in metrics:
        np.testing.assert_array_equal(a[v].values, b[v].values, err_msg=v)  # NaN == NaN, else bit equal


def test_closed_loop_sweep_is_bit_identical_serial_and_on_two_processes() -> None:
    # tau_m does not change the allocator's phase map (the map normalises the lag): one map for every case
    kw = {"grid": {"tau_m": "0,0.01"}, "seeds": 2, "options": {"t_end": 0.3, "tune_evals": 1}}
    serial = sweep("translate", workers=1, show_progress=False, **kw).dataset
    pooled = sweep("translate", workers=2, show_progress=False, **kw).dataset
    assert serial["neural.translation.iae"].dims == ("tau_m", "seed")
    assert np.all(np.isfinite(serial["neural.translation.iae"].values))
    _same(serial, pooled)
    # the seed matters: different initial weights give different neural runs
    iae = serial["neural.translation.iae"].values
    assert not np.array_equal(iae[:, 0], iae[:, 1])


def test_dask_local_cluster_gives_the_same_numbers() -> None:
    distributed = pytest.importorskip("distributed")
    kw = {"grid": {"mu": "0.2,0.3,0.4"}, "options": DRIVE}
    serial = sweep("drive", workers=1, show_progress=False, **kw).dataset
    cluster = distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, host="127.0.0.1",
                                       dashboard_address=None)  # fmt: skip
    with cluster, distributed.Client(cluster) as client:
        on_dask = sweep("drive", executor=client, show_progress=False, **kw).dataset
    _same(serial, on_dask)


def _kill_one_worker_after_a_case(out: Path, killed: list[int]) -> threading.Thread:
    """A started thread that SIGKILLs one local worker of this process (as the system's OOM killer would) once
    the sweep into ``out`` has written its first case, and notes its pid in ``killed``."""

    def killer() -> None:
        deadline = time.monotonic() + 60
        while time.monotonic() < deadline and not killed:
            done = len(list((out / CASES).glob("*.json"))) if (out / CASES).is_dir() else 0
            workers = helpers.pool_workers(os.getpid())
            if done >= 1 and workers:
                os.kill(workers[0], signal.SIGKILL)
                killed.append(workers[0])
            time.sleep(0.02)

    thread = threading.Thread(target=killer, daemon=True)
    thread.start()
    return thread


@pytest.mark.skipif(not Path("/proc").is_dir(), reason="needs /proc to find the workers")
def test_a_killed_worker_loses_no_case(tmp_path: Path) -> None:
    """SIGKILL one local worker mid-sweep (as the system's OOM killer would): the pool is restarted, the cases
    that were running run again, and every case completes with the numbers of a serial run."""
    kw = {"grid": {"mu": "0.2:0.45:6"}, "options": {"t_end": 8.0, "t_steady": 0.1}, "show_progress": False}
    killed: list[int] = []
    thread = _kill_one_worker_after_a_case(tmp_path / "o", killed)
    res = sweep("drive", workers=2, out=tmp_path / "o", **kw)
    thread.join()
    assert killed, "no worker was found to kill"
    assert set(res.dataset.status.values) == {"complete"}, res.dataset.error.values
    _same(res.dataset, sweep("drive", workers=1, **kw).dataset)


@pytest.mark.skipif(not Path("/proc").is_dir(), reason="needs /proc to find the workers")
def test_a_shared_pool_survives_a_killed_worker_from_one_sweep_to_the_next(tmp_path: Path) -> None:
    """A run of several sweeps on one pool (the benchmark's): a worker killed in the first restarts the shared
    pool, every case of both sweeps completes (a plain ProcessPoolExecutor would fail every later case)."""
    from stickslip.runs.executors import SharedPool

    kw = {"grid": {"mu": "0.2:0.45:6"}, "options": {"t_end": 8.0, "t_steady": 0.1}, "show_progress": False}
    killed: list[int] = []
    shared = SharedPool(2)
    thread = _kill_one_worker_after_a_case(tmp_path / "a", killed)
    try:
        first = sweep("drive", executor=shared, out=tmp_path / "a", **kw)
        thread.join()
        second = sweep("drive", executor=shared, grid={"mu": "0.3,0.4"}, options=DRIVE, show_progress=False)
    finally:
        shared.close(kill=False)
    assert killed and shared.restarts >= 1
    assert set(first.dataset.status.values) == {"complete"}, first.dataset.error.values
    assert set(second.dataset.status.values) == {"complete"}


def _killing_measure(params, options):  # type: ignore[no-untyped-def]
    """ve = -1 kills its worker every time; ve = 2 kills it the first time only (a stray kill)."""
    import tempfile

    ve = float(options["ve"])
    marker = Path(tempfile.gettempdir()) / f"stickslip-die-once-{int(options['token'])}"
    if ve == 2.0 and not marker.exists():
        marker.touch()
        os.kill(os.getpid(), signal.SIGKILL)
    if ve == -1.0:
        os.kill(os.getpid(), signal.SIGKILL)
    return {"ve_squared": ve**2}


def test_a_case_that_kills_its_worker_every_time_fails_and_a_stray_kill_is_survived() -> None:
    """A case that breaks the pool while it runs alone runs once more (the first death may be a stray kill);
    the second time it is recorded as failed, with its reason, and every other case completes."""
    import tempfile

    from stickslip.runs.dispatch import LONE_BREAKS
    from stickslip.runs.experiment import REGISTRY, Option, register

    register("killer-test", "test only", measure=_killing_measure, ve=Option(0.0, "a number", low=-3.0, high=3.0),
             token=Option(0, "marker file's number", low=0, high=1e9))(lambda ctx: [])  # fmt: skip
    token = int.from_bytes(os.urandom(3), "big")
    try:
        res = sweep("killer-test", grid={"ve": "-1,0,1,2"}, options={"token": token}, workers=2,
                    show_progress=False)  # fmt: skip
    finally:
        REGISTRY.pop("killer-test")
        (Path(tempfile.gettempdir()) / f"stickslip-die-once-{token}").unlink(missing_ok=True)
    ds = res.dataset
    assert list(ds.status.values) == ["failed", "complete", "complete", "complete"], ds.error.values
    assert f"died running this case alone, {LONE_BREAKS} times" in str(ds.error.values[0])
    assert list(ds.ve_squared.values[1:]) == [0.0, 1.0, 4.0]


@pytest.mark.slow
def test_fifty_worker_kills_never_leave_the_sweep_waiting(tmp_path: Path) -> None:
    """50 SIGKILLs of a local worker in one 2-worker sweep (each once a case has finished since the last): the
    sweep always goes on (a watchdog ends the test process if it waits 10 min), every case is complete or
    recorded as lost with its reason, and ``resume`` completes the lost ones."""
    import faulthandler

    kw = {"grid": {"mu": "0.15:0.45:128"}, "options": DRIVE, "show_progress": False}
    out = tmp_path / "o"
    kills: list[int] = []
    stop = threading.Event()

    def done() -> int:
        return len(list((out / CASES).glob("*.json"))) if (out / CASES).is_dir() else 0

    def killer() -> None:
        last = -1
        while not stop.is_set() and len(kills) < 50:
            workers = helpers.pool_workers(os.getpid())
            if workers and done() > last:
                last = done()
                with contextlib.suppress(ProcessLookupError):
                    os.kill(workers[len(kills) % len(workers)], signal.SIGKILL)
                    kills.append(last)
            time.sleep(0.01)

    faulthandler.dump_traceback_later(600, exit=True)  # a hang fails the run instead of stalling CI
    try:
        thread = threading.Thread(target=killer, daemon=True)
        thread.start()
        res = sweep("drive", workers=2, out=out, **kw)
        stop.set()
        thread.join()
        statuses = list(res.dataset.status.values.ravel())
        errors = res.dataset.error.values.ravel()
        lost = [str(e) for e, st in zip(errors, statuses, strict=True) if st != "complete"]
        assert all("worker process died" in e for e in lost), lost
        print(f"\n{len(kills)} worker kills, {len(lost)} of 128 cases lost and resumed")
        again = sweep("drive", workers=2, out=out, resume=True, **kw)
    finally:
        faulthandler.cancel_dump_traceback_later()
    assert len(kills) >= 50, f"only {len(kills)} kills landed"
    assert set(again.dataset.status.values.ravel()) == {"complete"}


def test_ctrl_c_keeps_finished_cases_and_resume_finishes(tmp_path: Path) -> None:
    """A real SIGINT to ``stickslip sweep``: exit 130 within a second or two, no resource-tracker warning,
    every case file whole, no dataset; ``--resume`` computes only the missing cases and gives the uninterrupted
    numbers."""
    out = tmp_path / "o"
    cmd = [sys.executable, "-m", "stickslip.cli", "sweep", "drive", "--grid", "mu=0.2:0.45:12", "--opt",
           "t_end=8", "--opt", "t_steady=0.1", "--workers", "2", "--out", str(out)]  # fmt: skip
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline and len(list((out / CASES).glob("*.json")) if (out / CASES).is_dir()
                                               else []) < 2:  # fmt: skip
        time.sleep(0.02)
    sent = time.monotonic()
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=30)
    latency = time.monotonic() - sent
    assert proc.returncode == 130, err
    assert "--resume" in err and latency < 5.0
    assert "leaked semaphore" not in err  # the terminated workers unlink what they created
    kept = list((out / CASES).glob("*.json"))
    assert 2 <= len(kept) < 12 and not (out / DATASET).exists()
    for path in kept:
        assert json.loads(path.read_text())["status"] == "complete"
    assert json.loads((out / "run.json").read_text())["status"] == "failed"
    resumed = subprocess.run([*cmd, "--resume"], capture_output=True, text=True, timeout=300)
    assert resumed.returncode == 0, resumed.stderr
    assert f"{12 - len(kept)} of 12 cases to run" in resumed.stderr
    fresh = sweep("drive", grid={"mu": "0.2:0.45:12"}, options={"t_end": 8.0, "t_steady": 0.1}, workers=1,
                  show_progress=False)  # fmt: skip
    _same(fresh.dataset, load_sweep(out))


def test_a_script_without_the_main_guard_stops_with_a_reason(tmp_path: Path) -> None:
    script = tmp_path / "noguard.py"
    script.write_text('import stickslip\nstickslip.sweep("drive", grid={"mu": "0.2,0.3"}, '
                      'options={"t_end": 0.3, "t_steady": 0.1}, workers=2, show_progress=False)\n')  # fmt: skip
    proc = subprocess.run([sys.executable, str(script)], capture_output=True, text=True, timeout=180)
    assert proc.returncode != 0
    assert "if __name__ == '__main__':" in proc.stderr.strip().splitlines()[-1]


@pytest.mark.skipif(not Path("/proc").is_dir(), reason="needs /proc to find the workers")
def test_workers_exit_when_the_sweep_is_killed(tmp_path: Path) -> None:
    out = tmp_path / "o"
    cmd = [sys.executable, "-m", "stickslip.cli", "sweep", "drive", "--grid", "mu=0.2:0.45:8", "--opt",
           "t_end=20", "--opt", "t_steady=0.1", "--workers", "2", "--out", str(out)]  # fmt: skip
    proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    deadline = time.monotonic() + 120
    workers: list[int] = []
    while time.monotonic() < deadline and not (workers and list((out / CASES).glob("*.json"))
                                                if (out / CASES).is_dir() else False):  # fmt: skip
        workers = helpers.pool_workers(proc.pid)
        time.sleep(0.05)
    assert workers
    proc.kill()
    proc.wait()
    deadline = time.monotonic() + 10
    while time.monotonic() < deadline and any(Path(f"/proc/{w}").exists() for w in workers):
        time.sleep(0.1)
    alive = [w for w in workers if Path(f"/proc/{w}").exists()
             and "zombie" not in Path(f"/proc/{w}/status").read_text().lower()]  # fmt: skip
    assert not alive
