"""The small multilayer perceptron shared by the self-tuning PID and the identifier (paper eqs 6–9).

One hidden layer with the bipolar sigmoid f(x) = (1 − e^−x)/(1 + e^−x) = tanh(x/2), f′ = (1 − f²)/2; the
output layer is bipolar (controller, eq 9) or linear (identifier). Each layer has a bias: the last row of W1
multiplies a constant input 1, the last row of W2 a constant hidden unit 1 (a choice; the paper is silent).

    net1 = W1ᵀ [x; 1]  (eq 6),  o1 = f(net1)  (eq 7),  net2 = W2ᵀ [o1; 1]  (eq 8),  o2 = f(net2) or net2  (eq 9)

Back-propagation is written by hand and compiled; :func:`gradients` gives ∂E/∂W1, ∂E/∂W2 for a given ∂E/∂o2
(checked against finite differences in the tests) and :func:`input_gradient` gives ∂o2_j/∂x_i, the
identifier's Jacobian. The kernels take preallocated buffers and allocate nothing.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit
from numpy.typing import NDArray

__all__ = ["bipolar", "forward", "gradients", "init_weights", "input_gradient", "sgd"]


@njit(cache=True)
def bipolar(x: float) -> float:
    """Bipolar sigmoid (1 − e^−x)/(1 + e^−x), computed as tanh(x/2) (no overflow for large |x|)."""
    return math.tanh(0.5 * x)


@njit(cache=True)
def forward(W1, W2, x, o1, o2, linear_output):  # type: ignore[no-untyped-def]
    """Forward pass. ``x`` (n_in), W1 (n_in+1, H), W2 (H+1, n_out); writes hidden ``o1`` (H) and ``o2``."""
    n_in = x.shape[0]
    n_hidden = W1.shape[1]
    for h in range(n_hidden):
        net = W1[n_in, h]
        for i in range(n_in):
            net += W1[i, h] * x[i]
        o1[h] = bipolar(net)
    for j in range(W2.shape[1]):
        net = W2[n_hidden, j]
        for h in range(n_hidden):
            net += W2[h, j] * o1[h]
        o2[j] = net if linear_output else bipolar(net)


@njit(cache=True)
def gradients(W1, W2, x, o1, o2, linear_output, dE_do2, delta2, dW1, dW2):  # type: ignore[no-untyped-def]
    """∂E/∂W1 → ``dW1`` and ∂E/∂W2 → ``dW2`` for the forward pass (x, o1, o2) and ∂E/∂o2 = ``dE_do2``.

    ``delta2`` (n_out) is scratch: it receives ∂E/∂net2 (the paper's δ², eq 13 with f′ kept).
    """
    n_in = x.shape[0]
    n_hidden = W1.shape[1]
    n_out = W2.shape[1]
    for j in range(n_out):
        delta2[j] = dE_do2[j] if linear_output else dE_do2[j] * 0.5 * (1.0 - o2[j] * o2[j])
        for h in range(n_hidden):
            dW2[h, j] = delta2[j] * o1[h]
        dW2[n_hidden, j] = delta2[j]
    for h in range(n_hidden):
        back = 0.0
        for j in range(n_out):
            back += W2[h, j] * delta2[j]
        delta1 = back * 0.5 * (1.0 - o1[h] * o1[h])  # δ¹ of eq 15, with f′ kept
        for i in range(n_in):
            dW1[i, h] = delta1 * x[i]
        dW1[n_in, h] = delta1


@njit(cache=True)
def sgd(W, dW, eta):  # type: ignore[no-untyped-def]
    """Gradient-descent step W ← W − η ∂E/∂W, in place (eqs 11, 14)."""
    for a in range(W.shape[0]):
        for b in range(W.shape[1]):
            W[a, b] -= eta * dW[a, b]


@njit(cache=True)
def input_gradient(W1, W2, o1, o2, linear_output, j, i):  # type: ignore[no-untyped-def]
    """∂o2_j/∂x_i at the last forward pass (hidden ``o1``, output ``o2``)."""
    n_hidden = W1.shape[1]
    acc = 0.0
    for h in range(n_hidden):
        acc += W2[h, j] * 0.5 * (1.0 - o1[h] * o1[h]) * W1[i, h]
    return acc if linear_output else acc * 0.5 * (1.0 - o2[j] * o2[j])


def init_weights(
    rng: np.random.Generator, n_in: int, n_hidden: int, n_out: int, scale: float
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Weights (W1, W2) drawn uniformly from [−scale, scale], biases included."""
    W1 = rng.uniform(-scale, scale, size=(n_in + 1, n_hidden))
    W2 = rng.uniform(-scale, scale, size=(n_hidden + 1, n_out))
    return W1, W2
