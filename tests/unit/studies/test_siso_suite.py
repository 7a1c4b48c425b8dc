"""The SISO suite (issue 9, item 6): plants, the suite's runs and files, its bad input."""

import json
import math

import numpy as np
import pytest

from stickslip.cli.main import main
from stickslip.common.validation import ParameterError
from stickslip.studies.siso_learning import CONTROLLERS, siso_suite, suite_table
from stickslip.studies.siso_plants import GainStep, Narendra, TimeVarying, make_plant


def test_narendra_one_step_by_hand():
    p = Narendra(y0=0.5)
    assert p.jacobian(0.5) == pytest.approx(0.75)  # 3 u²
    assert p(0.5) == pytest.approx(0.5 / 1.25 + 0.125)


def test_time_varying_one_step_by_hand():
    p = TimeVarying(y0=1.0)
    assert p.a(0) == pytest.approx(0.24) and p.jacobian(7.0) == 1.0
    assert p(0.3) == pytest.approx(0.24 * 1.0 / 2.0 + 0.3)
    a1 = 1.2 * (1 - 0.8 * math.exp(-0.1))
    assert p(0.0) == pytest.approx(a1 * 0.42 / (1 + 0.42**2))
    assert TimeVarying.a(10_000) == pytest.approx(1.2)


def test_gain_step_triples_its_gain_at_k_step():
    p = GainStep(k_step=2)
    assert p.jacobian(1.0) == 0.2 and p(1.0) == pytest.approx(0.2)
    assert p(1.0) == pytest.approx(0.8 * 0.2 + 0.2)
    assert p.jacobian(1.0) == pytest.approx(0.6)  # k = 2: 3 × 0.2, same sign
    assert p(1.0) == pytest.approx(0.8 * 0.36 + 0.6)
    assert make_plant("gain-step", 3000).k_step == 1500


def test_unknown_plant_is_refused():
    with pytest.raises(ParameterError, match="plant = 'foo'; allowed: narendra, time-varying, gain-step"):
        make_plant("foo", 100)
    with pytest.raises(ParameterError, match="seeds = 0 is out of range"):
        siso_suite(seeds=0)


@pytest.fixture(scope="module")
def quick_suite():
    return siso_suite(n=600, seeds=2, tune_evals=15)


def test_frozen_gains_stay_at_the_networks_initial_gains(quick_suite):
    ds = quick_suite
    for gi, gain in enumerate(("kp", "ki", "kd")):
        frozen = ds[gain].sel(controller="frozen").values  # (plant, seed, k)
        start = ds.start_gains.values[:, :, gi]
        assert np.all(frozen == start[:, :, None]), gain
        # the learning network starts from the same gains, then moves
        learning = ds[gain].sel(controller="learning").values
        assert np.allclose(learning[:, :, 0], start)
        assert np.all(np.ptp(learning, axis=-1) > 0)


def test_offline_tuned_pid_beats_the_frozen_network(quick_suite):
    # measured: on every plant the oracle PID's late RMSE is several times below the frozen network's
    late = quick_suite.rmse_late
    for p in quick_suite.plant.values:
        tuned = float(late.sel(plant=p, controller="tuned").mean())
        frozen = float(late.sel(plant=p, controller="frozen").mean())
        assert tuned < 0.5 * frozen, p


def test_table_reports_each_target(quick_suite):
    table = suite_table(quick_suite)
    assert set(table["plants"]) == {"narendra", "time-varying", "gain-step"}
    for row in table["plants"].values():
        assert set(CONTROLLERS) <= set(row)
        fro, lrn, tun = (row[c]["rmse_late"] for c in CONTROLLERS)
        assert row["late_reduction_vs_frozen"] == pytest.approx(1 - lrn / fro)
        assert row["target_reduction_met"] == (1 - lrn / fro >= 0.3)
        assert row["late_ratio_to_tuned"] == pytest.approx(lrn / tun)
        assert row["target_within_tuned_met"] == (lrn / tun <= 1.1)
    json.dumps(table, allow_nan=False)


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["--opt", "seeds=0"], "option seeds = 0 is out of range; allowed: an integer >= 1 and <= 100"),
        (["--opt", "samples=10"], "option samples = 10 is out of range; allowed: an integer >= 300"),
        (["--opt", "eta=-1"], "option eta = -1.0 is out of range; allowed: a finite number >= 0 and <= 10"),
        (["--opt", "plant=foo"], "option plant = 'foo'; allowed: all, narendra, time-varying, gain-step"),
        (["--opt", "gain_scale=0"], "option gain_scale = 0.0 is out of range"),
        (["--opt", "jacobian_sign=2"], "option jacobian_sign = 2 is out of range"),
        (["--set", "mu=0.2"], "--set mu=0.2: experiment siso-suite runs SISO benchmark plants, not the robot"),
    ],
)
def test_bad_input_exits_2_with_one_line(tmp_path, capsys, argv, message):
    assert main(["run", "siso-suite", "--out", str(tmp_path), *argv]) == 2
    err = capsys.readouterr().err
    assert message in err and "Traceback" not in err and len(err.strip().splitlines()) == 1
