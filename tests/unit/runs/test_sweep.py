"""Sweeps: grid and population specs, the checks before any work, equal results on every executor, files
written whole, resume, failing cases and dead workers (issue 8)."""

from __future__ import annotations

import concurrent.futures as cf
import json
import time
from pathlib import Path

import numpy as np
import pytest

from stickslip import RobotParams
from stickslip.common.validation import ParameterError
from stickslip.experiments.drive import drive_rates
from stickslip.runs.experiment import REGISTRY, Option, get, register
from stickslip.runs.grid import parse_axis, parse_distribution, parse_seeds
from stickslip.runs.sweep import CASES, DATASET, load_sweep, plan_sweep, sweep

DRIVE = {"t_end": 0.3, "t_steady": 0.1}


# -- specs ------------------------------------------------------------------------------------------------------


def test_axis_specs() -> None:
    assert parse_axis("mu", "0.1:0.5:5") == pytest.approx([0.1, 0.2, 0.3, 0.4, 0.5])
    assert parse_axis("k", "1e3:1e5:3:log") == pytest.approx([1e3, 1e4, 1e5])
    assert parse_axis("k", "1e3,1e4") == [1e3, 1e4]
    assert parse_axis("allocation", "phase,mixer") == ["phase", "mixer"]
    assert parse_axis("mu", "0.3") == [0.3]
    assert parse_axis("mu", [0.2, 0.3]) == [0.2, 0.3]


@pytest.mark.parametrize(
    ("spec", "words"),
    [("", "empty"), ("0.1:0.5", "start:stop:count"), ("0.1:0.5:0", "count = 0"), ("0.1:0.5:x", "count"),
     ("0.3:0.3:4", "start = stop"), ("0:1:3:log", "log range"), ("a:1:3", "not a number"), ("1,,2", "empty item"),
     ("1,1", "twice"), ("0.1:0.5:3:lin", "start:stop:count:log"), ("nan:1:3", "not finite")],
)  # fmt: skip
def test_bad_axis_specs(spec: str, words: str) -> None:
    with pytest.raises(ParameterError, match=words):
        parse_axis("mu", spec)


def test_distributions_and_seeds() -> None:
    assert parse_distribution("mu", "uniform:0.15:0.45").b == 0.45
    for spec, words in [("uniform:0.45:0.15", "not below"), ("normal:1:0", "sd"), ("beta:1:2", "DIST"),
                        ("loguniform:0:1", "low > 0"), ("uniform:1", "DIST")]:  # fmt: skip
        with pytest.raises(ParameterError, match=words):
            parse_distribution("mu", spec)
    assert parse_seeds(3) == [0, 1, 2]
    assert parse_seeds("4,7") == [4, 7]
    for bad in (0, "x", "1,1", [-1], "1,a"):
        with pytest.raises(ParameterError, match="seed"):
            parse_seeds(bad)


def test_population_is_reproducible_and_inside_bounds() -> None:
    a = plan_sweep("drive", sample={"mu": "uniform:0.15:0.45"}, n=20, sample_seed=3, options=DRIVE)
    b = plan_sweep("drive", sample={"mu": "uniform:0.15:0.45"}, n=20, sample_seed=3, options=DRIVE)
    c = plan_sweep("drive", sample={"mu": "uniform:0.15:0.45"}, n=20, sample_seed=4, options=DRIVE)
    mus = [case.params.mu for case in a.cases]
    assert mus == [case.params.mu for case in b.cases] != [case.params.mu for case in c.cases]
    assert min(mus) >= 0.15 and max(mus) <= 0.45 and len(set(mus)) == 20


@pytest.mark.parametrize(
    ("kwargs", "words"),
    [
        ({"grid": {"mass": "1:2:2"}}, "neither a RobotParams field nor an option"),
        ({"grid": {"seed": "1,2"}}, "--seeds"),
        ({"seeds": 3}, "no seed"),
        ({"grid": {"mu": "0.1,0.2"}, "n": 4}, "without --sample"),
        ({"sample": {"mu": "uniform:0.1:0.2"}}, "--n"),
        ({"grid": {"mu": "-0.1,0.2"}}, r"sweep case mu=-0\.1.*RobotParams\.mu"),
        ({"grid": {"ve": "2,5"}}, r"--grid ve: option ve = 5"),
        ({"grid": {"t_end": "0.3"}, "options": {"t_end": 0.5}}, "give it once"),
        ({"grid": {"mu": "0.2"}, "sample": {"mu": "uniform:0.1:0.2"}, "n": 2}, "give it once"),
        ({"grid": {"k": "1e9"}}, "unstable|stability"),
    ],
)
def test_bad_sweeps_are_refused_before_work(kwargs: dict, words: str) -> None:
    kwargs.setdefault("options", DRIVE)
    with pytest.raises(ParameterError, match=words):
        plan_sweep("drive", **kwargs)


def test_experiments_that_cannot_be_swept_or_fix_the_parameter() -> None:
    with pytest.raises(ParameterError, match=r"cannot be swept.*allowed: .*translate"):
        plan_sweep("leg-stiffness", grid={"mu": "0.2,0.3"})
    with pytest.raises(ParameterError, match=r"rotate-low-friction runs on a mu = 0\.1 surface"):
        plan_sweep("rotate-low-friction", grid={"mu": "0.2,0.3"})


# -- results ----------------------------------------------------------------------------------------------------


def test_serial_sweep_is_the_direct_measure() -> None:
    res = sweep("drive", grid={"mu": "0.2,0.36", "M": [0.0072, 0.009]}, options=DRIVE, workers=1,
                show_progress=False)  # fmt: skip
    ds = res.dataset
    assert ds.speed.dims == ("mu", "M") and ds.speed.shape == (2, 2)
    opts = get("drive").parse_options(DRIVE)
    direct = drive_rates(RobotParams(mu=0.2, M=0.009), opts)
    assert float(ds.speed.sel(mu=0.2, M=0.009)) == direct["speed"]  # bit for bit
    assert float(ds.speed.sel(mu=0.36, M=0.0072)) > 2e-3  # Table 1 at 3 V moves forward (plant.md T6: 3.42)
    table = res.to_pandas()
    assert len(table) == 4 and {"mu", "M", "speed", "yaw_rate", "status"} <= set(table.columns)
    assert set(ds.status.values.ravel()) == {"complete"}


def _same(a, b) -> None:  # type: ignore[no-untyped-def]
    metrics = [v for v in a.data_vars if v not in ("elapsed", "case_id", "status", "error")]
    assert metrics == [v for v in b.data_vars if v not in ("elapsed", "case_id", "status", "error")]
    for v in metrics:
        np.testing.assert_array_equal(a[v].values, b[v].values, err_msg=v)  # NaN == NaN, else bit equal


def test_unreachable_scheduler_is_one_line_exit_2(tmp_path: Path, capsys: pytest.CaptureFixture) -> None:
    from stickslip.cli.main import main

    rc = main(["sweep", "drive", "--grid", "mu=0.2,0.3", "--opt", "t_end=0.5", "--scheduler", "tcp://127.0.0.1:9",
               "--out", str(tmp_path / "o")])  # fmt: skip
    err = capsys.readouterr().err.strip().splitlines()
    assert rc == 2 and len(err) == 1 and "--scheduler tcp://127.0.0.1:9" in err[0]
    assert not (tmp_path / "o" / CASES).exists()


@pytest.mark.parametrize(
    ("args", "words"),
    [(["--grid", "mass=1,2"], "--grid mass"), (["--grid", "mu=0.1:0.5"], "start:stop:count"),
     (["--sample", "mu=uniform:0.4:0.2", "--n", "4"], "not below"), (["--grid", "mu=0.1", "--grid", "mu=0.2"],
     "given twice"), (["--grid", "mu=0.2", "--seeds", "2"], "no seed")],
)  # fmt: skip
def test_cli_bad_input(tmp_path: Path, capsys: pytest.CaptureFixture, args: list[str], words: str) -> None:
    from stickslip.cli.main import main

    rc = main(["sweep", "drive", *args, "--out", str(tmp_path / "o")])
    err = capsys.readouterr().err.strip().splitlines()
    assert rc == 2 and len(err) == 1 and words in err[0], err


# -- files, resume, faults --------------------------------------------------------------------------------------


def test_files_whole_and_resume_computes_only_the_missing(tmp_path: Path) -> None:
    out = tmp_path / "sw"
    kw = {"grid": {"mu": "0.2:0.5:4"}, "options": DRIVE, "workers": 1, "show_progress": False}
    first = sweep("drive", out=out, **kw)
    assert first.computed == 4 and (out / DATASET).is_file() and (out / "sweep_speed_yaw_rate.png").is_file()
    manifest = json.loads((out / "run.json").read_text())
    assert manifest["status"] == "complete" and len(manifest["files"]) == 6
    assert first.dataset.speed.attrs["units"] == "m/s" and first.dataset.mu.attrs["units"] == "1"
    for path in (out / CASES).glob("*.json"):
        rec = json.loads(path.read_text())
        assert rec["status"] == "complete" and rec["params"]["mu"] == rec["values"]["mu"] and rec["host"]
    from stickslip.report.summary import summary_markdown

    table = summary_markdown(out).splitlines()
    assert table[2].startswith("| mu | speed | yaw_rate | failed |") and len(table) == 4 + 4
    with pytest.raises(ParameterError, match="--resume"):
        sweep("drive", out=out, **kw)
    # lose two cases (as an interrupt would have): resume computes those two only, with the same numbers
    for path in sorted((out / CASES).glob("*.json"))[:2]:
        path.unlink()
    with pytest.raises(ParameterError, match="not complete"):  # the manifest no longer matches its files
        summary_markdown(out)
    again = sweep("drive", out=out, resume=True, **kw)
    assert again.computed == 2
    _same(first.dataset, load_sweep(out))
    with pytest.raises(ParameterError, match="different sweep"):
        sweep("drive", out=out, resume=True, **{**kw, "grid": {"mu": "0.2:0.5:5"}})


def test_two_identical_sweeps_write_byte_identical_files(tmp_path: Path) -> None:
    import hashlib

    kw = {"grid": {"mu": "0.2:0.5:3"}, "options": DRIVE, "workers": 1, "show_progress": False}
    digests = []
    for name in ("a", "b"):
        sweep("drive", out=tmp_path / name, **kw)
        digests.append(hashlib.sha256((tmp_path / name / DATASET).read_bytes()).hexdigest())
    assert digests[0] == digests[1]
    ds = load_sweep(tmp_path / "a")
    assert ds.attrs["Conventions"] == "CF-1.8" and "elapsed" not in ds  # each case's wall time: its record


def test_a_sweep_dataset_without_its_variables_is_reported_not_a_traceback(tmp_path: Path, capsys) -> None:
    """Even when the manifest has been made to match the edited file (only its content is wrong)."""
    import hashlib

    import xarray as xr

    from stickslip.cli.main import main

    out = tmp_path / "sw"
    sweep("drive", out=out, grid={"mu": "0.2,0.3"}, options=DRIVE, workers=1, show_progress=False)
    path = out / DATASET
    xr.load_dataset(path).drop_vars("status").to_netcdf(path)
    manifest = json.loads((out / "run.json").read_text())
    data = path.read_bytes()
    for f in manifest["files"]:
        if f["path"] == DATASET:
            f["size"], f["sha256"] = len(data), hashlib.sha256(data).hexdigest()
    (out / "run.json").write_text(json.dumps(manifest))
    with pytest.raises(ParameterError, match=rf"incomplete: {path}: no status"):
        load_sweep(out)
    capsys.readouterr()
    assert main(["summary", str(out)]) == 2
    err = capsys.readouterr().err
    assert "incomplete" in err and "Traceback" not in err and len(err.strip().splitlines()) == 1


def test_damaged_case_records_are_reported_and_computed_again_on_resume(tmp_path: Path, capsys) -> None:
    out = tmp_path / "sw"
    kw = {"grid": {"mu": "0.2:0.5:4"}, "options": DRIVE, "workers": 1, "show_progress": False}
    first = sweep("drive", out=out, **kw)
    paths = sorted((out / CASES).glob("*.json"))
    good = json.loads(paths[3].read_text())
    paths[0].write_text("[]")  # not a record
    paths[1].write_text(json.dumps({**json.loads(paths[1].read_text()), "metrics": {"speed": "fast"}}))
    paths[2].write_text('{"case_id": 1')  # cut short
    capsys.readouterr()
    again = sweep("drive", out=out, resume=True, **kw)
    err = capsys.readouterr().err
    assert again.computed == 3 and "Traceback" not in err
    assert f"incomplete: {paths[0]}: a list, not a case record" in err
    assert f"incomplete: {paths[1]}: metric speed = 'fast' is not a number" in err
    assert f"incomplete: {paths[2]}: not readable JSON" in err
    _same(first.dataset, load_sweep(out))
    assert json.loads(paths[3].read_text()) == good


@pytest.mark.parametrize(
    ("rec", "problem"),
    [([], "a list, not a case record"), ({"case_id": "b", "status": "complete"}, "case_id 'b', not 'a'"),
     ({"case_id": "a", "status": "done"}, "status 'done'"), ({"case_id": "a", "status": "complete"}, "no metrics"),
     ({"case_id": "a", "status": "complete", "metrics": {"v": [1]}}, "metric v = [1] is not a number"),
     ({"case_id": "a", "status": "complete", "metrics": {"v": "nan", "w": None, "z": 1.5}}, ""),
     ({"case_id": "a", "status": "failed"}, "")],
)  # fmt: skip
def test_what_makes_a_case_record_unusable(rec: object, problem: str) -> None:
    from stickslip.runs.sweep import record_problem

    assert record_problem(rec, "a").startswith(problem) and bool(record_problem(rec, "a")) == bool(problem)


@pytest.fixture
def flaky() -> object:
    """An experiment whose measure fails at ve = 1 and kills its process at ve = -1 (in-process use only)."""

    def measure(params: RobotParams, options: dict) -> dict[str, float]:
        if options["ve"] == 1.0:
            raise RuntimeError("boom at ve = 1")
        return {"ve_squared": options["ve"] ** 2}

    register("flaky-test", "test only", measure=measure, ve=Option(0.0, "a number", low=-3.0, high=3.0))(
        lambda ctx: []
    )
    yield
    REGISTRY.pop("flaky-test")


def test_a_failing_case_is_recorded_and_the_sweep_goes_on(tmp_path: Path, flaky: object) -> None:
    for executor in (None, cf.ThreadPoolExecutor(2)):
        out = tmp_path / f"o{executor is None}"
        res = sweep("flaky-test", grid={"ve": "0,1,2"}, executor=executor, workers=1 if executor is None else None,
                    out=out, show_progress=False)  # fmt: skip
        ds = res.dataset
        assert list(ds.status.values) == ["complete", "failed", "complete"]
        assert np.isnan(ds.ve_squared.values[1]) and ds.ve_squared.values[2] == 4.0
        assert "boom at ve = 1" in str(ds.error.values[1])
        failed = [json.loads(p.read_text()) for p in (out / CASES).glob("*.json")]
        assert sum(r["status"] == "failed" for r in failed) == 1
        assert any("RuntimeError: boom" in (r["error"] or "") for r in failed)
        if executor is not None:
            executor.shutdown()


def test_integer_and_named_option_axes() -> None:
    plan = plan_sweep("translate", grid={"tune_evals": "2,4", "allocation": "phase,mixer"},
                      options={"t_end": 0.3})  # fmt: skip
    assert sorted({c.options["tune_evals"] for c in plan.cases}) == [2, 4]
    assert all(isinstance(c.options["tune_evals"], int) for c in plan.cases)
    with pytest.raises(ParameterError, match=r"allocation = '1'"):
        plan_sweep("translate", grid={"allocation": "1,2"}, options={"t_end": 0.3})
    with pytest.raises(ParameterError, match=r"tune_evals = 0"):
        plan_sweep("translate", grid={"tune_evals": "0,2"}, options={"t_end": 0.3})


def test_more_refusals() -> None:
    with pytest.raises(ParameterError, match="seed"):
        plan_sweep("translate", seeds=[2**31, 1], options={"t_end": 0.3})
    with pytest.raises(ParameterError, match="--sample-seed 3: without --sample"):
        plan_sweep("drive", grid={"mu": "0.2,0.3"}, sample_seed=3, options=DRIVE)
    from stickslip.runs.executors import connect_scheduler, worker_count

    for bad in ("foo", "tls://127.0.0.1:1", "tcp://127.0.0.1:99999"):
        t0 = time.monotonic()
        with pytest.raises(ParameterError, match="--scheduler"):
            connect_scheduler(bad)
        assert time.monotonic() - t0 < 5.0
    with pytest.raises(ParameterError, match="--workers"):
        worker_count(100_000)


def test_resume_compares_what_the_options_mean(tmp_path: Path) -> None:
    kw = {"grid": {"mu": "0.2,0.3"}, "workers": 1, "show_progress": False, "out": tmp_path / "o"}
    sweep("drive", options=DRIVE, **kw)
    again = sweep("drive", options={**DRIVE, "ve": "3"}, resume=True, **kw)  # the default, spelt out
    assert again.computed == 0


def test_cli_set_and_grid_of_one_parameter(tmp_path: Path, capsys: pytest.CaptureFixture) -> None:
    from stickslip.cli.main import main

    rc = main(["sweep", "drive", "--set", "mu=0.3", "--grid", "mu=0.2,0.4", "--out", str(tmp_path / "o")])
    assert rc == 2 and "--set mu and --grid mu" in capsys.readouterr().err


def test_warnings_are_printed_once_and_recorded(tmp_path: Path, capsys: pytest.CaptureFixture) -> None:
    res = sweep("drive", grid={"h": "0.0057,100,200"}, options=DRIVE, workers=1, out=tmp_path / "o")
    err = capsys.readouterr().err
    assert err.count("unloaded leg") == 1
    manifest = json.loads((tmp_path / "o" / "run.json").read_text())
    assert any("unloaded leg" in w and "(2 cases)" in w for w in manifest["warnings"])
    assert list(res.dataset.n_warnings.values) == [0, 1, 1]


def test_every_numeric_axis_has_its_unit_parameters_and_options_alike() -> None:
    ds = sweep("drive", grid={"mu": "0.2,0.3", "ve": "2.5,3"}, options=DRIVE, workers=1,
               show_progress=False).dataset  # fmt: skip
    assert ds.mu.attrs["units"] == "1" and ds.ve.attrs["units"] == "V"
