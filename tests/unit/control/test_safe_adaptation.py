"""Safe adaptation (issue 9, item 4): each option of the neural PID does what it says, and the ablation runs."""

import dataclasses
import itertools

import numpy as np
import pytest

from stickslip import ParameterError
from stickslip.control.controller import NeuralPID, NeuralPIDConfig
from stickslip.control.design import DESIGNS, SAFE_T, design_named, safe_design
from stickslip.robot.params import RobotParams
from stickslip.studies.ablation import ablation, ablation_table

BASE = NeuralPIDConfig(kp_max=4.0, ki_max=2.0, kd_max=1.0, ts=0.1, u_limit=1e9, eta=5.0, seed=3)


def _drive(cfg: NeuralPIDConfig, errors, jac: float = 1.0) -> tuple[NeuralPID, list[np.ndarray]]:
    """Run the PID on a sequence of errors, learning from the next one; the gains after every sample."""
    pid = NeuralPID(cfg)
    gains = [np.array(pid.gains)]
    for e, e_next in itertools.pairwise(errors):
        pid.control(e)
        pid.learn(e_next, jac)
        gains.append(np.array(pid.gains))
    return pid, gains


ERRORS = [3.0, -2.0, 4.0, -5.0, 6.0, 1.0, -3.0, 2.5] * 3


def test_gain_rate_limits_every_one_sample_change():
    k_max = np.array([BASE.kp_max, BASE.ki_max, BASE.kd_max])
    _, free = _drive(BASE, ERRORS)
    jumps_free = np.max(np.abs(np.diff(free, axis=0)) / k_max)
    assert jumps_free > 0.2  # without the limit this learning rate swings the gains
    _, limited = _drive(dataclasses.replace(BASE, gain_rate=0.05), ERRORS)
    jumps = np.abs(np.diff(limited, axis=0)) / k_max
    assert jumps.max() <= 0.05 * (1 + 1e-12)
    assert jumps.max() > 0.04  # the limit is reached, not merely respected


def test_dead_band_stops_learning_inside_and_not_outside():
    cfg = dataclasses.replace(BASE, dead_band=0.5)
    pid = NeuralPID(cfg)
    w = pid.state.W2.copy()
    pid.control(1.0)
    pid.learn(0.49, 1.0)
    assert np.array_equal(pid.state.W2, w)
    pid.control(1.0)
    pid.learn(0.51, 1.0)
    assert not np.array_equal(pid.state.W2, w)


def test_leakage_pulls_the_weights_back_to_their_start():
    cfg = dataclasses.replace(BASE, eta=0.1, leakage=2.0)
    pid = NeuralPID(cfg)
    w0 = pid.state.W2.copy()
    pid.state.W2 += 0.3  # displaced weights; the next step has no error gradient (J = 0)
    pid.control(1.0)
    pid.learn(1.0, 0.0)
    # W ← W − η σ (W − W0): the displacement shrinks by the factor 1 − η σ = 0.8
    assert np.allclose(pid.state.W2 - w0, 0.3 * 0.8, rtol=1e-12)
    plain = NeuralPID(BASE)
    plain.state.W2 += 0.3
    before = plain.state.W2.copy()
    plain.control(1.0)
    plain.learn(1.0, 0.0)
    assert np.array_equal(plain.state.W2, before)  # without leakage a zero gradient changes nothing


def test_normalised_gradient_bounds_the_step_for_large_errors():
    def step_size(cfg: NeuralPIDConfig, scale: float) -> float:
        pid = NeuralPID(cfg)
        w = pid.state.W2.copy()
        pid.control(scale)
        pid.learn(scale, 1.0)
        return float(np.abs(pid.state.W2 - w).max())

    cfg = dataclasses.replace(BASE, eta=0.01)
    norm = dataclasses.replace(cfg, normalised=True)
    # plain gradient: the step grows with the error (e_next · e terms: quadratically)
    assert step_size(cfg, 100.0) / step_size(cfg, 10.0) > 50
    # normalised: it stays bounded, and is never larger than the plain step
    assert step_size(norm, 100.0) / step_size(norm, 10.0) < 20
    for s in (0.1, 10.0, 100.0):
        assert step_size(norm, s) <= step_size(cfg, s)


def test_gain_bounds_hold_and_bad_bounds_are_refused():
    cfg = dataclasses.replace(BASE, kp_min=1.5, ki_min=0.5)
    _, gains = _drive(cfg, ERRORS)
    g = np.array(gains)
    assert g[:, 0].min() >= 1.5 and g[:, 1].min() >= 0.5 and g[:, 0].max() <= 4.0  # tanh reaches ±1 in floats
    with pytest.raises(ParameterError, match=r"kp_min = 4\.0.*<"):
        dataclasses.replace(BASE, kp_min=4.0)
    with pytest.raises(ParameterError, match="gain_rate"):
        dataclasses.replace(BASE, gain_rate=1.5)
    with pytest.raises(ParameterError, match="normalised"):
        dataclasses.replace(BASE, normalised=1)


def test_safe_design_is_a_named_design_and_its_parts_are_checked():
    assert "safe" in DESIGNS
    d = design_named("safe", seed=0)
    for key, value in SAFE_T.items():
        assert getattr(d.neural_t, key) == value
    only = safe_design(only=("gain_rate",))
    assert only.neural_t.gain_rate == SAFE_T["gain_rate"] and only.neural_t.leakage == 0.0
    with pytest.raises(ParameterError, match="allowed: normalised"):
        safe_design(only=("sigma",))
    with pytest.raises(ParameterError, match="allowed: neural, paper, safe"):
        design_named("robust")


def test_ablation_on_the_robot_measures_what_the_rate_limit_buys():
    ds = ablation(RobotParams(), variants=("none", "gain_rate"), conditions=("robust-friction",), seeds=1)
    table = ablation_table(ds)["robust-friction"]
    assert table["none"]["gain_jump_max"] > 0.05  # the default design's gains jump (issue 9)
    assert table["gain_rate"]["gain_jump_max"] <= 0.05 * (1 + 1e-9)
    assert table["none"]["divergences"] == 0 and np.isfinite(table["gain_rate"]["iae_mean"])
    with pytest.raises(ParameterError, match="safe-adaptation variant 'sigma'"):
        ablation(RobotParams(), variants=("sigma",))
