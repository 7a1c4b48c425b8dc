"""The fair benchmark's whole pipeline on 2 robots (tuning recorded, not run): its files, its ratios to the robust
PID and to each robot's own limit (the limit part computes the phase maps of 25 robots: minutes on one core)."""

import json

import numpy as np
import pytest
import xarray as xr

from stickslip.cli.main import main
from stickslip.control.design import DESIGNS, HAND_T
from stickslip.control.tuning import TuningResult
from stickslip.robot.params import RobotParams
from stickslip.studies import protocol as bm

NOMINAL = RobotParams()


# On one worker, before reproduce's quick benchmark (tests/system/report/test_reproduce_e2e.py): the 21 robots of
# the mu drift, whose phase maps both need, are computed once, into the maps' disk cache (``--dist loadgroup``).
pytestmark = pytest.mark.xdist_group("phase-maps")


TINY = [
    "--opt",
    "robots=2",
    "--opt",
    "seeds=1",
    "--opt",
    "t_end=1",
    "--opt",
    "oracle_evals=2",
    "--opt",
    "workers=1",
]
"""The tiny benchmark's options (2 robots, 1 seed, 1 s horizons, the oracle's 2 runs, in this process)."""


@pytest.fixture(scope="module")
def tiny_benchmark(tmp_path_factory):
    """The whole pipeline on 2 robots, 1 seed, 1 s horizons, with the tuning recorded (not run)."""
    out = tmp_path_factory.mktemp("bm")
    calls = []

    def fake_tune(robots, evaluate, max_evals=40, mapper=map):
        calls.append(list(robots))
        g = HAND_T if len(robots) == 1 else tuple(0.5 * v for v in HAND_T)
        return TuningResult(g, 1.0, HAND_T, 1.0, 1)

    mp = pytest.MonkeyPatch()
    mp.setattr(bm, "tune_pid", fake_tune)
    argv = ["run", "benchmark", "--out", str(out), *TINY]
    try:
        assert main(argv) == 0
    finally:
        mp.undo()
    return out, calls


def test_benchmark_tunes_the_nominal_pid_on_the_nominal_robot_only(tiny_benchmark):
    _, calls = tiny_benchmark
    assert len(calls) == 2
    nominal_call = [c for c in calls if len(c) == 1]
    robust_call = [c for c in calls if len(c) == bm.N_TRAIN]
    assert nominal_call == [[NOMINAL]]
    test = bm.Population().draw(2, 0, NOMINAL)
    assert len(robust_call) == 1 and not set(robust_call[0]) & (set(test) | {NOMINAL})


def test_benchmark_writes_summary_of_the_required_shape(tiny_benchmark):
    out, _ = tiny_benchmark
    summary = json.loads((out / "summary.json").read_text())
    assert set(summary) == {*DESIGNS, "nominal_pid", "oracle_pid", "robust_pid", "min-time"}
    limit_keys = {"limit_ratio_median", "limit_ratio_mean", "limit_ratio_worst", "robots_over_2x",
                  "limit_ratio_nominal"}  # fmt: skip
    assert set(summary.pop("robust_pid")) == limit_keys | {"divergences", "nominal_ratio"}
    for row in summary.values():
        assert set(row) == {"iae_ratio_mean", "iae_ratio_worst", "divergences", "nominal_ratio", *limit_keys}
        assert isinstance(row["divergences"], int) and row["iae_ratio_mean"] > 0
        assert row["iae_ratio_worst"] >= row["iae_ratio_mean"]
        assert row["limit_ratio_worst"] >= row["limit_ratio_mean"] >= 1.0
    assert summary["nominal_pid"]["nominal_ratio"] == 1.0
    ds = xr.open_dataset(out / "benchmark.nc", engine="scipy")
    assert list(ds.condition.values) == ["robot-0", "robot-1", "nominal", "mu-step", "mu-drift", "payload"]
    assert ds.iae.attrs["units"] == "m s" and np.all(np.isfinite(ds.iae.values))
    # the ratios in summary.json are those of the runs in the NetCDF
    r = ds.iae.sel(variant="neural", condition=["robot-0", "robot-1"]) / ds.iae.sel(
        variant="robust_pid", condition=["robot-0", "robot-1"]
    )
    assert float(r.mean()) == pytest.approx(summary["neural"]["iae_ratio_mean"])
    assert float(ds.mu[0]) == bm.Population().draw(2, 0, NOMINAL)[0].mu
    # the oracle is at least as good as both baselines on every condition it was tuned on
    orc = ds.iae.sel(variant="oracle_pid").isel(seed=0)
    assert np.all(orc <= ds.iae.sel(variant="nominal_pid").isel(seed=0) + 1e-15)
    assert np.all(orc <= ds.iae.sel(variant="robust_pid").isel(seed=0) + 1e-15)
    record = json.loads((out / "benchmark.json").read_text())
    assert record["training"]["nominal_pid"]["gains"] == list(HAND_T)
    assert set(record["changes"]) == {"mu-step", "mu-drift", "payload"}
    assert (out / "benchmark_limit_ratio.png").stat().st_size > 10_000
    # each condition's limit: from the robot's own phase map, and no run of any controller beats it
    lim = ds.limit_iae
    assert lim.attrs["units"] == "m s" and np.all(lim.values > 0)
    assert np.all(ds.top_forward.values > 0) and np.all(ds.top_backward.values > 0)
    assert np.all(ds.iae.values >= lim.values[None, :, None])
    own = bm.limit_score(0, bm.Population().draw(2, 0, NOMINAL)[0], 1.0)[0]
    assert float(lim.sel(condition="robot-0")) == own


def _interrupted_copy(first, out):  # type: ignore[no-untyped-def]
    """A copy of the tiny benchmark's folder ``first`` at ``out`` whose manifest says running, as a kill
    leaves it."""
    import shutil

    shutil.copytree(first, out)
    manifest = json.loads((out / "run.json").read_text())
    (out / "run.json").write_text(json.dumps({**manifest, "status": "running"}))
    return out


def test_an_interrupted_benchmark_resumes_with_its_finished_cases(tiny_benchmark, tmp_path, capsys):
    """--resume, as on every command: an interrupted benchmark (its manifest says running, as a kill leaves it)
    computes only the cases it had not finished, and gives the same results."""
    first, _ = tiny_benchmark
    out = _interrupted_copy(first, tmp_path / "bm")
    (out / "benchmark.nc").unlink()
    lost = sorted((out / "sweeps" / "neural" / "cases").glob("*.json"))[:3]
    for path in lost:
        path.unlink()
    n_neural = len(list((first / "sweeps" / "neural" / "cases").glob("*.json")))

    def tuned_again(*args, **kwargs):
        raise AssertionError("--resume tuned the baselines again: its cases' options could differ")

    mp = pytest.MonkeyPatch()
    mp.setattr(bm, "tune_pid", tuned_again)
    argv = ["run", "benchmark", "--out", str(out), *TINY, "--resume"]
    capsys.readouterr()
    try:
        assert main(argv) == 0
    finally:
        mp.undo()
    log = "".join(capsys.readouterr())
    assert "the tuning of the interrupted run, from tuning.json" in log, log
    assert f"3 of {n_neural} cases to run" in log, log
    for key in ("fixed", "oracle", "limit"):
        n = len(list((first / "sweeps" / key / "cases").glob("*.json")))
        assert f"0 of {n} cases to run" in log, (key, log)
    a = xr.load_dataset(first / "benchmark.nc")
    b = xr.load_dataset(out / "benchmark.nc")
    assert np.array_equal(a.iae.values, b.iae.values, equal_nan=True)
    assert json.loads((out / "summary.json").read_text()) == json.loads((first / "summary.json").read_text())


def test_a_failed_case_fails_the_benchmark_and_resume_runs_only_it(tiny_benchmark, tmp_path, capsys):
    """Scores with a hole are not the benchmark's: a case that fails (here one raising, as a lost worker's case
    is recorded) fails the run, with no summary written; --resume then runs that case alone and completes."""
    from stickslip.runs import executors

    first, _ = tiny_benchmark
    out = _interrupted_copy(first, tmp_path / "bm")
    for name in ("benchmark.nc", "summary.json", "benchmark.json"):
        (out / name).unlink()
    victim = sorted((out / "sweeps" / "fixed" / "cases").glob("*.json"))[0]
    victim.unlink()
    real = executors.execute_case

    def broken(params, o):
        raise RuntimeError("the case broke")

    argv = ["run", "benchmark", "--out", str(out), *TINY, "--resume"]
    mp = pytest.MonkeyPatch()
    mp.setattr(executors, "execute_case", lambda measure, params, options: real(broken, params, options))
    capsys.readouterr()
    try:
        assert main(argv) == 1
    finally:
        mp.undo()
    log = "".join(capsys.readouterr())
    assert "cases failed, so no scores were written: fixed: 1 of" in log and "--resume" in log, log
    assert not (out / "summary.json").exists() and not (out / "benchmark.nc").exists()
    assert json.loads(victim.read_text())["status"] == "failed"
    assert executors.execute_case is real
    assert main(argv) == 0
    log = "".join(capsys.readouterr())
    assert "1 of" in log and json.loads(victim.read_text())["status"] == "complete"
    assert json.loads((out / "summary.json").read_text()) == json.loads((first / "summary.json").read_text())
