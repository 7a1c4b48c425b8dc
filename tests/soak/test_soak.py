"""The soak test (issue 17): 100 random kills and interrupts across ``run``, ``sweep``, ``run benchmark`` and
``reproduce``; every file whole after each, no finished case or experiment ever computed again, no hang.

Each event starts a real command (with ``--resume`` once its folder exists), waits a random time within that
command's measured duration, then sends one of: SIGINT once, SIGINT five times 0.1 s apart, SIGKILL to the
process group, or (commands with worker processes) SIGKILL to one worker, after which the command must still end
by itself. Then:

- the command ends within 30 s of the signal (a worker kill: within 120 s of it): no hang;
- every file under its final name is whole (NetCDF loads, PNG has its end chunk, JSON parses);
- every case record that said "complete" and every file of an experiment whose manifest said "complete", as
  seen after any earlier event, is still there with the same bytes and the same modification time: a resume
  computes none of them again.

At the end each folder but reproduce's is resumed to completion (reproduce's quick run takes minutes; its
resumes are checked event by event). ``STICKSLIP_SOAK_EVENTS`` sets the number of events (default 100); two
chains of folders run side by side, one per core.
"""

from __future__ import annotations

import hashlib
import json
import os
import random
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest
import xarray as xr

from stickslip.common import atomic
from stickslip.runs import store

pytestmark = pytest.mark.soak  # its own layer: python -m pytest -m soak -n 0 (about 6 min on 2 cores)

EXE = str(Path(sys.executable).with_name("stickslip"))
ENV = {**os.environ, "NUMBA_NUM_THREADS": "1", "PYTHONFAULTHANDLER": "1"}  # a crash prints its stacks
N_EVENTS = int(os.environ.get("STICKSLIP_SOAK_EVENTS", "100"))
BENCH = ["run", "benchmark", "--opt", "robots=2", "--opt", "seeds=1", "--opt", "tune_evals=2", "--opt",
         "oracle_evals=2", "--opt", "train_t_end=2", "--opt", "t_end=2", "--opt", "oracle_robots=0", "--opt",
         "workers=2"]  # fmt: skip
SWEEP = [
    "sweep",
    "drive",
    "--grid",
    "mu=0.2:0.45:8",
    "--opt",
    "t_end=2",
    "--opt",
    "t_steady=0.1",
    "--workers",
    "2",
]
COMMANDS = {  # name: (arguments, has worker processes, share of the events)
    "run": (["run", "friction", "--quick"], False, 0.35),
    "sweep": (SWEEP, True, 0.35),
    "benchmark": (BENCH, True, 0.2),
    "reproduce": (["reproduce", "--quick", "--workers", "2"], True, 0.1),
}
REPRODUCE_WINDOW = 20.0  # [s]: reproduce's kills land in its first seconds (its whole quick run takes minutes)


def _whole(path: Path) -> bool:
    try:
        if path.suffix == ".nc":
            with xr.open_dataset(path, engine="scipy") as ds:
                ds.load()
        elif path.suffix == ".png":
            return path.read_bytes().endswith(b"IEND\xaeB`\x82")
        elif path.suffix == ".json":
            json.loads(path.read_text())
    except Exception:
        return False
    return True


def _finished(out: Path) -> dict[str, tuple[int, str]]:
    """Every finished thing under ``out``: complete case records and the files of complete experiment folders,
    by path, with (modification time [ns], SHA-256)."""
    seen: dict[str, tuple[int, str]] = {}

    def note(p: Path) -> None:
        seen[str(p)] = (p.stat().st_mtime_ns, hashlib.sha256(p.read_bytes()).hexdigest())

    if not out.exists():
        return seen
    for p in out.rglob("*.json"):
        if p.parent.name == "cases" and atomic.TEMP_MARK not in p.name:
            try:
                if json.loads(p.read_text()).get("status") == "complete":
                    note(p)
            except (ValueError, AttributeError):
                pass
    for folder in [out, *(p for p in out.rglob("*") if p.is_dir())]:
        if (folder / store.MANIFEST).exists() and store.folder_state(folder).state == "complete":
            manifest = store.read_manifest(folder)
            if (manifest.get("cases") or {}).get("failed"):  # a sweep with failed cases: --resume redoes them
                continue
            for e in manifest["files"]:
                path = folder / e["path"]
                if path.is_file() and path.parent != folder / "cases":  # case records: above, by time and bytes
                    note(path)
                    if (folder / "cases").is_dir():  # a sweep's own files are rebuilt from its kept cases on
                        seen[str(path)] = (0, seen[str(path)][1])  # a resume: the same bytes, not the same time
    return seen


def _check(out: Path, before: dict[str, tuple[int, str]]) -> dict[str, tuple[int, str]]:
    broken = [str(p) for p in out.rglob("*") if p.is_file() and atomic.TEMP_MARK not in p.name
              and p.name != store.LOCK_NAME and not _whole(p)]  # fmt: skip
    assert broken == [], broken
    now = _finished(out)

    def kept(path: str, seen: tuple[int, str]) -> bool:  # still there, the same bytes (and time, where it counts)
        p = Path(path)
        if not p.is_file() or hashlib.sha256(p.read_bytes()).hexdigest() != seen[1]:
            return False
        return seen[0] == 0 or p.stat().st_mtime_ns == seen[0]

    # (a resumed sweep says "running" again while it rebuilds its own files: they count as kept while their
    # bytes are the same, even if a kill left its manifest so)
    redone = [p for p, v in before.items() if not kept(p, v)]
    assert redone == [], f"finished work computed again or lost: {redone[:5]}"
    return {**before, **now}


def _workers(pid: int) -> list[int]:
    """The pool's worker processes under ``pid`` (children of its fork server)."""
    out = subprocess.run(["ps", "-o", "pid=,ppid=", "-e"], capture_output=True, text=True).stdout.split()
    parent = {int(out[i]): int(out[i + 1]) for i in range(0, len(out), 2)}
    kids = {p for p, pp in parent.items() if pp == pid}
    grandkids = [p for p, pp in parent.items() if pp in kids]
    return grandkids


def _event(name: str, out: Path, rng: random.Random, duration: float, first: bool, log: list) -> str:
    args, pooled, _ = COMMANDS[name]
    cmd = [EXE, *args, "--out", str(out)] + ([] if first else ["--resume"])
    proc = subprocess.Popen(cmd, env=ENV, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True,
                            start_new_session=True)  # fmt: skip
    kinds = ["int", "int5", "kill"] + (["worker"] if pooled else [])
    kind = rng.choice(kinds)
    wait = rng.uniform(0.0, duration)
    log.append(f"{name} {kind} at {wait:.2f} s")
    time.sleep(wait)
    if proc.poll() is not None:
        proc.communicate()
        return "ended"
    limit = 30.0
    if kind == "int":
        proc.send_signal(signal.SIGINT)
    elif kind == "int5":
        for _ in range(5):
            proc.send_signal(signal.SIGINT)
            time.sleep(0.1)
    elif kind == "kill":
        os.killpg(proc.pid, signal.SIGKILL)
    else:
        victims = _workers(proc.pid)
        if not victims:
            kind = "int"
            proc.send_signal(signal.SIGINT)
        else:
            os.kill(rng.choice(victims), signal.SIGKILL)
            limit = 120.0 if name != "reproduce" else 30.0
            if name == "reproduce":  # it would go on for minutes: stop it once the kill is survived
                time.sleep(1.0)
                proc.send_signal(signal.SIGINT)
    try:
        _, err = proc.communicate(timeout=limit)
    except subprocess.TimeoutExpired:
        os.killpg(proc.pid, signal.SIGKILL)
        proc.communicate()
        raise AssertionError(f"{name}: no exit within {limit} s of a {kind} event (a hang)") from None
    log[-1] += f" -> exit {proc.returncode}: {' | '.join(err.strip().splitlines()[-3:])}"
    if kind in ("int", "int5"):  # an interrupt: exit 130 (0 if it had just finished), no traceback
        assert proc.returncode in (0, 130, -signal.SIGINT), (name, kind, proc.returncode, err[-1500:])
        assert "Traceback" not in err or proc.returncode == -signal.SIGINT, err[-1500:]  # -2: still starting up
    return kind


def _measure(name: str, out: Path) -> float:
    """Seconds of one whole run of ``name`` (reproduce: the kill window)."""
    if name == "reproduce":
        return REPRODUCE_WINDOW
    t0 = time.monotonic()
    res = subprocess.run([EXE, *COMMANDS[name][0], "--out", str(out)], env=ENV, capture_output=True, text=True,
                         timeout=900)  # fmt: skip
    assert res.returncode == 0, res.stderr
    return time.monotonic() - t0


def _chain(tmp: Path, names: list[str], seed: int, durations: dict[str, float], tally: dict, errors: list) -> None:
    try:
        rng = random.Random(seed)
        finished: dict[str, dict[str, tuple[int, str]]] = {}
        started: set[str] = set()
        log: list[str] = []
        for name in names:
            out = tmp / name
            kind = _event(name, out, rng, durations[name], name not in started, log)
            started.add(name)
            try:
                finished[name] = _check(out, finished.get(name, {}))
            except AssertionError as err:
                keep = os.environ.get("STICKSLIP_SOAK_KEEP")
                if keep:
                    subprocess.run(["cp", "-a", str(tmp), keep], check=False)
                raise AssertionError(f"{err}\nevents of this chain: {log}") from None
            tally[kind] = tally.get(kind, 0) + 1
            unfinished = [f for f in [out, *out.rglob("*")] if (f / store.MANIFEST).exists()
                          and store.folder_state(f).state != "complete"]  # fmt: skip
            tally["left incomplete"] = tally.get("left incomplete", 0) + bool(unfinished)
            tally["events"] = tally.get("events", 0) + 1
        for name in started - {"reproduce"}:  # resume each to its end: exact, and computing only what was left
            out = tmp / name
            res = subprocess.run([EXE, *COMMANDS[name][0], "--out", str(out), "--resume"], env=ENV,
                                 capture_output=True, text=True, timeout=900)  # fmt: skip
            assert res.returncode == 0, res.stderr
            _check(out, finished[name])
            assert (out / "sweep.nc").is_file() if name == "sweep" else store.folder_state(out).state == "complete"
            tally["resumed to the end"] = tally.get("resumed to the end", 0) + 1
    except BaseException as err:  # reported by the test's thread
        errors.append(err)


def test_soak_100_kills_and_interrupts(tmp_path: Path) -> None:
    durations = {name: _measure(name, tmp_path / f"whole-{name}") for name in COMMANDS}
    rng = random.Random(17)
    names = rng.choices(list(COMMANDS), weights=[c[2] for c in COMMANDS.values()], k=N_EVENTS)
    tallies: list[dict] = [{}, {}]
    errors: list[BaseException] = []
    chains = [threading.Thread(target=_chain, args=(tmp_path / f"chain{j}", names[j::2], 100 + j, durations,
                                                    tallies[j], errors)) for j in range(2)]  # fmt: skip
    for t in chains:
        t.start()
    for t in chains:
        t.join()
    if errors:
        raise errors[0]
    total = {k: tallies[0].get(k, 0) + tallies[1].get(k, 0) for k in {*tallies[0], *tallies[1]}}
    print(f"\nsoak: {total}; whole-run seconds {durations}")
    assert total["events"] == N_EVENTS
    assert total.get("ended", 0) <= N_EVENTS // 2  # most signals landed inside a run
    assert total.get("left incomplete", 0) >= N_EVENTS // 5  # and left work to resume
