"""The MLP of eqs 6–9: hand-written back-propagation against finite differences."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from stickslip.control import nn


def loss(W1, W2, x, target, linear):
    o1 = np.zeros(W1.shape[1])
    o2 = np.zeros(W2.shape[1])
    nn.forward(W1, W2, x, o1, o2, linear)
    return 0.5 * np.sum((o2 - target) ** 2), o1, o2


@pytest.mark.parametrize("linear", [False, True])
@given(seed=st.integers(0, 10_000))
@settings(max_examples=25, deadline=None)
def test_gradients_match_finite_differences(linear, seed):
    rng = np.random.default_rng(seed)
    W1, W2 = nn.init_weights(rng, 3, 5, 2, 1.0)
    x = rng.normal(size=3)
    target = rng.normal(size=2)
    _, o1, o2 = loss(W1, W2, x, target, linear)
    dW1 = np.zeros_like(W1)
    dW2 = np.zeros_like(W2)
    nn.gradients(W1, W2, x, o1, o2, linear, o2 - target, np.zeros(2), dW1, dW2)
    h = 1e-6
    for W, dW in ((W1, dW1), (W2, dW2)):
        numeric = np.zeros_like(W)
        for idx in np.ndindex(W.shape):
            old = W[idx]
            W[idx] = old + h
            Ep = loss(W1, W2, x, target, linear)[0]
            W[idx] = old - h
            Em = loss(W1, W2, x, target, linear)[0]
            W[idx] = old
            numeric[idx] = (Ep - Em) / (2 * h)
        assert np.allclose(dW, numeric, rtol=1e-5, atol=1e-9)


@pytest.mark.parametrize("linear", [False, True])
def test_input_gradient_matches_finite_differences(linear):
    rng = np.random.default_rng(3)
    W1, W2 = nn.init_weights(rng, 4, 7, 1, 1.0)
    x = rng.normal(size=4)
    o1 = np.zeros(7)
    o2 = np.zeros(1)
    nn.forward(W1, W2, x, o1, o2, linear)
    for i in range(4):
        analytic = nn.input_gradient(W1, W2, o1, o2, linear, 0, i)
        xp, xm = x.copy(), x.copy()
        xp[i] += 1e-6
        xm[i] -= 1e-6
        yp = loss(W1, W2, xp, np.zeros(1), linear)[2][0]
        ym = loss(W1, W2, xm, np.zeros(1), linear)[2][0]
        assert analytic == pytest.approx((yp - ym) / 2e-6, rel=1e-5, abs=1e-10)


def test_bipolar_sigmoid_is_the_papers_function():
    for v in (-30.0, -2.0, 0.0, 0.5, 3.0):
        assert nn.bipolar(v) == pytest.approx((1 - np.exp(-v)) / (1 + np.exp(-v)), rel=1e-12, abs=1e-15)
    assert nn.bipolar(1e4) == 1.0  # no overflow


def test_sgd_descends():
    rng = np.random.default_rng(0)
    W1, W2 = nn.init_weights(rng, 2, 4, 1, 0.5)
    x = np.array([0.3, -0.7])
    target = np.array([0.4])
    E0, o1, o2 = loss(W1, W2, x, target, True)
    dW1, dW2 = np.zeros_like(W1), np.zeros_like(W2)
    for _ in range(200):
        _, o1, o2 = loss(W1, W2, x, target, True)
        nn.gradients(W1, W2, x, o1, o2, True, o2 - target, np.zeros(1), dW1, dW2)
        nn.sgd(W1, dW1, 0.1)
        nn.sgd(W2, dW2, 0.1)
    assert loss(W1, W2, x, target, True)[0] < 1e-4 * E0
