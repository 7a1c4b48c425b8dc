"""The neural identifier: online learning, its Jacobian (eq 16), estimator-style errors, state handling."""

import numpy as np
import pytest

from stickslip import ParameterError
from stickslip.control.identifier import NeuralIdentifier, NeuralIdentifierConfig, NotFittedError


def train(ident, plant_step, n, rng, y0=0.0):
    y = y0
    for _ in range(n):
        u = rng.uniform(-1, 1)
        ident.observe(y)
        ident.predict(u)
        y = plant_step(y, u)
    return y


def test_learns_a_linear_plant_and_its_jacobian():
    ident = NeuralIdentifier(NeuralIdentifierConfig(n_u=1, n_y=1, hidden=6, eta=0.05, seed=1))
    rng = np.random.default_rng(0)
    y = train(ident, lambda y, u: 0.5 * y + 0.3 * u, 20_000, rng)
    ident.observe(y)
    ident.predict(0.2)
    assert ident.jacobian_ == pytest.approx(0.3, rel=0.05)
    assert ident.prediction_ == pytest.approx(0.5 * y + 0.3 * 0.2, abs=0.01)


def test_residual_mode_predicts_increments_of_an_integrator():
    cfg = NeuralIdentifierConfig(n_u=1, n_y=1, hidden=4, eta=0.05, residual=True, dy_scale=0.1, seed=2)
    ident = NeuralIdentifier(cfg)
    rng = np.random.default_rng(1)
    y = train(ident, lambda y, u: y + 0.1 * u, 10_000, rng)
    ident.observe(y)
    assert ident.predict(0.5) == pytest.approx(y + 0.05, abs=0.005)
    assert ident.jacobian_ == pytest.approx(0.1, rel=0.1)


def test_free_run_follows_the_plant_and_leaves_state_untouched():
    ident = NeuralIdentifier(NeuralIdentifierConfig(n_u=1, n_y=1, hidden=6, eta=0.05, seed=1))
    rng = np.random.default_rng(0)
    train(ident, lambda y, u: 0.5 * y + 0.3 * u, 20_000, rng)
    saved = ident.get_state()
    u = rng.uniform(-1, 1, size=50)
    y_true = np.zeros(51)
    for k in range(50):
        y_true[k + 1] = 0.5 * y_true[k] + 0.3 * u[k]
    y_model = ident.free_run(u, 0.0)
    assert np.sqrt(np.mean((y_model - y_true[1:]) ** 2)) < 0.03
    assert all(np.array_equal(a, b) for a, b in zip(ident.state.arrays(), saved.arrays(), strict=True))


def test_prediction_before_any_sample_is_a_clear_error():
    ident = NeuralIdentifier()
    with pytest.raises(NotFittedError, match="before observe"):
        ident.predict(0.1)
    with pytest.raises(NotFittedError, match="no prediction yet"):
        _ = ident.jacobian_


def test_same_seed_same_weights_reset_restores():
    a, b = NeuralIdentifier(NeuralIdentifierConfig(seed=5)), NeuralIdentifier(NeuralIdentifierConfig(seed=5))
    assert np.array_equal(a.state.W1, b.state.W1)
    rng = np.random.default_rng(0)
    train(a, lambda y, u: y * 0.9 + u, 100, rng)
    assert not np.array_equal(a.state.W1, b.state.W1)
    a.reset()
    assert np.array_equal(a.state.W1, b.state.W1)


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"n_u": 0}, "NeuralIdentifierConfig.n_u = 0"),
        ({"eta": -0.1}, "NeuralIdentifierConfig.eta = -0.1"),
        ({"dy_scale": 0.0}, "NeuralIdentifierConfig.dy_scale = 0.0"),
        ({"residual": 1}, "NeuralIdentifierConfig.residual = 1"),
    ],
)
def test_config_validation(kwargs, match):
    with pytest.raises(ParameterError, match=match):
        NeuralIdentifierConfig(**kwargs)
