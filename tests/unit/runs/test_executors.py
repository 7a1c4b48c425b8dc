"""Pools that always end: the orderly shutdown of a pool has a timeout, then its workers are terminated."""

from __future__ import annotations

import os
import signal
import threading
import time

from stickslip.runs import executors


class _Proc:
    def __init__(self) -> None:
        self.terminated = self.joined = False

    def terminate(self) -> None:
        self.terminated = True

    def join(self, timeout: float | None = None) -> None:
        self.joined = True


class _StuckPool:
    """An executor whose orderly shutdown never returns (as a pool whose idle worker was killed can)."""

    def __init__(self) -> None:
        self._processes = {1: _Proc(), 2: _Proc()}
        self.kill_calls = 0

    def shutdown(self, wait: bool = True, cancel_futures: bool = False) -> None:
        if wait:
            threading.Event().wait()  # for ever
        self.kill_calls += 1


def _ends_within(seconds: float, func) -> float:  # type: ignore[no-untyped-def]
    t0 = time.perf_counter()
    worker = threading.Thread(target=func, daemon=True)
    worker.start()
    worker.join(seconds)
    assert not worker.is_alive(), f"still waiting after {seconds} s"
    return time.perf_counter() - t0


def test_a_shutdown_that_never_returns_ends_with_its_workers_terminated() -> None:
    pool = _StuckPool()
    took = _ends_within(10.0, lambda: executors.stop_executor(pool, kill=False, timeout=0.3))  # type: ignore[arg-type]
    assert 0.3 <= took < 5.0
    assert all(p.terminated and p.joined for p in pool._processes.values())


def test_ctrl_c_stops_at_once_and_an_orderly_shutdown_that_returns_terminates_nothing() -> None:
    pool = _StuckPool()
    assert _ends_within(5.0, lambda: executors.stop_executor(pool, kill=True)) < 1.0  # type: ignore[arg-type]
    assert pool.kill_calls == 1 and all(p.terminated for p in pool._processes.values())
    quick = _StuckPool()
    quick.shutdown = lambda wait=True, cancel_futures=False: None  # type: ignore[method-assign]
    executors.stop_executor(quick, kill=False, timeout=5.0)  # type: ignore[arg-type]
    assert not any(p.terminated for p in quick._processes.values())


def test_a_real_pool_whose_idle_worker_was_killed_still_shuts_down() -> None:
    pool = executors.local_pool(2)
    assert list(pool.map(abs, [-1, -2, -3, -4])) == [1, 2, 3, 4]
    victim = next(iter(pool._processes))  # type: ignore[attr-defined]
    os.kill(victim, signal.SIGKILL)
    time.sleep(0.2)
    assert _ends_within(15.0, lambda: executors.stop_executor(pool, kill=False, timeout=3.0)) < 15.0


def _die_once(marker: str, x: int) -> int:
    """Kill this worker the first time it runs (as the system's OOM killer would), else return ``x``."""
    if not os.path.exists(marker):
        open(marker, "w").close()
        os.kill(os.getpid(), signal.SIGKILL)
    return 2 * x


def test_a_shared_pool_whose_worker_died_runs_the_map_again_on_a_fresh_pool(tmp_path) -> None:
    shared = executors.SharedPool(2)
    try:
        first = shared.pool
        marker = str(tmp_path / "died")
        assert shared.map(_die_once, [marker] * 4, [1, 2, 3, 4]) == [2, 4, 6, 8]
        assert os.path.exists(marker) and shared.restarts == 1 and shared.pool is not first
        assert shared.restart(first) is shared.pool and shared.restarts == 1  # a stale pool: not restarted twice
        assert shared.map(abs, [-5]) == [5]
    finally:
        shared.close(kill=False)


def test_a_worker_that_cannot_be_started_breaks_the_pool_instead_of_escaping(monkeypatch) -> None:
    """EBADF from the fork server's socket while a worker starts (seen in CI: the fork server died in the middle
    of a 50-kill sweep) is a broken pool, which the sweep restarts, not an OSError that ends the sweep."""
    import concurrent.futures as cf
    import errno

    def refuse(self, fn, /, *args, **kwargs):  # type: ignore[no-untyped-def]
        raise OSError(errno.EBADF, "Bad file descriptor")

    pool = executors.local_pool(1)
    try:
        monkeypatch.setattr(cf.ProcessPoolExecutor, "submit", refuse)
        try:
            pool.submit(abs, -1)
        except cf.process.BrokenProcessPool as err:
            assert "could not be started" in str(err) and "Bad file descriptor" in str(err)
            assert isinstance(err.__cause__, OSError)
        else:
            raise AssertionError("no BrokenProcessPool")
    finally:
        monkeypatch.undo()
        executors.stop_executor(pool, kill=True)


class _RefusingPool(executors.SharedPool):
    """A shared pool whose pools refuse the first ``refusals`` submissions (their workers cannot start), then
    run cases in this process."""

    def __init__(self, refusals: int) -> None:
        self.workers, self.restarts, self.closed, self.refusals = 1, 0, False, refusals
        self.pool = self._make()

    def _make(self):  # type: ignore[no-untyped-def]
        import concurrent.futures as cf

        shared = self

        class Pool(cf.ThreadPoolExecutor):
            def submit(self, fn, /, *args, **kwargs):  # type: ignore[no-untyped-def]
                if shared.refusals:
                    shared.refusals -= 1
                    raise cf.process.BrokenProcessPool("a worker process could not be started (EBADF)")
                return super().submit(fn, *args, **kwargs)

        return Pool(1)

    def restart(self, broken=None):  # type: ignore[no-untyped-def]
        self.pool.shutdown()
        self.pool, self.restarts = self._make(), self.restarts + 1
        return self.pool

    def close(self, *, kill: bool) -> None:
        self.closed = True
        self.pool.shutdown()


def test_refused_submissions_are_retried_on_a_fresh_pool_and_a_pool_that_always_refuses_ends_the_run() -> None:
    from stickslip.runs.dispatch import run_cases
    from stickslip.runs.sweep import plan_sweep

    plan = plan_sweep("drive", grid={"mu": "0.2,0.3"}, options={"t_end": 0.2, "t_steady": 0.1})
    done: list[str] = []
    shared = _RefusingPool(refusals=2)  # two refusals in a row: the third pool runs both cases
    run_cases(plan, plan.cases, shared, 1, lambda case, rec: done.append(rec["status"]))
    assert done == ["complete", "complete"] and shared.restarts == 2
    stuck = _RefusingPool(refusals=10**6)
    raised: list[BaseException] = []

    def run() -> None:
        try:
            run_cases(plan, plan.cases, stuck, 1, lambda case, rec: None)
        except BaseException as err:
            raised.append(err)

    _ends_within(10.0, run)  # before: restarted fresh pools for ever
    assert len(raised) == 1 and isinstance(raised[0], RuntimeError) and stuck.restarts == 2
    assert "could not be started, 3 times in a row" in str(raised[0]) and "EBADF" in str(raised[0])
