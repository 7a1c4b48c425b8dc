"""The stickslip command line end to end: experiments run into folders, their files, ``summary`` of them."""

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import xarray as xr

import stickslip.experiments  # noqa: F401  (registers every experiment)
from stickslip.cli.main import main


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
            assert set(METRICS) | {"iae_after_arrival", "arrival_time", "gains_tv", "gain_jump_after_arrival",
                                   "gains_tv_after_arrival"} <= set(loops[loop])  # fmt: skip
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
        for path in (tmp_path / name).glob("*.nc"):  # CF: numeric coordinate variables are monotonic
            with xr.open_dataset(path, engine="scipy") as ds:
                for c in ds.coords.values():
                    if c.ndim == 1 and c.dims == (c.name,) and c.dtype.kind in "fi" and c.size > 1:
                        d = np.diff(c.values.astype(float))
                        assert np.all(d > 0) or np.all(d < 0), (path.name, c.name, c.values)


def test_path_scenario_writes_the_plane_figure_and_path_metrics(tmp_path):
    import json

    assert main(["run", "goto", "--out", str(tmp_path), "--quick", "--opt", "x=0.005", "--opt", "y=0.0"]) == 0
    metrics = json.loads((tmp_path / "metrics.json").read_text())
    assert {"cross_track_rms", "final_distance"} <= set(metrics["neural"]["path"])
    assert (tmp_path / "goto_plane.png").stat().st_size > 10_000
    info = json.loads((tmp_path / "scenario.json").read_text())
    assert info["path"][-1] == [0.005, 0.0] and info["options"]["x"] == 0.005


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
