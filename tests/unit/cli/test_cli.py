"""The stickslip command line: listing, running, and clear errors (exit 2, no traceback)."""

import pytest

import stickslip.experiments  # noqa: F401  (registers every experiment)
from stickslip.cli.main import main
from stickslip.common.validation import ParameterError
from stickslip.runs import experiment as experiments
from stickslip.runs.runner import run_experiments


def test_list_names_every_experiment(capsys):
    assert main(["list"]) == 0
    out = capsys.readouterr().out
    for name in ("leg-stiffness", "friction", "motion-map"):
        assert name in out


def test_params_shows_table1(capsys):
    assert main(["params"]) == 0
    out = capsys.readouterr().out
    assert "mu = 0.36" in out and "[N/m]" in out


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
    monkeypatch.setattr(experiments, "REGISTRY", fake)
    assert main(["run", "all", "--out", str(tmp_path)]) == 1
    assert (tmp_path / "b" / "ok.txt").read_text() == "ok"
    assert "diverged" in (tmp_path / "a" / "error.txt").read_text()
    assert "failed: a" in capsys.readouterr().err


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
        (["friction", "--opt", "duration=9000"], "allowed: --opt record_interval >= "),
        (["friction", "--force", "--resume"], "--force and --resume: give one"),
        (["benchmark", "--quick", "--opt", "k_high=1e9"],
         "option k_high = 1e+09 N/m with mass_low = 0.7: that robot is unstable at the plant step dt = 1e-05 s"),
        (["benchmark", "--quick", "--opt", "resume=1"], "resume"),
        (["drive", "--opt", "phase=50"],
         "option phase = 50.0 is out of range; allowed: a finite number >= -6.28319 and <= 6.28319"),
        (["motion-map", "--opt", "grid=100000"],
         "option grid = 100000 is out of range; allowed: an integer >= 2 and <= 501"),
        (["drive", "--quick", "--phase-mismatch", "1e300"],
         "--phase-mismatch = 1e+300 is out of range; allowed: a finite number >= -6.28319 and <= 6.28319"),
    ],
)  # fmt: skip
def test_inputs_that_cannot_be_honoured_are_refused_before_any_work(tmp_path, capsys, argv, message):
    assert main(["run", *argv, "--out", str(tmp_path / "d")]) == 2
    err = capsys.readouterr().err
    assert message in err and err.count("\n") == 1 and "Traceback" not in err
    assert not (tmp_path / "d").exists()


EMPTY_OUT_COMMANDS = [["run", "drive", "--quick"], ["sweep", "drive", "--quick", "--grid", "mu=0.2,0.3"],
                      ["reproduce", "--quick"], ["animate", "."]]  # fmt: skip


@pytest.mark.parametrize("argv", EMPTY_OUT_COMMANDS)
@pytest.mark.parametrize("out", ["", "  "])
def test_an_empty_out_is_refused_not_read_as_the_current_folder(tmp_path, monkeypatch, capsys, argv, out):
    monkeypatch.chdir(tmp_path)
    with pytest.raises(SystemExit) as stop:
        main([*argv, "--out", out])
    assert stop.value.code == 2
    assert "argument --out: " in capsys.readouterr().err
    assert not any(tmp_path.iterdir())
    with pytest.raises(ParameterError, match="an empty name"):
        run_experiments(["drive"], out, quick=True)


@pytest.mark.parametrize("name", list(experiments.REGISTRY))
def test_every_experiment_passes_its_checks_in_its_quick_form_and_refuses_an_unknown_option(
    tmp_path, capsys, no_work, name
):
    """Each experiment of the catalogue, through every check of ``run`` (the work itself stubbed): its quick
    options are valid for it and recorded as quick, and an option it does not have is refused by name."""
    out = tmp_path / "o"
    assert main(["run", name, "--quick", "--out", str(out)]) == 0
    ((kind, ran, target, ctx, config, _),) = no_work
    assert (kind, ran, target) == ("run", name, out) and config["quick"] is True
    assert set(ctx.options) == set(experiments.get(name).options)
    assert main(["run", name, "--opt", "no_such_option=1", "--out", str(tmp_path / "p")]) == 2
    err = capsys.readouterr().err
    assert f"unknown option(s) no_such_option for experiment {name}" in err and err.count("\n") == 1
    assert not (tmp_path / "p").exists()


def test_run_all_nests_every_experiment_of_the_catalogue_but_the_benchmark(tmp_path, no_work):
    """``run all --quick`` runs each experiment with ``in_all`` into its own folder under ``--out`` (the work
    itself stubbed; ``reproduce --quick``, tests/system/report/test_reproduce_e2e.py, runs every one of them)."""
    out = tmp_path / "all"
    assert main(["run", "all", "--out", str(out), "--quick"]) == 0
    ran = {name: target for kind, name, target, *_ in no_work}
    assert ran == {n: out / n for n, e in experiments.REGISTRY.items() if e.in_all}
    assert all(config["quick"] is True for *_, config, _ in no_work)
    assert {n for n, e in experiments.REGISTRY.items() if not e.in_all} == {"benchmark", "benchmark-case", "path"}


@pytest.mark.parametrize("code", ["import stickslip", "import stickslip.cli.main",
                                  "from stickslip.cli.main import main; main(['--help'])"])  # fmt: skip
def test_the_package_and_the_parser_start_without_the_numerical_stack(code):
    """``import stickslip`` and the command line's parser load neither NumPy, Numba nor xarray (they come with
    the first name or command that needs them): ``stickslip --version`` starts in about 0.1 s."""
    import subprocess
    import sys

    heavy = "('numpy', 'numba', 'xarray', 'scipy', 'matplotlib')"
    probe = (f"import sys\ntry:\n    {code}\nexcept SystemExit:\n    pass\n"
             f"print(sorted(m for m in {heavy} if m in sys.modules))")  # fmt: skip
    done = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True, timeout=60)
    assert done.returncode == 0, done.stderr
    assert done.stdout.strip().splitlines()[-1] == "[]", done.stdout


def test_the_public_names_load_on_first_use():
    import stickslip as ss

    assert set(ss.__all__) <= set(dir(ss))
    assert ss.simulate.__module__ == "stickslip.robot.simulation" and ss.RobotParams().mu == 0.36
    with pytest.raises(AttributeError, match="no attribute 'nope'"):
        _ = ss.nope
