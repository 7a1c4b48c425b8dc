"""Fault injection: kills, interrupts, a full disk, concurrent runs, corrupt manifests and a closed pipe.

After every fault the output folder must be trustworthy: each experiment folder is either complete (its
manifest says so and every file in it is listed with the right size and checksum) or incomplete (its manifest
says so, or it has none), no file under its final name is truncated, and ``--resume`` finishes the run
without recomputing a finished experiment. These tests run the real command line in subprocesses.
"""

import errno
import json
import os
import random
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
import xarray as xr

from stickslip.cli.main import main
from stickslip.common import atomic
from stickslip.runs import store

EXE = str(Path(sys.executable).with_name("stickslip"))
ENV = {**os.environ, "NUMBA_NUM_THREADS": "1"}
QUICK_FRICTION = ["friction", "--quick"]
FRICTION_FILES = {"friction.nc", "friction_3V.png", "friction_455p6rad_s.png", "friction_speed.png"}
IGNORED = {store.LOCK_NAME}


def start(out: Path, *args: str, **kw) -> subprocess.Popen:
    return subprocess.Popen(
        [EXE, "run", *args, "--out", str(out)], env=ENV, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
        text=True, **kw,
    )  # fmt: skip


def run(out: Path, *args: str) -> subprocess.CompletedProcess:
    return subprocess.run(
        [EXE, "run", *args, "--out", str(out)], env=ENV, capture_output=True, text=True, check=False, timeout=600
    )


def whole(path: Path) -> bool:
    """Whether a result file is complete: NetCDF that loads with its variables, a PNG with its end chunk, JSON."""
    try:
        if path.suffix == ".nc":
            with xr.open_dataset(path, engine="scipy") as ds:
                ds.load()
                return path.stem != "friction" or {"X", "Y", "phi", "speed", "yaw_rate"} <= set(ds.data_vars)
        if path.suffix == ".png":
            return path.read_bytes().endswith(b"IEND\xaeB`\x82")
        if path.suffix == ".json":
            json.loads(path.read_text())
        if path.name == "error.txt":
            return path.stat().st_size > 0
    except Exception:
        return False
    return True


def audit(out: Path) -> dict[str, list[str]]:
    """Classify every experiment folder under ``out`` and find files that break the whole-or-absent rule."""
    report: dict[str, list[str]] = {"complete": [], "incomplete": [], "truncated": [], "unlisted": []}
    if not out.exists():
        return report
    for folder in [out, *sorted(p for p in out.iterdir() if p.is_dir())]:
        files = [p for p in folder.iterdir() if p.is_file() and p.name not in IGNORED]
        if not files:
            continue
        st = store.folder_state(folder)
        finals = [p for p in files if atomic.TEMP_MARK not in p.name]
        report["truncated"] += [str(p) for p in finals if not whole(p)]
        if st.state == "complete":
            report["complete"].append(folder.name)
            listed = {e["path"] for e in st.manifest["files"]} | {store.MANIFEST}
            report["unlisted"] += [str(p) for p in files if p.name not in listed]
        else:
            report["incomplete"].append(folder.name)
    return report


def assert_trustworthy(out: Path) -> dict[str, list[str]]:
    rep = audit(out)
    assert rep["truncated"] == [], rep
    assert rep["unlisted"] == [], rep
    return rep


def assert_complete(out: Path, files: set[str] = FRICTION_FILES) -> None:
    rep = assert_trustworthy(out)
    assert rep["incomplete"] == [] and rep["complete"], rep
    m = store.read_manifest(out)
    assert {e["path"] for e in m["files"]} == files


@pytest.fixture(scope="module")
def full_run_seconds(tmp_path_factory) -> tuple[float, float]:
    """Seconds from start to the manifest, and from the manifest to the run's completion (its manifest says
    complete; the process's exit comes later), of one ``run friction --quick`` on a warm compiled-code cache (a
    first run warms it: timed, its compiling would make the later, faster runs end before most kills land)."""
    phases = (0.0, 0.0)
    for name in ("cold", "warm"):
        out = tmp_path_factory.mktemp(name)
        t0 = time.perf_counter()
        proc = start(out, *QUICK_FRICTION)
        while not (out / store.MANIFEST).exists() and proc.poll() is None:
            time.sleep(0.005)
        t1 = time.perf_counter()
        while store.folder_state(out).state != "complete" and proc.poll() is None:
            time.sleep(0.005)
        t2 = time.perf_counter()
        _, err = proc.communicate(timeout=300)
        assert proc.returncode == 0, err
        assert_complete(out)
        phases = (t1 - t0, t2 - t1)
    return phases


def wait_for_manifest(out: Path, proc: subprocess.Popen) -> None:
    deadline = time.monotonic() + 60
    while not (out / store.MANIFEST).exists():
        assert proc.poll() is None and time.monotonic() < deadline
        time.sleep(0.005)


def kill_and_resume(tmp_path: Path, n_kills: int, phases: tuple[float, float], seed: int) -> dict[str, int]:
    """Kill ``n_kills`` runs (SIGINT and SIGKILL in turn) at random points, check each folder, resume it.

    One kill in eight lands during interpreter start-up, the others at a uniform time while the run computes
    and writes (after its manifest appeared).
    """
    rng = random.Random(seed)
    startup, running = phases
    counts = {"kills": 0, "running": 0, "incomplete": 0, "complete": 0, "empty": 0, "truncated": 0}
    for i in range(n_kills):
        out = tmp_path / f"k{i}"
        sig = signal.SIGINT if i % 2 == 0 else signal.SIGKILL
        proc = start(out, *QUICK_FRICTION)
        if i % 8 == 7:
            time.sleep(rng.uniform(0.0, startup))
        else:
            wait_for_manifest(out, proc)
            counts["running"] += 1
            time.sleep(rng.uniform(0.0, running))
        proc.send_signal(sig)
        t0 = time.monotonic()
        _, err = proc.communicate(timeout=30)
        if sig == signal.SIGINT:
            assert time.monotonic() - t0 < 5.0  # a generous bound; benchmarks/interrupt_latency.py measures it
            assert proc.returncode in (0, 130, -signal.SIGINT), (proc.returncode, err)
            assert "Traceback" not in err or proc.returncode == -signal.SIGINT, err  # -2: still starting up
        counts["kills"] += 1
        rep = audit(out)
        counts["truncated"] += len(rep["truncated"])
        assert rep["truncated"] == [] and rep["unlisted"] == [], rep
        counts["incomplete" if rep["incomplete"] else "complete" if rep["complete"] else "empty"] += 1
        res = run(out, *QUICK_FRICTION, "--resume")  # the dead process's lock must not block
        assert res.returncode == 0, res.stderr
        assert_complete(out)
    return counts


def test_random_sigint_and_sigkill_leave_whole_files_and_resume_completes(tmp_path, full_run_seconds):
    """Sixteen kills of a real run at random points (SIGINT and SIGKILL in turn, two during start-up)."""
    counts = kill_and_resume(tmp_path, 16, full_run_seconds, seed=2026)
    print(f"\n{counts}")
    assert counts["kills"] == 16 and counts["running"] == 14 and counts["truncated"] == 0
    # kills did land inside runs (else the test would prove little); how many depends on the machine's load:
    # 13 of 14 on quiet cores with the kill times drawn up to the warm run's completion (6 of 14 when they were
    # drawn up to its exit, which comes later)
    assert counts["incomplete"] >= 1, counts


def test_resume_keeps_finished_experiments_and_redoes_the_rest(tmp_path, full_run_seconds):
    out = tmp_path / "d"
    proc = start(out, "friction", "leg-stiffness", "--quick")
    deadline = time.monotonic() + 120
    while store.folder_state(out / "friction").state != "complete":
        assert proc.poll() is None and time.monotonic() < deadline
        time.sleep(0.02)
    proc.kill()
    proc.communicate()
    assert store.folder_state(out / "leg-stiffness").state != "complete"
    before = {p.name: (p.stat().st_mtime_ns, p.read_bytes()) for p in (out / "friction").iterdir()}
    res = run(out, "friction", "leg-stiffness", "--quick", "--resume")
    assert res.returncode == 0, res.stderr
    assert f"[friction] complete in {out / 'friction'}, kept (--resume)" in res.stdout
    assert "[leg-stiffness] running" in res.stdout and "[friction] running" not in res.stdout
    after = {p.name: (p.stat().st_mtime_ns, p.read_bytes()) for p in (out / "friction").iterdir()}
    assert after == before  # not recomputed, not rewritten
    rep = assert_trustworthy(out)
    assert sorted(rep["complete"]) == ["friction", "leg-stiffness"] and rep["incomplete"] == []


def test_a_folder_with_complete_results_is_refused_unless_force_or_resume(tmp_path, full_run_seconds):
    out = tmp_path / "d"
    assert run(out, *QUICK_FRICTION).returncode == 0
    manifest = (out / "run.json").read_bytes()
    res = run(out, *QUICK_FRICTION, "--set", "M=0.009")
    assert (
        res.returncode == 2
        and res.stderr.count("\n") == 1
        and "holds complete results of another run" in res.stderr
    )
    res = run(out, *QUICK_FRICTION, "--set", "M=0.009", "--resume")
    assert res.returncode == 2 and "other settings (params.M: 0.0072 -> 0.009)" in res.stderr
    assert (out / "run.json").read_bytes() == manifest  # refused before touching anything
    res = run(out, *QUICK_FRICTION, "--set", "M=0.009", "--force")
    assert res.returncode == 0, res.stderr
    assert store.read_manifest(out)["config"]["params"]["M"] == 0.009
    assert_complete(out)


def test_a_corrupt_manifest_means_incomplete_and_is_redone(tmp_path, full_run_seconds):
    out = tmp_path / "d"
    assert run(out, *QUICK_FRICTION).returncode == 0
    (out / "run.json").write_text('{"format": "stickslip-run/1", "status": "comp')
    assert store.folder_state(out).state == "incomplete"
    res = run(out, *QUICK_FRICTION)  # nothing complete to protect: redone without --force
    assert res.returncode == 0, res.stderr
    assert_complete(out)


def test_two_runs_into_one_folder_the_second_is_refused(tmp_path, full_run_seconds):
    out = tmp_path / "d"
    first = start(out, "friction", "--quick", "--opt", "duration=30")
    deadline = time.monotonic() + 60
    while not (out / store.MANIFEST).exists():
        assert first.poll() is None and time.monotonic() < deadline
        time.sleep(0.02)
    second = run(out, "friction", "--quick", "--opt", "duration=30")
    assert first.poll() is None, "the first run ended before the second started; the test proves nothing"
    assert second.returncode == 2
    assert second.stderr == (
        f"stickslip: error: --out {out} is in use by another stickslip run (pid {first.pid}); wait for it to "
        "finish or choose another folder\n"
    )
    assert first.wait(timeout=300) == 0
    assert_complete(out)


@pytest.mark.parametrize("budget", [0, 2_000, 400_000, 700_000, 800_000])
def test_a_full_disk_mid_file_leaves_the_folder_incomplete_then_resume(tmp_path, monkeypatch, capsys, budget):
    out = tmp_path / "d"
    left = [budget]
    real = atomic._write_chunk

    def disk(fd, chunk):
        if len(chunk) > left[0]:
            left[0] = 0
            raise OSError(errno.ENOSPC, "No space left on device")
        left[0] -= len(chunk)
        real(fd, chunk)

    monkeypatch.setattr(atomic, "_write_chunk", disk)
    assert main(["run", *QUICK_FRICTION, "--out", str(out)]) == 1
    err = capsys.readouterr().err
    assert "No space left on device" in err and "Traceback" not in err
    rep = assert_trustworthy(out)
    assert rep["complete"] == []
    assert not (out / "error.txt").exists() or (out / "error.txt").stat().st_size > 0
    monkeypatch.setattr(atomic, "_write_chunk", real)  # space freed
    assert main(["run", *QUICK_FRICTION, "--out", str(out), "--resume"]) == 0
    assert_complete(out)


@pytest.fixture
def tiny_tmpfs(tmp_path):
    mnt = tmp_path / "mnt"
    mnt.mkdir()
    res = subprocess.run(["mount", "-t", "tmpfs", "-o", "size=512k", "tmpfs", str(mnt)], capture_output=True)
    if res.returncode != 0:
        pytest.skip(f"cannot mount a tmpfs here ({res.stderr.decode().strip()})")
    try:
        yield mnt
    finally:
        subprocess.run(["umount", "-l", str(mnt)], check=False)


def test_a_real_full_filesystem(tiny_tmpfs, full_run_seconds):
    out = tiny_tmpfs / "d"
    res = run(out, *QUICK_FRICTION)
    assert res.returncode == 1 and "Traceback" not in res.stderr, res.stderr
    assert "No space left on device" in res.stderr
    rep = assert_trustworthy(out)
    assert rep["complete"] == []
    subprocess.run(["mount", "-o", "remount,size=8m", str(tiny_tmpfs)], check=True)
    res = run(out, *QUICK_FRICTION, "--resume")
    assert res.returncode == 0, res.stderr
    assert_complete(out)


def test_a_closed_stdout_pipe_is_quiet_and_every_experiment_still_runs(tmp_path, full_run_seconds):
    out = tmp_path / "d"
    proc = start(out, "friction", "leg-stiffness", "--quick")
    first = proc.stdout.readline()
    proc.stdout.close()  # the reader goes away, like `| head -1`
    err = proc.stderr.read()
    assert proc.wait(timeout=300) == 0
    assert first.startswith("[friction] running")
    assert "Traceback" not in err and "BrokenPipe" not in err, err
    rep = assert_trustworthy(out)
    assert sorted(rep["complete"]) == ["friction", "leg-stiffness"]


def test_head_minus_one_through_a_shell(tmp_path, full_run_seconds):
    out = tmp_path / "d"
    cmd = f"set -o pipefail; {EXE} run friction leg-stiffness --quick --out {out} | head -1"
    res = subprocess.run(["bash", "-c", cmd], env=ENV, capture_output=True, text=True, check=False, timeout=300)
    assert res.returncode == 0 and res.stdout.count("\n") == 1 and "Traceback" not in res.stderr, res
    assert sorted(assert_trustworthy(out)["complete"]) == ["friction", "leg-stiffness"]


def test_sigint_stops_a_long_compiled_run_quickly_and_records_it(tmp_path, full_run_seconds):
    out = tmp_path / "d"
    proc = start(out, "friction", "--opt", "duration=2000", "--opt", "record_interval=0.01")
    deadline = time.monotonic() + 60
    while not (out / store.MANIFEST).exists():
        assert proc.poll() is None and time.monotonic() < deadline
        time.sleep(0.02)
    time.sleep(1.0)  # inside the simulation now (it would take minutes)
    proc.send_signal(signal.SIGINT)
    t0 = time.monotonic()
    _, err = proc.communicate(timeout=30)
    assert time.monotonic() - t0 < 5.0
    assert proc.returncode == 130 and "Traceback" not in err and "interrupted" in err
    m = store.read_manifest(out)
    assert m["status"] == "failed" and "interrupted" in m["error"]
    assert_trustworthy(out)


def test_read_only_out_is_one_line(tmp_path, capsys):
    mnt = tmp_path / "ro"
    mnt.mkdir()
    if os.geteuid() == 0:
        res = subprocess.run(["mount", "-t", "tmpfs", "-o", "ro,size=64k", "tmpfs", str(mnt)], capture_output=True)
        if res.returncode != 0:
            pytest.skip("root, and cannot mount a read-only tmpfs")
    else:
        mnt.chmod(0o500)
    try:
        assert main(["run", "friction", "--quick", "--out", str(mnt / "d")]) == 2
        err = capsys.readouterr().err
        assert "--out" in err and "allowed: a writable folder" in err and err.count("\n") == 1
    finally:
        if os.geteuid() == 0:
            subprocess.run(["umount", "-l", str(mnt)], check=False)
        else:
            mnt.chmod(0o700)
