"""The stickslip command line: listing, running, and clear errors (exit 2, no traceback)."""

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import xarray as xr

from stickslip import experiments
from stickslip.cli import main


def test_list_names_every_experiment(capsys):
    assert main(["list"]) == 0
    out = capsys.readouterr().out
    for name in ("leg-stiffness", "friction", "motion-map"):
        assert name in out


def test_params_shows_table1(capsys):
    assert main(["params"]) == 0
    out = capsys.readouterr().out
    assert "mu = 0.36" in out and "[N/m]" in out


def test_run_friction_writes_netcdf_with_units_and_figures(tmp_path):
    assert main(["run", "friction", "--out", str(tmp_path), "--quick", "--set", "k=1e4"]) == 0
    ds = xr.open_dataset(tmp_path / "friction.nc", engine="scipy")
    assert ds.X.attrs["units"] == "m" and ds.phi.attrs["units"] == "rad" and ds.t.attrs["units"] == "s"
    assert ds.attrs["param_k"] == 1e4 and ds.attrs["swept"] == "mu"
    assert list(ds.drive.values) == ["455.6 rad/s", "3 V"]
    assert np.all(np.isfinite(ds.speed.values))
    pngs = sorted(p.name for p in tmp_path.glob("*.png"))
    assert pngs == ["friction_3V.png", "friction_455p6rad_s.png", "friction_speed.png"]
    assert all((tmp_path / p).stat().st_size > 10_000 for p in pngs)


def test_run_all_nests_outputs(tmp_path):
    assert main(["run", "all", "--out", str(tmp_path), "--quick"]) == 0
    for name in experiments.REGISTRY:
        assert list((tmp_path / name).glob("*.nc")), name


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["--set", "muu=0.2"], "--set muu: unknown RobotParams field; valid names: M, I, l, d1, h"),
        (["--set", "mu=-0.2"], "RobotParams.mu = -0.2 is out of range; allowed: a finite number >= 0"),
        (["--set", "mu=abc"], "--set mu=abc: 'abc' is not a number"),
        (["--set", "mu"], "expected NAME=VALUE"),
        (["--opt", "gird=3"], "unknown option(s) gird for experiment friction; valid options: duration"),
        (["--opt", "duration=0.1"], "option duration = 0.1 is out of range; allowed: a finite number >= 0.4"),
        (["--phase-mismatch", "nan"], "--phase-mismatch = nan is out of range"),
    ],
)
def test_bad_input_exits_2_with_one_line(tmp_path, capsys, argv, message):
    assert main(["run", "friction", "--out", str(tmp_path), *argv]) == 2
    err = capsys.readouterr().err
    assert message in err and "Traceback" not in err
    assert not list(tmp_path.iterdir())  # rejected before any work


def test_unknown_experiment_lists_valid_names(tmp_path, capsys):
    assert main(["run", "frictoin", "--out", str(tmp_path)]) == 2
    assert "valid names: leg-stiffness, friction, motion-map" in capsys.readouterr().err


def test_one_failing_experiment_does_not_lose_the_others(tmp_path, monkeypatch, capsys):
    def boom(ctx):
        raise RuntimeError("diverged")

    def fine(ctx):
        path = ctx.out / "ok.txt"
        path.write_text("ok")
        return [path]

    fake = {
        "a": experiments.Experiment("a", "fails", "", boom, {}),
        "b": experiments.Experiment("b", "works", "", fine, {}),
    }
    monkeypatch.setattr(experiments, "REGISTRY", fake)
    assert main(["run", "all", "--out", str(tmp_path)]) == 1
    assert (tmp_path / "b" / "ok.txt").read_text() == "ok"
    assert "diverged" in (tmp_path / "a" / "error.txt").read_text()
    assert "failed: a" in capsys.readouterr().err


def test_console_script_is_installed():
    exe = Path(sys.executable).with_name("stickslip")
    result = subprocess.run([str(exe), "run", "nope", "--out", "x"], capture_output=True, text=True, check=False)
    assert result.returncode == 2
    assert "unknown experiment 'nope'" in result.stderr and "Traceback" not in result.stderr


def test_closed_loop_scenario_writes_metrics_json_of_the_required_shape(tmp_path):
    import json

    from stickslip.metrics import METRICS

    assert main(["run", "translate", "--out", str(tmp_path), "--quick"]) == 0
    metrics = json.loads((tmp_path / "metrics.json").read_text())
    assert set(metrics) == {"neural", "fixed"}
    for loops in metrics.values():
        assert set(loops) == {"translation", "rotation"}
        for m in loops.values():
            assert set(METRICS) <= set(m)
    run = json.loads((tmp_path / "scenario.json").read_text())
    assert run["tuning"]["evaluations"] >= 1 and len(run["tuning"]["tuned_gains"]) == 3
    for name in ("neural.nc", "fixed.nc", "translate_tracking.png", "translate_gains.png"):
        assert (tmp_path / name).stat().st_size > 0
    ds = xr.open_dataset(tmp_path / "neural.nc", engine="scipy")
    assert ds.Kp_t.attrs["units"] == "V/m"


def test_robustness_scenario_reports_iae_after_the_change(tmp_path):
    import json

    assert main(["run", "robust-friction", "--out", str(tmp_path), "--quick"]) == 0
    metrics = json.loads((tmp_path / "metrics.json").read_text())
    assert "iae_after_change" in metrics["neural"]["translation"]


def test_summary_tabulates_closed_loop_results(tmp_path, capsys):
    assert main(["run", "translate", "track-ramp", "--out", str(tmp_path), "--quick"]) == 0
    capsys.readouterr()
    assert main(["summary", str(tmp_path)]) == 0
    out = capsys.readouterr().out
    assert out.count("| translate | translation |") == 1 and "| track-ramp | translation |" in out
    assert main(["summary", str(tmp_path / "nope")]) == 2


def test_design_and_seed_studies_run_quick(tmp_path):
    assert main(["run", "neural-design", "seed-study", "--out", str(tmp_path), "--quick"]) == 0
    ds = xr.open_dataset(tmp_path / "neural-design" / "neural-design.nc", engine="scipy")
    assert ds.iae.dims == ("multiplier", "eta", "seed") and np.all(np.isfinite(ds.iae.values))
    import json

    seeds = json.loads((tmp_path / "seed-study" / "seed-study.json").read_text())
    assert "translate" in seeds and seeds["translate"]["max"]["iae"] >= seeds["translate"]["min"]["iae"]
