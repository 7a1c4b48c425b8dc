"""Faults of ``stickslip run`` met in this process with fake experiments: a busy or unusable output folder, a
failing experiment, Ctrl-C in its forms. The kills, full disks and pipes of the real command line are in
tests/system/cli/test_faults.py."""

import os
import signal
import time
from pathlib import Path

import pytest

from stickslip.cli.main import main
from stickslip.common import atomic
from stickslip.runs import store


def test_the_lock_refuses_in_process_too(tmp_path, capsys):
    with store.FolderLock(tmp_path):
        assert main(["run", "friction", "--quick", "--out", str(tmp_path)]) == 2
    assert "in use by another stickslip run" in capsys.readouterr().err
    assert not (tmp_path / store.MANIFEST).exists()


@pytest.mark.parametrize(
    ("where", "message"),
    [("file", "exists and is not a folder"), ("proc", "kernel pseudo-filesystem"), ("sys", "pseudo-filesystem")],
)
def test_bad_out_is_one_line_before_any_work(tmp_path, capsys, where, message):
    target = {"file": tmp_path / "f", "proc": Path("/proc/1/stickslip"), "sys": Path("/sys/stickslip")}[where]
    (tmp_path / "f").write_text("x")
    assert main(["run", "all", "--quick", "--out", str(target)]) == 2
    err = capsys.readouterr().err
    assert message in err and err.count("\n") == 1 and "Traceback" not in err


def test_run_all_records_a_failing_experiment_and_goes_on(tmp_path, monkeypatch, capsys):
    from stickslip.runs import experiment as experiments

    def boom(ctx):
        raise RuntimeError("diverged")

    def fine(ctx):
        return [atomic.write_text(ctx.out / "ok.txt", "ok")]

    fake = {
        "a": experiments.Experiment("a", "fails", "", boom, {}),
        "b": experiments.Experiment("b", "works", "", fine, {}),
    }
    monkeypatch.setattr(experiments, "REGISTRY", fake)
    assert main(["run", "all", "--out", str(tmp_path)]) == 1
    a = store.read_manifest(tmp_path / "a")
    assert a["status"] == "failed" and "RuntimeError: diverged" in a["error"]
    assert [e["path"] for e in a["files"]] == ["error.txt"]
    assert store.folder_state(tmp_path / "b").state == "complete"
    assert "[a] FAILED (RuntimeError: diverged)" in capsys.readouterr().err
    # --resume keeps b and redoes a (which now works)
    fake["a"] = experiments.Experiment("a", "works now", "", fine, {})
    b_manifest = (tmp_path / "b" / "run.json").read_bytes()
    assert main(["run", "all", "--out", str(tmp_path), "--resume"]) == 0
    assert (tmp_path / "b" / "run.json").read_bytes() == b_manifest
    assert store.folder_state(tmp_path / "a").state == "complete"
    assert not (tmp_path / "a" / "error.txt").exists()


def test_an_interrupted_force_run_does_not_mix_old_and_new_results(tmp_path, monkeypatch):
    from stickslip.runs import experiment as experiments

    def writer(tag):
        def run(ctx):
            return [atomic.write_text(ctx.out / "out.txt", tag)]

        return run

    def interrupted(ctx):
        raise KeyboardInterrupt

    fake = {n: experiments.Experiment(n, "", "", writer("old"), {}) for n in ("a", "b")}
    monkeypatch.setattr(experiments, "REGISTRY", fake)
    assert main(["run", "all", "--out", str(tmp_path)]) == 0
    fake["a"] = experiments.Experiment("a", "", "", writer("new"), {})
    fake["b"] = experiments.Experiment("b", "", "", interrupted, {})
    assert main(["run", "all", "--out", str(tmp_path), "--force"]) == 130
    assert (tmp_path / "a" / "out.txt").read_text() == "new"
    assert store.folder_state(tmp_path / "a").state == "complete"
    assert not (tmp_path / "b" / "out.txt").exists()  # the old b is gone, not passed off as part of this run
    assert store.read_manifest(tmp_path / "b")["status"] == "failed"


def test_an_error_caused_by_ctrl_c_counts_as_an_interrupt(tmp_path, monkeypatch, capsys):
    """Ctrl-C during the import of a C extension surfaces as ImportError; it is an interrupt, not a failure."""
    from stickslip.runs import experiment as experiments

    def cut_short(ctx):
        try:
            raise KeyboardInterrupt
        except KeyboardInterrupt as k:
            raise ImportError("initialization failed") from k

    ran = []
    fake = {
        "a": experiments.Experiment("a", "", "", cut_short, {}),
        "b": experiments.Experiment("b", "", "", lambda ctx: ran.append(1) or [], {}),
    }
    monkeypatch.setattr(experiments, "REGISTRY", fake)
    assert main(["run", "all", "--out", str(tmp_path)]) == 130
    assert ran == [] and "Traceback" not in capsys.readouterr().err
    m = store.read_manifest(tmp_path / "a")
    assert m["status"] == "failed" and "interrupted" in m["error"]
    assert not (tmp_path / "a" / "error.txt").exists()


def test_a_ctrl_c_that_a_library_swallows_still_stops_the_run(tmp_path, monkeypatch, capsys):
    """Matplotlib can swallow a KeyboardInterrupt raised in a C callback and fail later with a ValueError."""
    from stickslip.runs import experiment as experiments

    def swallowing(ctx):
        try:
            os.kill(os.getpid(), signal.SIGINT)
            time.sleep(1.0)
        except KeyboardInterrupt:
            pass  # swallowed
        raise ValueError("Invalid bounding box")

    ran = []
    fake = {
        "a": experiments.Experiment("a", "", "", swallowing, {}),
        "b": experiments.Experiment("b", "", "", lambda ctx: ran.append(1) or [], {}),
    }
    monkeypatch.setattr(experiments, "REGISTRY", fake)
    before = signal.getsignal(signal.SIGINT)  # Python's default, or SIG_IGN in a shell's background job
    assert main(["run", "all", "--out", str(tmp_path)]) == 130
    assert ran == [] and store.read_manifest(tmp_path / "a")["error"].startswith("interrupted")
    assert signal.getsignal(signal.SIGINT) is before  # restored
