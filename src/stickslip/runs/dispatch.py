"""Handing a sweep's cases to where they run (this process, a local pool, any executor, Dask) and their records
back as they finish: progress with an ETA, a lost worker, a broken pool restarted, Ctrl-C."""

from __future__ import annotations

import concurrent.futures as cf
import contextlib
import dataclasses
import sys
import time
from collections.abc import Callable
from typing import Any

from stickslip.common.budget import format_seconds
from stickslip.runs import executors
from stickslip.runs.experiment import Measure
from stickslip.runs.sweep_plan import Case, SweepPlan

__all__ = ["Progress", "cases_word", "run_cases"]


def cases_word(n: int) -> str:
    """ "case" or "cases", for ``n`` of them."""
    return "case" if n == 1 else "cases"


class Progress:
    """Cases done out of the total, with failures and an ETA: a bar on a terminal, else a line every 10 s."""

    def __init__(self, label: str, total: int, done: int, enabled: bool) -> None:
        self.label, self.total = label, total
        self.done, self.failed = done, 0
        self.t_first: float | None = None  # the first case finished now: workers' start-up is not in the ETA
        self.first_done = done
        self._last = 0.0
        try:
            self.tty = sys.stderr.isatty()
        except (AttributeError, ValueError):
            self.tty = False
        self.enabled = enabled

    def update(self, failed: bool) -> None:
        if self.t_first is None:
            self.t_first = time.monotonic()
            self.first_done = self.done + 1
        self.done += 1
        self.failed += int(failed)
        now = time.monotonic()
        if self.enabled and (now - self._last >= (0.2 if self.tty else 10.0) or self.done == self.total):
            self._last = now
            self.draw(now)

    def text(self, now: float) -> str:
        left = self.total - self.done
        since = self.done - self.first_done
        if self.t_first is not None and since > 0:
            eta = (now - self.t_first) / since * left
        else:
            eta = 0.0 if left == 0 else float("nan")
        fail = f", {self.failed} failed" if self.failed else ""
        eta_text = format_seconds(eta) if eta == eta else "?"
        return f"{self.label} {self.done}/{self.total} {cases_word(self.total)}{fail}, ETA {eta_text}"

    def draw(self, now: float) -> None:
        with contextlib.suppress(OSError, ValueError):
            if self.tty:
                width = 24
                filled = int(round(self.done / max(self.total, 1) * width))
                sys.stderr.write(f"\r[{'#' * filled}{'.' * (width - filled)}] {self.text(now)}   ")
            else:
                sys.stderr.write(self.text(now) + "\n")
            sys.stderr.flush()

    def clear(self) -> None:
        if self.enabled and self.tty:
            with contextlib.suppress(OSError, ValueError):
                sys.stderr.write("\r" + " " * 100 + "\r")

    def close(self) -> None:
        if self.enabled and self.tty:
            with contextlib.suppress(OSError, ValueError):
                sys.stderr.write("\n")
                sys.stderr.flush()


def _submit(executor: cf.Executor, measure: Measure, case: Case) -> cf.Future:
    return executor.submit(executors.execute_case, measure, dataclasses.asdict(case.params), case.options)


LONE_BREAKS = 2
"""Times a case may break a local pool while it runs alone before it is recorded as failed (the first may be a
stray kill of its worker; a case that kills its worker every time would otherwise run for ever)."""


def run_cases(
    plan: SweepPlan,
    todo: list[Case],
    executor: Any,
    workers: int,
    on_done: Callable[[Case, dict[str, Any]], None],
) -> None:
    """Run ``todo`` and hand each record to ``on_done`` as it finishes (in completion order).

    Serial in this process for one local worker and no executor. A local pool that breaks (a worker killed
    by the system) is restarted, this call's own or a caller's :class:`~stickslip.runs.executors.SharedPool`;
    the cases that were running then run again one at a time, and one that breaks the pool on its own
    :data:`LONE_BREAKS` times is recorded as failed. Any other executor cannot be restarted: its lost cases
    are recorded as failed.
    """
    measure = plan.measure
    assert measure is not None, "a plan of plan_sweep carries its experiment's measure"
    if executor is None and workers == 1:
        for case in todo:
            on_done(case, executors.execute_case(measure, dataclasses.asdict(case.params), case.options))
        return
    made = executor is None  # this call's own pool: a SharedPool it closes at the end
    if made:
        executor = executors.SharedPool(workers)
    restartable = isinstance(executor, executors.SharedPool)
    ex, window = executors.as_executor(executor)
    queue = list(reversed(todo))
    suspects: list[Case] = []  # were running when a local pool broke: rerun alone
    running: dict[cf.Future, Case] = {}
    restarts = 0  # pool restarts in a row with no case finished in between
    lone: dict[str, int] = {}  # times a case broke the pool while it ran alone
    finished_any = False  # a case of this call finished (its workers can run cases at all)
    progressed = False

    pool_broke = False  # our pool refused a submission: it broke; restart it once its futures have reported
    refusal = ""  # why it last refused one
    refused = 0  # restarts in a row after refused submissions, no case running and none finished in between

    def submit(case: Case) -> None:
        nonlocal pool_broke, refusal
        try:
            running[_submit(ex, measure, case)] = case
        except (*executors.POOL_LOST, RuntimeError) as err:
            if restartable:  # the case never ran: it goes back in the queue
                queue.append(case)
                pool_broke = True
                refusal = f"{type(err).__name__}: {err}"
            else:  # a caller's executor that broke or was shut down
                on_done(case, _lost(f"the executor cannot run it ({type(err).__name__}: {err})"))

    try:
        while queue or suspects or running:
            if suspects and not running and not pool_broke:
                submit(suspects.pop())
            while not pool_broke and not suspects and queue and len(running) < window:
                submit(queue.pop())
            done, _ = cf.wait(list(running), timeout=0.5, return_when=cf.FIRST_COMPLETED)
            broken: list[Case] = []
            for fut in done:
                case = running.pop(fut)
                try:
                    record = fut.result()
                except cf.process.BrokenProcessPool:
                    broken.append(case)
                    continue
                except Exception as err:  # e.g. Dask's KilledWorker: this case is lost, the sweep goes on
                    record = _lost(f"{type(err).__name__}: {err}")
                progressed = finished_any = True
                refused = 0
                on_done(case, record)
            if broken and not restartable:  # a caller's executor: it cannot be restarted here
                for case in broken:
                    on_done(case, _lost("the executor's worker process died (BrokenProcessPool)"))
            elif restartable and (broken or (pool_broke and not running)):
                alone = len(broken) == 1 and not running and not pool_broke  # it was the only case running
                # breaks with several cases running (or none) count in a row; a case alone counts its own
                restarts = 0 if progressed else restarts + (not alone)
                progressed = False
                for fut, case in list(running.items()):  # a broken pool fails every pending future
                    broken.append(case)
                    running.pop(fut)
                if alone:  # it ran on its own: once may be a stray kill, twice it takes its worker down
                    lone[broken[0].case_id] = lone.get(broken[0].case_id, 0) + 1
                gave_up = (alone and lone[broken[0].case_id] >= LONE_BREAKS) or restarts >= 3
                refused = 0 if broken else refused + 1
                if refused >= 3:  # fresh pools refused submissions 3 times in a row: no case is to blame, and
                    raise RuntimeError(  # trying again would never end
                        f"the local worker processes could not be started, 3 times in a row ({refusal})"
                    )
                if gave_up and not finished_any:  # the workers cannot run any case: not one bad case
                    raise RuntimeError(
                        "the local worker processes died again and again before finishing any case; if a "
                        "script calls stickslip.sweep, it needs  if __name__ == '__main__':  around the call"
                    )
                if alone and lone[broken[0].case_id] >= LONE_BREAKS:
                    on_done(broken[0], _lost(f"the worker process died running this case alone, {LONE_BREAKS} "
                                             "times (BrokenProcessPool)"))  # fmt: skip
                elif alone:  # tried again after the other suspects, so that one of them can finish first
                    suspects.insert(0, broken[0])
                else:
                    suspects.extend(broken)
                ex = executor.restart(ex)
                pool_broke = False
    except BaseException:
        executor.close(kill=True) if made else _cancel(running)
        raise
    if made:
        executor.close(kill=False)


def _lost(why: str) -> dict[str, Any]:
    """The record of a case whose run was lost (not an error of the case itself)."""
    return {"status": "failed", "metrics": {}, "warnings": [], "elapsed": float("nan"), "error": why}


def _cancel(running: dict[cf.Future, Case]) -> None:
    for fut in running:
        fut.cancel()


# -- collecting -------------------------------------------------------------------------------------------------
