"""The fair benchmark (issue 9, items 1 and 5): population, training on the nominal robot only, the pipeline's
files, bad input, and the paper's design."""

import dataclasses

import numpy as np
import pytest

from stickslip.cli.main import main
from stickslip.common.validation import ParameterError
from stickslip.control.closed_loop import run_closed_loop
from stickslip.control.design import DESIGNS, HAND_T, default_design, design_named, paper_design
from stickslip.control.metrics import loop_metrics
from stickslip.robot.params import RobotParams
from stickslip.runs.experiment import get
from stickslip.studies import protocol as bm

NOMINAL = RobotParams()


def test_population_is_reproducible_and_within_bounds():
    pop = bm.Population()
    a = pop.draw(200, 0, NOMINAL)
    assert a == pop.draw(200, 0, NOMINAL)
    assert a != pop.draw(200, 7, NOMINAL)
    arr = {f: np.array([getattr(r, f) for r in a]) for f in ("mu", "M", "k", "motor_gain", "mismatch", "tau_m")}
    assert arr["mu"].min() >= 0.15 and arr["mu"].max() <= 0.45
    assert arr["M"].min() >= 0.7 * NOMINAL.M and arr["M"].max() <= 1.3 * NOMINAL.M
    assert arr["k"].min() >= 1e4 and arr["k"].max() <= 1e5
    assert np.median(np.log10(arr["k"])) == pytest.approx(4.5, abs=0.15)  # log-uniform
    assert arr["motor_gain"].min() >= 0.9 and arr["motor_gain"].max() <= 1.1
    assert np.abs(arr["mismatch"]).max() <= 0.01
    assert arr["tau_m"].min() >= 0.0 and arr["tau_m"].max() <= 0.05
    # the other fields are the nominal robot's
    assert {r.I for r in a} == {NOMINAL.I} and {r.l for r in a} == {NOMINAL.l}


def test_training_and_test_robots_are_disjoint():
    pop = bm.Population()
    test = pop.draw(64, 0, NOMINAL)
    train = pop.draw(bm.N_TRAIN, 1, NOMINAL)
    assert not set(test) & set(train)
    assert NOMINAL not in set(test) | set(train)
    # the benchmark's defaults use these two seeds
    opts = get("benchmark").parse_options({})
    assert (opts["population_seed"], opts["train_seed"]) == (0, 1) and opts["robots"] == 64 and opts["seeds"] == 3
    quick = get("benchmark").parse_options({}, quick=True)
    assert (quick["robots"], quick["seeds"], quick["tune_evals"], quick["oracle_evals"], quick["train_t_end"]) == (
        4,
        1,
        6,
        6,
        10.0,
    )  # --quick: the small protocol reproduce --quick runs


def test_tuning_on_the_nominal_robot_runs_only_nominal_cases():
    seen = []

    def evaluate(gains, robot, scenario):
        seen.append((robot, scenario))
        return float(np.sum(np.log(gains)))

    res = bm.tune_pid([NOMINAL], evaluate, max_evals=5)
    assert res.evaluations <= 5
    assert {r for r, _ in seen} == {NOMINAL}
    assert {s for _, s in seen} == set(bm.TRAIN_SCENARIOS) == {"translate", "track-staircase"}


def test_mu_step_as_a_schedule_is_bit_for_bit_the_loops_own_change():
    settings = bm.settings_for(bm.nominal_map(NOMINAL), NOMINAL)
    design = default_design()
    t_end = 1.0
    s = bm.run_condition(-2, NOMINAL, bm.fixed_pair(HAND_T), design, settings, t_end)
    x_d = bm._reference(t_end, settings.ts)
    res = run_closed_loop(
        NOMINAL,
        x_d,
        np.zeros_like(x_d),
        *bm.fixed_pair(HAND_T),
        *exp_ids(design),
        settings,
        t_end=t_end,
        params_after=dataclasses.replace(NOMINAL, mu=0.25),
        t_change=0.5,
    )
    assert s.iae == loop_metrics(res)["translation"]["iae"]
    assert not s.diverged and s.max_error < bm.DIVERGENCE_ERROR


def exp_ids(design):
    from stickslip.control.design import make_identifiers

    return make_identifiers(design)


def test_change_schedules():
    n = 2000
    drift = bm.schedule(-3, NOMINAL, n)
    ks = [k for k, _ in drift]
    mus = [p.mu for _, p in drift]
    assert ks[0] == 0 and ks[1] == n // 4 and ks[-1] < 3 * n // 4 and ks == sorted(ks)
    assert mus[0] == NOMINAL.mu and mus[-1] == pytest.approx(bm.MU_AFTER) and np.all(np.diff(mus) < 0)
    step = bm.schedule(-2, NOMINAL, n)
    assert [k for k, _ in step] == [0, n // 2] and step[1][1].mu == bm.MU_AFTER
    pay = bm.schedule(-4, NOMINAL, n)
    assert pay[1][1].M == pytest.approx(1.3 * NOMINAL.M) and pay[1][1].mu == NOMINAL.mu
    assert bm.schedule(3, NOMINAL, n) == [(0, NOMINAL)]
    assert bm.condition_name(3) == "robot-3" and bm.condition_name(-3) == "mu-drift"


def test_paper_design_is_the_papers_learning_rate_without_a_sign():
    p, d = paper_design(), default_design()
    for cfg in (p.neural_t, p.neural_r):
        assert cfg.eta == 0.01 and cfg.jacobian_sign == 0
    assert d.neural_t.jacobian_sign == 1 and d.neural_t.eta == 1.0
    # everything else (where the paper is silent) is the default design's
    assert dataclasses.replace(p.neural_t, eta=d.neural_t.eta, jacobian_sign=1) == d.neural_t
    assert p.ident_t == d.ident_t and p.ts == d.ts
    assert {"neural", "paper"} <= set(DESIGNS)
    assert design_named("paper", seed=3).neural_t.seed == 3
    with pytest.raises(ParameterError, match=r"option design = 'foo'; allowed: neural, paper, "):
        design_named("foo")


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (
            ["benchmark", "--opt", "mu_low=0.5", "--opt", "mu_high=0.2"],
            "option mu_low = 0.5, mu_high = 0.2: an empty or inverted population range; allowed: mu_low < mu_high",
        ),
        (["benchmark", "--opt", "tau_m_low=0.02", "--opt", "tau_m_high=0.02"], "an empty or inverted population"),
        (
            ["benchmark", "--opt", "mismatch_high=0.7"],
            "option mismatch_high = 0.7 is out of range; allowed: a finite number >= -0.5 and <= 0.5",
        ),
        (["benchmark", "--opt", "mismatch_high=0.5"], "outside the population's limits; allowed: mismatch_low <"),
        (["benchmark", "--opt", "train_seed=0"], "option train_seed = 0 equals population_seed"),
        (["benchmark", "--opt", "oracle_robots=100"], "option oracle_robots = 100; allowed: -1 (all) or 0"),
        (["translate", "--opt", "design=foo"], "option design = 'foo'; allowed: neural, paper"),
        (["benchmark-case", "--opt", "variant=pid"], "option variant = 'pid'; allowed: neural, paper, "),
        (["benchmark-case", "--opt", "condition=70"], "option condition = 70; allowed: 0 … 63 (robots)"),
    ],
)
def test_bad_input_exits_2_with_one_line(tmp_path, capsys, argv, message):
    assert main(["run", *argv, "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err
    assert message in err and "Traceback" not in err and err.count("\n") == 1
    assert not (tmp_path / "o").exists() or not list((tmp_path / "o").iterdir())


def test_benchmark_case_samples_at_whole_revolutions_when_asked():
    from stickslip.experiments.benchmark import _period, measure_case
    from stickslip.runs.experiment import get

    exp = get("benchmark-case")
    fast = exp.parse_options({"condition": "-1", "t_end": "2"})
    slow = exp.parse_options({"condition": "-1", "t_end": "2", "cycles": "2"})
    assert _period(fast) == 1e-2 and _period(slow) == pytest.approx(0.0812, abs=1e-5)
    a, b = measure_case(NOMINAL, fast), measure_case(NOMINAL, slow)
    assert np.isfinite(a["iae"]) and np.isfinite(b["iae"]) and a["iae"] != b["iae"]


def test_the_tuning_file_is_reused_only_for_the_same_tuning(tmp_path):
    """--resume reuses the baselines' tuning (tuning.json) only when it was made with the same options and
    robot; another value of any of them, or a damaged file, means tune again (None)."""
    from stickslip.control.tuning import TuningResult
    from stickslip.experiments import benchmark as bench

    exp = get("benchmark")
    o = {name: opt.default for name, opt in exp.options.items()}
    nominal = TuningResult((1.0, 2.0, 3.0), 0.5, HAND_T, 0.7, 9)
    robust = TuningResult((4.0, 5.0, 6.0), 0.6, HAND_T, 0.8, 9)
    path = tmp_path / bench.TUNING_FILE
    bench._write_tuning(path, o, RobotParams(), nominal, robust)
    assert bench._read_tuning(path, o, RobotParams()) == (nominal, robust)
    assert bench._read_tuning(path, {**o, "tune_evals": 7}, RobotParams()) is None
    assert bench._read_tuning(path, {**o, "cycles": 2}, RobotParams()) is None  # another controller period
    assert bench._read_tuning(path, {**o, "mu_low": 0.2}, RobotParams()) is None  # other training robots
    assert bench._read_tuning(path, o, RobotParams(mu=0.3)) is None
    path.write_text('{"options": ')
    assert bench._read_tuning(path, o, RobotParams()) is None
    assert bench._read_tuning(tmp_path / "missing.json", o, RobotParams()) is None
