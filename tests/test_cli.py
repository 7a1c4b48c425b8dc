"""The stickslip command line: listing, running, and clear errors (exit 2, no traceback)."""

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import xarray as xr

from stickslip.cli.main import main
from stickslip.runs import experiment as experiments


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


@pytest.mark.slow
def test_run_all_nests_outputs(tmp_path):
    assert main(["run", "all", "--out", str(tmp_path), "--quick"]) == 0
    for name, exp in experiments.load_catalogues().items():
        if exp.in_all:
            assert list((tmp_path / name).glob("*.nc")), name
        else:  # the fair benchmark runs on its own
            assert not (tmp_path / name).exists(), name
    assert {n for n, e in experiments.load_catalogues().items() if not e.in_all} == {"benchmark", "benchmark-case"}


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
    names = "leg-stiffness, friction, mass, actuator-location, base-length, eccentric-mass, eccentric-radius"
    assert f"valid names: {names}, motion-map" in capsys.readouterr().err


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
    experiments.load_catalogues()  # the real catalogue loaded first: it must not register into the fake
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

    from stickslip.control.metrics import METRICS, RUN_METRICS

    assert main(["run", "translate", "--out", str(tmp_path), "--quick"]) == 0
    metrics = json.loads((tmp_path / "metrics.json").read_text())
    assert set(metrics) == {"neural", "fixed"}
    for loops in metrics.values():
        assert set(loops) == {"translation", "rotation", "run"}
        for loop in ("translation", "rotation"):
            assert set(METRICS) | {"iae_after_arrival", "arrival_time", "gains_tv"} <= set(loops[loop])
        assert set(RUN_METRICS) == set(loops["run"])
    info = json.loads((tmp_path / "scenario.json").read_text())
    assert info["tuning"]["evaluations"] >= 1 and len(info["tuning"]["tuned_gains"]) == 3
    assert info["settings"]["allocation"] == "phase" and info["options"]["seed"] == 0
    for name in ("neural.nc", "fixed.nc", "translate_tracking.png", "translate_gains.png"):
        assert (tmp_path / name).stat().st_size > 0
    ds = xr.open_dataset(tmp_path / "neural.nc", engine="scipy")
    assert ds.Kp_t.attrs["units"] == "V/m"


def test_robustness_scenario_reports_iae_after_the_change(tmp_path):
    import json

    assert main(["run", "robust-friction", "--out", str(tmp_path), "--quick"]) == 0
    metrics = json.loads((tmp_path / "metrics.json").read_text())
    assert "iae_after_change" in metrics["neural"]["translation"]


def test_two_experiments_nest_outputs(tmp_path):
    assert main(["run", "phase-map", "motion-map", "--out", str(tmp_path), "--quick"]) == 0
    for name in ("phase-map", "motion-map"):
        assert list((tmp_path / name).glob("*.nc")), name


def test_path_scenario_writes_the_plane_figure_and_path_metrics(tmp_path):
    import json

    assert main(["run", "goto", "--out", str(tmp_path), "--quick", "--opt", "x=0.005", "--opt", "y=0.0"]) == 0
    metrics = json.loads((tmp_path / "metrics.json").read_text())
    assert {"cross_track_rms", "final_distance"} <= set(metrics["neural"]["path"])
    assert (tmp_path / "goto_plane.png").stat().st_size > 10_000
    info = json.loads((tmp_path / "scenario.json").read_text())
    assert info["path"][-1] == [0.005, 0.0] and info["options"]["x"] == 0.005


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["rotate", "--opt", "allocation=magic"], "option allocation = 'magic'; allowed: phase, mixer, primitive"),
        (["circle", "--opt", "radius=0"], "option radius = 0.0 is out of range; allowed: a finite number >= 1e-0"),
        (["translate", "--set", "tau_m=-1"], "RobotParams.tau_m = -1.0 is out of range; allowed: a finite"),
        (["translate", "--set", "mismatch=0.5"], "RobotParams.mismatch = 0.5 is out of range"),
        (["goto", "--opt", "x=0", "--opt", "y=0"], "the goal is the start"),
        (["translate", "--opt", "deadzone=1.5"], "option deadzone = 1.5 acts only with the mixer"),
        (["rotate", "--opt", "encoder=commanded", "--opt", "allocation=mixer"], "acts only with the phase"),
        (["translate", "--opt", "t_end=0.005"], "option t_end = 0.005 s is too short; allowed: 0"),
        (["goto", "--opt", "tune_evals=3"], "unknown option(s) tune_evals for experiment goto"),
        (["phase-map", "--set", "tau_m=0.03"], "phase-map computes the map of a relation that stays put"),
        (["phase-map", "--set", "mu=0.2"], "phase-map sweeps mu"),
        (["translate", "--set", "mu=5"], "gives no forward motion"),
        (["translate", "--set", "mu=0.2", "--set", "mu=0.3"], "--set mu given twice (0.2 and 0.3)"),
        (["translate", "translate"], "experiment translate named twice"),
    ],
)
def test_closed_loop_bad_input_exits_2_with_one_line(tmp_path, capsys, argv, message):
    assert main(["run", *argv, "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err
    assert message in err and "Traceback" not in err and err.count("\n") == 1


def test_summary_tabulates_closed_loop_results(tmp_path, capsys):
    assert main(["run", "translate", "track-ramp", "--out", str(tmp_path), "--quick"]) == 0
    capsys.readouterr()
    assert main(["summary", str(tmp_path)]) == 0
    out = capsys.readouterr().out
    assert out.count("| translate | translation |") == 1 and "| track-ramp | translation |" in out
    assert main(["summary", str(tmp_path / "nope")]) == 2
    assert main(["summary", str(tmp_path / "translate")]) == 0  # one scenario's folder
    assert "| translate | translation |" in capsys.readouterr().out
    (tmp_path / "translate" / "metrics.json").write_text('{"neural": ')  # corrupt
    (tmp_path / "track-ramp" / "run.json").write_text("{")
    capsys.readouterr()
    assert main(["summary", str(tmp_path)]) == 2
    captured = capsys.readouterr()
    assert captured.err.count("\n") == 1 and "Traceback" not in captured.err
    assert "no complete closed-loop results" in captured.err and "translate (metrics.json has" in captured.err
    assert "track-ramp (" in captured.err and "not valid JSON" in captured.err
    (tmp_path / "empty").mkdir()
    assert main(["summary", str(tmp_path / "empty")]) == 2
    assert "is empty" in capsys.readouterr().err


def test_summary_marks_a_running_scenario_incomplete(tmp_path, capsys):
    assert main(["run", "translate", "rotate-low-friction", "--out", str(tmp_path), "--quick"]) == 0
    manifest = json.loads((tmp_path / "translate" / "run.json").read_text())
    manifest["status"] = "running"
    (tmp_path / "translate" / "run.json").write_text(json.dumps(manifest))
    capsys.readouterr()
    assert main(["summary", str(tmp_path)]) == 0
    out = capsys.readouterr().out
    assert "| translate |" not in out and "| rotate-low-friction | rotation |" in out
    assert "Incomplete, not in the table (rerun with --resume): translate (status running)" in out
    with pytest.raises(SystemExit):
        main(["summary"])
    assert main(["summary", str(tmp_path / "translate" / "neural.nc")]) == 2


def test_explicit_options_win_over_quick_and_are_recorded(tmp_path):
    out = tmp_path / "t"
    argv = ["run", "translate", "--quick", "--opt", "t_end=5", "--opt", "tune_evals=6", "--out", str(out)]
    assert main(argv) == 0
    m = json.loads((out / "run.json").read_text())
    assert m["status"] == "complete" and m["command"] == ["stickslip", *argv]
    assert m["config"]["options"]["t_end"] == 5.0 and m["config"]["options"]["tune_evals"] == 6
    assert m["seed"] == 0 and m["config"]["quick"] is True and m["config"]["params"]["mu"] == 0.36
    assert 4 < json.loads((out / "scenario.json").read_text())["tuning"]["evaluations"] <= 6
    ds = xr.open_dataset(out / "neural.nc", engine="scipy")
    assert float(ds.t[-1]) == pytest.approx(5.0, abs=0.011)
    assert main(["run", "motion-map", "--quick", "--opt", "grid=9", "--out", str(tmp_path / "m")]) == 0
    mm = xr.open_dataset(tmp_path / "m" / "motion-map.nc", engine="scipy")
    assert mm.V_e.size == 9 and mm.attrs["t_measure"] == 0.2  # the options not given keep their quick values


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (
            ["friction", "--set", "k=1e9"],
            "friction: k = 1e9 makes the plant step dt = 1e-5 s unstable (limit 1.52e-6 s); allowed: k <= 2.3e7",
        ),
        (["all", "--set", "k=1e9"], "experiment leg-stiffness sweeps k"),
        (["motion-map", "--set", "k=1e9"], "motion-map: k = 1e9 makes the plant step dt = 1e-5 s unstable"),
        (["leg-stiffness", "--set", "k=5000"], "--set k=5000: experiment leg-stiffness sweeps k"),
        (["friction", "--set", "mu=0.05"], "--set mu=0.05: experiment friction sweeps mu"),
        (["rotate-low-friction", "--set", "mu=0.5"], "rotate-low-friction runs on a mu = 0.1 surface"),
        (["translate", "--phase-mismatch", "3.14159"], "--phase-mismatch 3.14159: experiment translate does not"),
        (["translate", "--opt", "deadzone=-0.5"], "option deadzone = -0.5 is out of range"),
        (["translate", "--opt", "t_end=100000"], "GiB of memory (limit 4 GiB, settable with STICKSLIP_MEMORY"),
        (["friction", "--opt", "duration=100000"], "allowed: --opt record_interval >= "),
        (["friction", "--force", "--resume"], "--force and --resume: give one"),
    ],
)  # fmt: skip
def test_inputs_that_cannot_be_honoured_are_refused_before_any_work(tmp_path, capsys, argv, message):
    assert main(["run", *argv, "--out", str(tmp_path / "d")]) == 2
    err = capsys.readouterr().err
    assert message in err and err.count("\n") == 1 and "Traceback" not in err
    assert not (tmp_path / "d").exists()


def test_phase_mismatch_acts_where_accepted(tmp_path):
    assert main(["run", "friction", "--quick", "--phase-mismatch", "0.5", "--out", str(tmp_path)]) == 0
    ds = xr.open_dataset(tmp_path / "friction.nc", engine="scipy")
    assert ds.attrs["phase_mismatch"] == 0.5 and float(abs(ds.phi).max()) > 1e-4


def test_design_and_seed_studies_run_quick(tmp_path):
    assert main(["run", "neural-design", "seed-study", "--out", str(tmp_path), "--quick"]) == 0
    ds = xr.open_dataset(tmp_path / "neural-design" / "neural-design.nc", engine="scipy")
    assert ds.attrs["param_mu"] == 0.36 and ds.attrs["param_k"] == 72_509.185  # every robot parameter
    assert ds.iae.dims == ("multiplier", "eta", "seed") and np.all(np.isfinite(ds.iae.values))
    import json

    seeds = json.loads((tmp_path / "seed-study" / "seed-study.json").read_text())
    assert "translate" in seeds and seeds["translate"]["max"]["iae"] >= seeds["translate"]["min"]["iae"]
