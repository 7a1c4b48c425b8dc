"""Where a sweep's cases run: in this process, on a pool of local processes, or on a Dask cluster.

Every case is the same pure function call (:func:`execute_case`) whatever runs it, so serial, local-parallel
and Dask sweeps give the same numbers bit for bit. Local workers are forked from a fresh server process (the
``forkserver`` start method: no threads inherited from the parent), ignore Ctrl-C (the parent handles it and
stops them) and run Numba's parallel loops on one thread each (the cores are shared out between workers, and a
case's result does not depend on the thread count).
"""

from __future__ import annotations

import concurrent.futures as cf
import contextlib
import multiprocessing
import multiprocessing.util
import os
import signal
import socket
import sys
import threading
import time
import traceback
import warnings
from types import FrameType
from typing import TYPE_CHECKING, Any

from stickslip.common.interrupts import deferring_ctrl_c
from stickslip.common.validation import ParameterError

if TYPE_CHECKING:
    from collections.abc import Iterable

    from stickslip.runs.experiment import Measure

__all__ = ["SharedPool", "connect_scheduler", "execute_case", "local_pool", "stop_executor", "worker_count"]

MAX_WORKERS = 256
"""Most local worker processes a sweep starts (it never starts more than it has cases to run)."""
_LOCK = threading.Lock()
"""One case at a time per process: Numba's default threading layer must not be entered from two threads."""


def execute_case(measure: Measure, params: dict[str, float], options: dict[str, Any]) -> dict[str, Any]:
    """Run one sweep case: an experiment's ``measure`` on robot ``params`` with parsed ``options``.

    ``measure`` is the callable itself (a module-level function or a :func:`functools.partial` of one), so it
    pickles to any worker and the worker never looks an experiment up by name.

    Never raises for a failing case: returns a record with ``status`` ``complete`` (``metrics``) or ``failed``
    (``error``: the traceback), the warnings raised, wall time ``elapsed`` [s], host and process id.
    """
    from stickslip.common.atomic import json_safe
    from stickslip.robot.params import RobotParams

    started = time.time()
    t0 = time.perf_counter()
    from stickslip.common.version import __version__

    record: dict[str, Any] = {"host": socket.gethostname(), "pid": os.getpid(), "started": started,
                              "version": __version__}  # fmt: skip
    seen: list[str] = []
    with _LOCK, warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        try:
            metrics = measure(RobotParams(**params), dict(options))
            values = {}
            for name, value in metrics.items():
                if isinstance(value, bool) or not isinstance(value, int | float):
                    raise TypeError(f"metric {name} = {value!r} is not a number")
                values[str(name)] = json_safe(float(value))
            record.update(status="complete", metrics=values, error=None)
        except Exception:
            record.update(status="failed", metrics={}, error=traceback.format_exc())
        for w in caught:
            text = f"{w.category.__name__}: {w.message}"
            if text not in seen:
                seen.append(text)
    record.update(warnings=seen, elapsed=time.perf_counter() - t0)
    return record


def _watch_parent(pid: int) -> None:
    """Exit this worker when the sweep's process ``pid`` is gone (killed with -9, say): no orphans."""
    while True:
        time.sleep(1.0)
        try:
            os.kill(pid, 0)
        except ProcessLookupError:
            os._exit(1)
        except OSError:  # exists, but not ours to signal: still alive
            pass


def _terminated(signum: int, frame: object) -> None:
    """A local worker's SIGTERM (the pool stopping it, :func:`stop_executor`): run the process's exit
    finalizers first, which unlink the semaphores it created (Numba's threading layer makes one, a
    multiprocessing lock, when ``set_num_threads`` launches it), then exit at once. Killed without them, the
    resource tracker found those semaphores leaked and warned about them after every interrupted sweep."""
    with contextlib.suppress(Exception):
        multiprocessing.util._run_finalizers(0)  # type: ignore[attr-defined]
    os._exit(128 + signum)


def _worker_init(parent: int) -> None:
    """Local worker set-up: Ctrl-C is the parent's to handle, SIGTERM exits cleanly (:func:`_terminated`);
    Numba's parallel loops on one thread; exit with the parent."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, _terminated)
    threading.Thread(target=_watch_parent, args=(parent,), daemon=True, name="stickslip-parent-watch").start()
    with contextlib.suppress(Exception):
        import numba

        numba.set_num_threads(1)
        _release_numba_lock()


def _release_numba_lock() -> None:
    """Unlink the named semaphore Numba's threading layer created in this worker (a multiprocessing lock, made
    when ``set_num_threads`` launched the layer) and take it off the resource tracker's list: the worker keeps
    its handle, which is all it needs (it starts no processes), and a worker killed outright (SIGKILL, the OOM
    killer) then leaves nothing for the tracker to find and warn about."""
    from numba.np.ufunc import parallel

    lock = getattr(parallel, "_backend_init_process_lock", None)
    name = getattr(getattr(lock, "_semlock", None), "name", None)
    if not name:
        return
    for finalizer in list(multiprocessing.util._finalizer_registry.values()):  # type: ignore[attr-defined]
        if getattr(finalizer, "_args", None) == (name,):
            finalizer()  # the lock's own clean-up: sem_unlink, then unregister


def worker_count(workers: int | None) -> int:
    """Local workers to use: ``workers``, or every core this process may run on."""
    if workers is None:
        try:
            return max(len(os.sched_getaffinity(0)), 1)
        except AttributeError:  # pragma: no cover - not Linux
            return max(os.cpu_count() or 1, 1)
    if isinstance(workers, bool) or not isinstance(workers, int) or not 1 <= workers <= MAX_WORKERS:
        raise ParameterError(f"--workers {workers!r}; allowed: a whole number 1 ... {MAX_WORKERS} (local "
                             "processes; more cores: --scheduler)")  # fmt: skip
    return workers


class _LocalPool(cf.ProcessPoolExecutor):
    """A process pool whose submissions a Ctrl-C cannot cut in the middle (:func:`deferring_ctrl_c`): Python
    starts a pool's workers as work is submitted, and one whose start was cut would be left running, unknown to
    the pool, reading its semaphores after this process had unlinked them (a traceback after every other
    interrupted sweep)."""

    def submit(self, fn: Any, /, *args: Any, **kwargs: Any) -> cf.Future:
        with deferring_ctrl_c():
            try:
                return super().submit(fn, *args, **kwargs)
            except OSError as err:  # a worker could not be started, e.g. EBADF when the fork server died as it
                # was handed the new worker's pipes: the pool is as good as broken (a restart starts a new one)
                raise cf.process.BrokenProcessPool(f"a worker process could not be started ({err})") from err


def _probe() -> None:
    """The fork server's first process (:func:`local_pool`): it does nothing."""


def local_pool(workers: int, initializer: Any = None, initargs: tuple[Any, ...] = ()) -> cf.ProcessPoolExecutor:
    """A pool of ``workers`` local processes (forkserver start method) set up by :func:`_worker_init`, or by
    ``initializer(*initargs)``, which must call it."""
    ctx: Any
    if "forkserver" in multiprocessing.get_all_start_methods():
        ctx = multiprocessing.get_context("forkserver")
        ctx.set_forkserver_preload(["stickslip.runs.warm"])
        # The first start through the fork server waits for it to import the preloaded modules (seconds under
        # load). A trivial process takes that wait here, where Ctrl-C may cut it (the pool's submissions hold
        # Ctrl-C until they return): cut, it leaves at most a process that ends at once.
        probe = ctx.Process(target=_probe, daemon=True)
        probe.start()
        probe.join()
    else:
        ctx = multiprocessing.get_context("spawn")
    if initializer is None:
        initializer, initargs = _worker_init, (os.getpid(),)
    return _LocalPool(max_workers=workers, mp_context=ctx, initializer=initializer, initargs=initargs)


POOL_LOST = (cf.process.BrokenProcessPool, EOFError, ConnectionError)
"""What a local pool raises when one of its processes died: a worker (BrokenProcessPool), a worker as it
started (EOFError), or the forkserver that starts them (ConnectionRefusedError; the next start replaces it; an
OSError such as EBADF while it was handed a new worker's pipes becomes BrokenProcessPool in the pool's
``submit``)."""


class SharedPool:
    """A local pool that several sweeps and maps of one run share, and that is started again when one of its
    workers dies (a caller's ``ProcessPoolExecutor`` cannot be: a lost worker breaks it for good).

    :func:`~stickslip.runs.dispatch.run_cases` restarts it as it restarts its own pool; :meth:`map` runs again
    on a fresh pool what a dead worker cut. ``close`` it when done (``kill`` on an interrupt)."""

    RETRIES = 3
    """Attempts of one :meth:`map` call, each on a fresh pool after a worker died, before it gives up."""

    def __init__(self, workers: int) -> None:
        self.workers = int(workers)
        self.pool: cf.ProcessPoolExecutor = local_pool(self.workers)
        self.restarts = 0
        self.closed = False
        self._lock = threading.Lock()

    def restart(self, broken: cf.Executor | None = None) -> cf.ProcessPoolExecutor:
        """Stop the current pool's workers and start a new pool; returns it. With ``broken``: only if that is
        still the current pool (two users of a pool that broke restart it once). A closed pool is not started
        again (its users are being stopped, e.g. by Ctrl-C): ``RuntimeError``."""
        with self._lock:
            if self.closed:
                raise RuntimeError("the shared pool was closed")
            if broken is None or self.pool is broken:
                stop_executor(self.pool, kill=True)
                self.pool = local_pool(self.workers)
                self.restarts += 1
            return self.pool

    def map(self, fn: Any, *iterables: Iterable[Any]) -> list[Any]:
        """``list(pool.map(fn, *iterables))``, run again on a fresh pool if a worker dies (each call of ``fn`` must
        be pure: its result does not depend on where or how often it runs)."""
        args = [list(it) for it in iterables]
        for _ in range(self.RETRIES):
            pool = self.pool
            try:
                return list(pool.map(fn, *args))
            except POOL_LOST:
                self.restart(pool)
        raise RuntimeError(f"the local worker processes died {self.RETRIES} times in a row running one map")

    def close(self, *, kill: bool) -> None:
        """Stop the pool (``kill``: at once, for an interrupt); it is not started again after this."""
        with self._lock:
            self.closed = True
        stop_executor(self.pool, kill=kill)


def refuse_nested(executor: Any, workers: int | None) -> None:
    """Refuse a sweep on local processes started from inside a worker process: what a script without the
    ``if __name__ == "__main__":`` guard does when its workers import it (else every worker would start a
    sweep of its own)."""
    frame: FrameType | None = sys._getframe(1)
    importing_main = False  # a worker runs the main script under the name "__mp_main__" while it starts
    while frame is not None and not importing_main:
        importing_main = frame.f_globals.get("__name__") == "__mp_main__"
        frame = frame.f_back
    if executor is None and workers != 1 and (importing_main or multiprocessing.parent_process()):
        raise RuntimeError(
            "stickslip.sweep on local processes was called inside a worker process: the script that calls it "
            "needs the guard  if __name__ == '__main__':  around the call (the workers import the main "
            "module), or workers=1"
        )


TERMINATE_GRACE = 0.3
"""Time [s] the terminated workers get, together, to run their SIGTERM handler and exit; then they are killed
(a worker inside compiled code cannot run it: it would hold Ctrl-C up for as long as its case runs)."""
SHUTDOWN_TIMEOUT = 5.0
"""Longest wait [s] for a pool's orderly shutdown once its work is done; then its workers are terminated."""


def stop_executor(executor: cf.Executor, *, kill: bool, timeout: float = SHUTDOWN_TIMEOUT) -> None:
    """Shut ``executor`` down; with ``kill`` (Ctrl-C), cancel what has not started and stop local workers now.

    Without ``kill`` the orderly shutdown gets ``timeout`` [s]: a pool whose worker was killed can leave
    ``shutdown(wait=True)`` waiting for ever (seen once in 12 kills at high load), so the wait runs in a daemon
    thread and, past the timeout, the workers are terminated as with ``kill``. Never blocks for longer than
    about ``timeout`` + :data:`TERMINATE_GRACE` + 1 s."""
    procs = list((getattr(executor, "_processes", None) or {}).values())
    if not kill:
        waiter = threading.Thread(target=_shutdown, args=(executor, False, True), daemon=True)
        waiter.start()
        waiter.join(timeout)
        if not waiter.is_alive():
            return
    else:
        _shutdown(executor, True)
    # and the workers it was still starting: Python spawns a pool's workers as work is submitted, so one
    # started while Ctrl-C arrived may be missing from the pool's table; left alone, it would read the pool's
    # semaphores after this process unlinked them at exit and print a traceback
    procs = [*procs, *(p for p in multiprocessing.active_children() if p not in procs)]
    for proc in procs:
        with contextlib.suppress(Exception):
            proc.terminate()
    deadline = time.monotonic() + TERMINATE_GRACE
    for proc in procs:
        with contextlib.suppress(Exception):
            proc.join(timeout=max(0.0, deadline - time.monotonic()))
    for proc in procs:  # busy in compiled code, where their SIGTERM handler cannot run: kill them
        with contextlib.suppress(Exception):
            if proc.is_alive():
                proc.kill()
    for proc in procs:
        with contextlib.suppress(Exception):
            proc.join(timeout=1.0)


def _shutdown(executor: cf.Executor, kill: bool, quiet: bool = False) -> None:
    """``executor.shutdown``; ``quiet``: an error is dropped (in the waiting thread, where it could only print)."""
    try:
        try:
            executor.shutdown(wait=not kill, cancel_futures=kill)
        except TypeError:  # an executor without cancel_futures (e.g. Dask's ClientExecutor, which cancels anyway)
            executor.shutdown(wait=not kill)
    except Exception:
        if not quiet:
            raise


def connect_scheduler(address: str, timeout: float = 10.0) -> Any:
    """A ``dask.distributed.Client`` connected to the scheduler at ``address``, or :class:`ParameterError`.

    Needs the ``dask`` extra (``pip install 'stickslip[dask]'``); an unreachable scheduler is refused within
    ``timeout`` [s], before any work.
    """
    try:
        from distributed import Client
    except ImportError:
        raise ParameterError(
            f"--scheduler {address}: Dask is not installed; allowed: install the extra, pip install "
            "'stickslip[dask]', or leave --scheduler out to use the local cores"
        ) from None
    given = address
    text = address.strip()
    if "://" not in text:
        text = "tcp://" + text
    host, sep, port = text.removeprefix("tcp://").rpartition(":")
    if not text.startswith("tcp://") or not sep or not host or not port.isdigit() or not 1 <= int(port) <= 65535:
        raise ParameterError(
            f"--scheduler {address}: not an address this command can use; allowed: tcp://HOST:PORT (or "
            "HOST:PORT) with PORT 1 ... 65535 (TLS needs a Client with its security settings, from Python)"
        )
    address = text
    if True:  # refused at once rather than after the timeout
        try:
            socket.create_connection((host.strip("[]"), int(port)), timeout=timeout).close()
        except OSError as err:
            raise ParameterError(
                f"--scheduler {given}: cannot reach a Dask scheduler at {address} ({err.strerror or err}); "
                "allowed: the address of a running scheduler, e.g. tcp://127.0.0.1:8786"
            ) from None
    try:
        return Client(address, timeout=f"{timeout}s", set_as_default=False)
    except (OSError, TimeoutError, ValueError) as err:
        reason = str(err).strip().splitlines()[0] if str(err).strip() else type(err).__name__
        raise ParameterError(
            f"--scheduler {address}: cannot reach a Dask scheduler there within {timeout:g} s ({reason[:160]}); "
            "allowed: the address of a running scheduler, e.g. tcp://127.0.0.1:8786"
        ) from None


def as_executor(executor: Any) -> tuple[cf.Executor, int]:
    """A ``concurrent.futures.Executor`` for ``executor`` (an Executor, or a Dask Client), and how many cases
    to keep in flight."""
    if isinstance(executor, SharedPool):
        return executor.pool, 2 * executor.workers
    if isinstance(executor, cf.Executor):
        width = getattr(executor, "_max_workers", None) or (os.cpu_count() or 1)
        return executor, 2 * int(width)
    if hasattr(executor, "get_executor") and hasattr(executor, "scheduler_info"):  # a dask.distributed.Client
        try:
            threads = sum(w.get("nthreads", 1) for w in executor.scheduler_info()["workers"].values())
        except Exception:  # the count only sizes the window
            threads = 1
        return executor.get_executor(pure=False), 2 * max(int(threads), 1)
    raise ParameterError(
        f"executor = {executor!r}; allowed: None (local processes), a concurrent.futures.Executor or a "
        "dask.distributed.Client"
    )
