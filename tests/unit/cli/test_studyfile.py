"""Study files (``stickslip run --config FILE``): parsing, precedence of the command line, every refusal, and
the example files installed with the package (``src/stickslip/examples/``: each checked fast here, each run in
its quick form in the slow test)."""

from pathlib import Path

import pytest

from stickslip.cli import studyfile
from stickslip.cli.main import main
from stickslip.studies.scenarios import SCENARIOS
from tests import helpers

EXAMPLES = helpers.EXAMPLES
EXAMPLE_FILES = sorted(EXAMPLES.glob("*.toml"))


def _write(tmp_path: Path, text: str, name: str = "study.toml") -> Path:
    path = tmp_path / name
    path.write_text(text)
    return path


def _is_sweep(path: Path) -> bool:
    return studyfile.load(path).is_sweep


BASE = """\
experiment = "drive"
out = "{out}"
quick = true

[robot]
mu = 0.3
k = 2e4

[options]
ve = 2.5
t_steady = 0.2
"""


def test_a_study_file_becomes_the_command_line_it_stands_for(tmp_path, no_work, capsys):
    path = _write(tmp_path, BASE.format(out=tmp_path / "o"))
    assert main(["run", "--config", str(path)]) == 0
    (_, name, target, ctx, config, extra) = no_work[0]
    assert name == "drive" and target == tmp_path / "o"
    assert ctx.params.mu == 0.3 and ctx.params.k == 2e4 and set(ctx.overridden) == {"mu", "k"}
    assert ctx.options["ve"] == 2.5 and ctx.options["t_steady"] == 0.2
    assert ctx.options["t_end"] == 0.5  # quick = true: the quick value of an option not given
    assert config["quick"] is True and config["phase_mismatch"] == 0.0
    out = capsys.readouterr().out
    expected = (f"stickslip run drive --out {tmp_path / 'o'} --set mu=0.3 --set k=20000.0 --opt ve=2.5 "
                "--opt t_steady=0.2 --quick")  # fmt: skip
    assert f"[study] {path}: {expected}" in out
    assert extra["study"]["command"] == expected.split()


def test_the_command_line_overrides_the_file_name_by_name(tmp_path, no_work):
    path = _write(tmp_path, BASE.format(out=tmp_path / "o"))
    argv = ["run", "--config", str(path), "--set", "mu=0.25", "--opt", "ve=-1", "--no-quick", "--out",
            str(tmp_path / "cli")]  # fmt: skip
    assert main(argv) == 0
    (_, _, target, ctx, config, _) = no_work[0]
    assert target == tmp_path / "cli"
    assert ctx.params.mu == 0.25 and ctx.params.k == 2e4  # --set mu replaces robot.mu only
    assert ctx.options["ve"] == -1.0 and ctx.options["t_steady"] == 0.2
    assert config["quick"] is False and ctx.options["t_end"] == 2.0  # --no-quick beats quick = true


def test_a_name_on_the_command_line_replaces_the_files_experiment(tmp_path, no_work, capsys):
    path = _write(tmp_path, f'experiment = "translate"\nout = "{tmp_path / "o"}"\n[options]\nseed = 1\n')
    assert main(["run", "track-ramp", "--config", str(path), "--quick"]) == 0
    assert no_work[0][1] == "track-ramp" and no_work[0][3].options["seed"] == 1
    assert main(["run", "friction", "--config", str(path)]) == 2  # the file's options are checked against it
    err = capsys.readouterr().err
    assert f"{path}:4: unknown key 'options.seed'; valid friction option keys: duration" in err


def test_phase_mismatch_resume_and_several_experiments(tmp_path, no_work):
    text = f'experiment = ["leg-stiffness", "friction"]\nout = "{tmp_path / "o"}"\nphase_mismatch = 0.05\n'
    path = _write(tmp_path, text + "resume = true\n")
    assert main(["run", "--config", str(path), "--quick"]) == 0
    assert [c[1] for c in no_work] == ["leg-stiffness", "friction"]
    assert all(c[3].phase_mismatch == 0.05 and c[2].name == c[1] for c in no_work)
    assert no_work.runner_kwargs[0]["resume"] is True
    no_work.clear()
    assert main(["run", "--config", str(path), "--quick", "--phase-mismatch", "0", "--force"]) == 0
    assert no_work[0][3].phase_mismatch == 0.0  # the command line's value
    kwargs = no_work.runner_kwargs[-1]
    assert kwargs["force"] is True and kwargs["resume"] is False  # --force replaces resume = true


SWEEP = """\
experiment = "drive"
out = "{out}"

[robot]
M = 0.008

[options]
ve = 3.0
vd = -3.0

[sweep]
workers = 1

[sweep.grid]
mu = [0.25, 0.36]
k = "2e4:2e5:2:log"
"""


def test_a_sweep_file_runs_through_run_and_sweep(tmp_path, no_work, capsys):
    path = _write(tmp_path, SWEEP.format(out=tmp_path / "sw"))
    for command in ("run", "sweep"):
        no_work.clear()
        assert main([command, "--config", str(path), "--quick"]) == 0
        (_, plan, kwargs) = no_work[0]
        assert plan.experiment == "drive" and len(plan.cases) == 4
        assert plan.config["grid"] == {"mu": [0.25, 0.36], "k": [2e4, 2e5]}
        assert plan.config["params"]["M"] == 0.008 and plan.config["options"]["t_end"] == 0.5
        assert kwargs["workers"] == 1 and kwargs["manifest"]["study"]["text"] == path.read_text()
    assert "stickslip sweep drive --out" in capsys.readouterr().out


def test_sweep_flags_replace_everything_the_file_says_about_a_name(tmp_path, no_work):
    path = _write(tmp_path, SWEEP.format(out=tmp_path / "sw"))
    argv = ["sweep", "--config", str(path), "--grid", "M=0.007,0.009", "--set", "mu=0.3", "--workers", "2"]
    assert main(argv) == 0
    (_, plan, kwargs) = no_work[0]
    assert plan.config["grid"] == {"k": [2e4, 2e5], "M": [0.007, 0.009]}  # --grid M replaces robot.M
    assert plan.config["params"]["mu"] == 0.3  # --set mu replaces the file's mu axis
    assert kwargs["workers"] == 2


def test_seeds_and_scheduler_precedence(tmp_path, no_work, monkeypatch):
    text = f'experiment = "translate"\nout = "{tmp_path / "sw"}"\n[options]\nseed = 4\n[sweep]\nseeds = [1, 2]\n'
    path = _write(tmp_path, text.replace("seed = 4\n", ""))
    assert main(["sweep", "--config", str(path), "--quick", "--opt", "seed=7"]) == 0  # --opt seed: no seeds
    assert no_work[-1][1].config["seeds"] == [7]
    path = _write(tmp_path, text.replace("seeds = [1, 2]\n", ""))
    assert main(["sweep", "--config", str(path), "--quick", "--seeds", "3"]) == 0  # --seeds: no seed option
    assert no_work[-1][1].config["seeds"] == [0, 1, 2]
    path = _write(tmp_path, SWEEP.format(out=tmp_path / "sw").replace("workers = 1", 'scheduler = "tcp://x:1"'))
    assert main(["sweep", "--config", str(path), "--workers", "1"]) == 0  # --workers replaces the scheduler
    assert no_work[-1][2]["workers"] == 1


@pytest.mark.parametrize(
    ("text", "message"),
    [
        (
            'experiment = "translate"\n[robot\nmu = 1\n',
            "study.toml:2:7: malformed TOML: Expected ']' at the end of a table declaration",
        ),
        ('experiment = "translate"\nmu = 1 2\n', "study.toml:2:8: malformed TOML:"),
        ('experimnt = "translate"\n', "study.toml:1: unknown key 'experimnt' (did you mean 'experiment'?)"),
        ('experiment = "translate"\n[robo]\nmu = 1\n', "study.toml:2: unknown key 'robo' (did you mean 'robot'?)"),
        (
            'experiment = "translate"\n\n[robot]\nmuu = 0.3\n',
            "study.toml:4: unknown key 'robot.muu' (did you mean 'robot.mu'?)",
        ),
        (
            'experiment = "translate"\nrobot.muu = 0.3\n',
            "study.toml:2: unknown key 'robot.muu' (did you mean 'robot.mu'?)",
        ),
        (
            'experiment = "translate"\n[robot]\nzzz = 1\n',
            "study.toml:3: unknown key 'robot.zzz'; valid RobotParams keys: M, I, l, d1, h, m_e",
        ),
        (
            'experiment = "translate"\n[options]\nsede = 1\n',
            "study.toml:3: unknown key 'options.sede' (did you mean 'options.seed'?)",
        ),
        (
            'experiment = "translate"\n[sweep]\nseed = 1\n',
            "study.toml:3: unknown key 'sweep.seed' (did you mean 'sweep.seeds'?)",
        ),
        (
            'experiment = "translate"\n[sweep.grid]\nmuu = [1, 2]\n',
            "study.toml:3: unknown key 'sweep.grid.muu' (did you mean 'sweep.grid.mu'?)",
        ),
        (
            'experiment = "translat"\n',
            "study.toml:1: experiment: unknown experiment 'translat' (did you mean 'translate'?)",
        ),
        ("experiment = 3\n", "study.toml:1: experiment: = 3; allowed: a name"),
        ('experiment = ["all", "friction"]\n', "'all' runs every experiment; allowed: 'all' alone"),
        (
            'experiment = "translate"\n[robot]\nmu = -0.3\n',
            "study.toml:3: robot.mu: RobotParams.mu = -0.3 is out of range; allowed: a finite number >= 0",
        ),
        (
            'experiment = "translate"\n[robot]\nmu = "0.3"\n',
            "study.toml:3: robot.mu: RobotParams.mu = '0.3' is not a number; allowed: a finite number >= 0",
        ),
        (
            'experiment = "translate"\n[robot]\nmismatch = true\n',
            "study.toml:3: robot.mismatch: RobotParams.mismatch = True is not a number; allowed: a finite number "
            "> -0.5 and < 0.5",
        ),
        ('experiment = "translate"\nrobot = 3\n', "study.toml:2: robot: = 3: expected a table ([robot])"),
        (
            'experiment = "translate"\n[options]\ntune_evals = 4.0\n',
            "study.toml:3: options.tune_evals: option tune_evals = 4.0 is not an integer; "
            "allowed: an integer >= 1",
        ),
        (
            'experiment = "translate"\n[options]\nt_end = "3"\n',
            "study.toml:3: options.t_end: option t_end = '3' is not a number; allowed: a number (unquoted)",
        ),
        (
            'experiment = "translate"\n[options]\nts = 2.0\n',
            "study.toml:3: options.ts: option ts = 2.0 is out of range; "
            "allowed: a finite number >= 0.0001 and <= 1",
        ),
        (
            'experiment = "translate"\n[options]\nallocation = "phases"\n',
            "study.toml:3: options.allocation: option allocation = 'phases'; allowed: phase, mixer, primitives",
        ),
        (
            'experiment = ["friction", "mass"]\n[options]\nduration = 1.0\n',
            "study.toml:2: options: options apply to one experiment at a time; allowed: one experiment",
        ),
        (
            'experiment = "translate"\nquick = "yes"\n',
            "study.toml:2: quick: = 'yes' is not true or false; allowed: true, false",
        ),
        ('experiment = "translate"\nout = 3\n', "study.toml:2: out: = 3 is not a non-empty string"),
        (
            'experiment = "friction"\nphase_mismatch = "x"\n',
            "study.toml:2: phase_mismatch: --phase-mismatch = 'x' is not a number; allowed: a finite number",
        ),
        ('out = "o"\n', 'study.toml: no experiment; allowed: experiment = "NAME" in the file'),
        (
            'experiment = "drive"\n[sweep]\nworkers = 0\n',
            "study.toml:3: sweep.workers: = 0; allowed: a whole number 1 ... 256",
        ),
        ('experiment = "drive"\n[sweep]\nn = 2.5\n', "study.toml:3: sweep.n: = 2.5 is not an integer"),
        (
            'experiment = "translate"\n[sweep]\nseeds = [1, 1]\n',
            "study.toml:3: sweep.seeds: --seeds [1, 1]: a seed is listed twice; allowed: each seed once",
        ),
        (
            'experiment = "drive"\n[sweep.sample]\nmu = "uniform:0.5:0.1"\n',
            "study.toml:3: sweep.sample.mu: --sample mu=uniform:0.5:0.1: low = 0.5 is not below high = 0.1",
        ),
        ('experiment = "drive"\n[sweep.grid]\nmu = "0.1:0.5"\n', "study.toml:3: sweep.grid.mu: "),
        (
            'experiment = "drive"\n[sweep.grid]\nve = [1.0, 9.0]\n',
            "study.toml:3: sweep.grid.ve: option ve = 9.0 is out of range; "
            "allowed: a finite number >= -3 and <= 3",
        ),
        (
            'experiment = "drive"\nphase_mismatch = 0.1\n[sweep]\n',
            "study.toml:2: phase_mismatch: a sweep has no phase mismatch",
        ),
        ('experiment = ["drive", "translate"]\n[sweep]\n', "study.toml:1: experiment: a sweep sweeps one"),
    ],
)
def test_bad_study_files_exit_2_with_one_line_before_any_work(
    tmp_path, capsys, monkeypatch, no_work, text, message
):
    monkeypatch.chdir(tmp_path)
    Path("study.toml").write_text(text)
    assert main(["run", "--config", "study.toml", "--out", "o"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "Traceback" not in err, err
    assert message in err, err
    assert not Path("o").exists() and not no_work


def test_missing_pieces_and_unreadable_files_are_refused(tmp_path, capsys):
    assert main(["run", "--config", str(tmp_path / "nope.toml"), "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err
    assert f"--config {tmp_path / 'nope.toml'}: cannot read it (No such file or directory)" in err
    path = _write(tmp_path, 'experiment = "translate"\n')
    assert main(["run", "--config", str(path)]) == 2
    assert 'no output folder; allowed: out = "DIR" in the file, or --out DIR' in capsys.readouterr().err
    bad = tmp_path / "latin1.toml"
    bad.write_bytes('experiment = "caf\xe9"\n'.encode("latin-1"))
    assert main(["run", "--config", str(bad), "--out", str(tmp_path / "o")]) == 2
    assert "not UTF-8 text" in capsys.readouterr().err
    assert main(["run", "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err
    assert "run: no experiment; allowed: NAME ... (stickslip list), 'all', or --config FILE" in err
    assert main(["run", "translate"]) == 2
    assert "run: no output folder; allowed: --out DIR" in capsys.readouterr().err
    assert main(["sweep", "--out", str(tmp_path / "o")]) == 2
    assert "sweep: no experiment; allowed: NAME (stickslip list), or --config FILE" in capsys.readouterr().err
    sweep = _write(tmp_path, SWEEP.format(out=tmp_path / "o"), "sweep.toml")
    assert main(["run", "--config", str(sweep), "--phase-mismatch", "0.1"]) == 2
    assert "the file is a sweep ([sweep]), and a sweep has no phase mismatch" in capsys.readouterr().err
    assert main(["run", "drive", "translate", "--config", str(sweep)]) == 2
    assert "is a sweep ([sweep]): it sweeps one experiment; allowed: one NAME" in capsys.readouterr().err
    assert not (tmp_path / "o").exists()


def test_the_usual_checks_still_apply_to_what_the_file_says(tmp_path, capsys):
    """A file's value valid on its own but not for the run (here a fixed parameter) is refused as on the
    command line, naming the parameter."""
    path = _write(tmp_path, 'experiment = "rotate-low-friction"\n[robot]\nmu = 0.2\n')
    assert main(["run", "--config", str(path), "--out", str(tmp_path / "o")]) == 2
    assert "--set mu=0.2: experiment rotate-low-friction runs on a mu = 0.1 surface" in capsys.readouterr().err


def test_there_is_one_example_per_closed_loop_scenario_and_more():
    names = {p.stem for p in EXAMPLE_FILES}
    assert set(SCENARIOS) <= names
    assert {"drive", "friction", "open-loop-figures", "sweep-drive", "sweep-translate"} <= names
    for path in EXAMPLE_FILES:
        text = path.read_text()
        assert text.startswith("#") and f"--config {path.name} --quick" in text, path.name
        assert f"stickslip example {path.stem} > {path.name}" in text, path.name
        keys = [ln for ln in text.splitlines() if ln and not ln.startswith(("#", "[")) and "=" in ln]
        assert all("#" in ln for ln in keys), f"{path.name}: every key has a comment"


@pytest.mark.parametrize("path", EXAMPLE_FILES, ids=lambda p: p.stem)
def test_every_example_is_valid_in_full_and_quick_form(tmp_path, no_work, path):
    """Parsed and put through every check of run / sweep (no work: the runners are stubbed)."""
    command = "sweep" if _is_sweep(path) else "run"
    for extra in ([], ["--quick"]):
        no_work.clear()
        assert main([command, "--config", str(path), "--out", str(tmp_path / "o"), *extra]) == 0
        assert no_work and all(c[0] == command for c in no_work)
