"""The PID law of eq 5, saturation and anti-windup, the neural self-tuning PID and its learning rule."""

import dataclasses

import numpy as np
import pytest

from stickslip import ParameterError
from stickslip.control.controller import FixedPID, FixedPIDConfig, NeuralPID, NeuralPIDConfig


def test_fixed_pid_matches_eq5_term_by_term():
    pid = FixedPID(FixedPIDConfig(kp=2.0, ki=10.0, kd=0.5, ts=0.1, u_limit=100.0))
    errors = [1.0, 0.5, -0.25]
    integral = 0.0
    prev = None
    for e in errors:
        integral += e * 0.1
        deriv = 0.0 if prev is None else (e - prev) / 0.1
        assert pid.control(e) == pytest.approx(2.0 * e + 10.0 * integral + 0.5 * deriv, rel=1e-12)
        prev = e
    assert pid.gains == (2.0, 10.0, 0.5)


def test_saturation_and_conditional_integration():
    pid = FixedPID(FixedPIDConfig(kp=10.0, ki=100.0, kd=0.0, ts=0.01, u_limit=3.0))
    outputs = [pid.control(1.0) for _ in range(50)]
    assert max(outputs) == 3.0
    # While saturated with an error pushing further, the integral stops growing (anti-windup):
    assert pid.state.mem[1] == pytest.approx(0.01)  # one sample integrated, then frozen
    # An error of the other sign integrates again and leaves saturation at once.
    assert pid.control(-0.2) < 3.0


def test_frozen_network_reduces_to_a_pid_with_the_networks_gains():
    cfg = NeuralPIDConfig(kp_max=4.0, ki_max=2.0, kd_max=1.0, ts=0.1, u_limit=1e9, eta=0.0, seed=7)
    npid = NeuralPID(cfg)
    W1, W2 = npid.state.W1.copy(), npid.state.W2.copy()
    integral, prev = 0.0, None
    for e in [0.3, -0.1, 0.8, 0.2]:
        integral += e * 0.1
        deriv = 0.0 if prev is None else (e - prev) / 0.1
        x = np.array([e, integral, deriv])  # scales are 1
        h = np.tanh(0.5 * (x @ W1[:3] + W1[3]))
        o = np.tanh(0.5 * (h @ W2[:-1] + W2[-1]))
        gains = np.array([4.0, 2.0, 1.0]) * (1 + o) / 2
        u = npid.control(e)
        npid.learn(e, jacobian=1.0)  # eta = 0: no change
        assert u == pytest.approx(gains @ [e, integral, deriv], rel=1e-12)
        assert np.allclose(npid.gains, gains, rtol=1e-12)
        prev = e
    assert np.array_equal(npid.state.W1, W1) and np.array_equal(npid.state.W2, W2)


def test_learning_step_is_gradient_descent_on_the_next_squared_error():
    """With a linear plant y(k+1) = y(k) + J u(k), one learning step equals -eta dE/dW (finite differences)."""
    cfg = NeuralPIDConfig(kp_max=3.0, ki_max=1.0, kd_max=0.5, ts=0.1, u_limit=1e9, eta=0.05, seed=2)
    J, y0, r = 0.7, 0.1, 1.0

    def next_error(pid):
        u = pid.control(r - y0)
        return r - (y0 + J * u)

    base = NeuralPID(cfg)
    e_next = next_error(base)
    before = [w.copy() for w in (base.state.W1, base.state.W2)]
    base.learn(e_next, J)
    steps = [base.state.W1 - before[0], base.state.W2 - before[1]]
    h = 1e-6
    for which in (0, 1):
        numeric = np.zeros_like(before[which])
        for idx in np.ndindex(numeric.shape):
            vals = []
            for sign in (1, -1):
                pid = NeuralPID(cfg)
                (pid.state.W1, pid.state.W2)[which][idx] += sign * h
                vals.append(0.5 * next_error(pid) ** 2)  # y_scale = 1
            numeric[idx] = (vals[0] - vals[1]) / (2 * h)
        assert np.allclose(steps[which], -cfg.eta * numeric, rtol=1e-5, atol=1e-12)


def test_no_learning_while_saturated():
    cfg = NeuralPIDConfig(kp_max=100.0, ki_max=1.0, kd_max=1.0, u_limit=1.0, eta=1.0)
    pid = NeuralPID(cfg)
    W1 = pid.state.W1.copy()
    pid.control(1.0)
    pid.learn(1.0, 1.0)
    assert np.array_equal(pid.state.W1, W1)


def test_seeded_state_reset_save_restore():
    cfg = NeuralPIDConfig(kp_max=1.0, ki_max=1.0, kd_max=1.0, eta=0.5, seed=11)
    a, b = NeuralPID(cfg), NeuralPID(cfg)
    assert np.array_equal(a.state.W1, b.state.W1)
    assert not np.array_equal(a.state.W1, NeuralPID(dataclasses.replace(cfg, seed=12)).state.W1)
    for e in (0.5, 0.2, -0.1):
        a.control(e)
        a.learn(e * 0.9, 0.3)
    saved = a.get_state()
    u1 = a.control(0.05)
    a.set_state(saved)
    assert a.control(0.05) == u1
    a.reset()
    assert np.array_equal(a.state.W1, b.state.W1)
    with pytest.raises(ParameterError, match="shape"):
        a.set_state(NeuralPID(dataclasses.replace(cfg, hidden=3)).get_state())


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"kp_max": -1.0}, r"NeuralPIDConfig.kp_max = -1.0 is out of range; allowed: a finite number >= 0"),
        ({"eta": float("nan")}, "NeuralPIDConfig.eta = nan"),
        ({"hidden": 0}, r"NeuralPIDConfig.hidden = 0 is out of range; allowed: an integer >= 1 and <= 256"),
        ({"ts": 0.0}, "NeuralPIDConfig.ts = 0.0"),
        ({"u_limit": -3.0}, "NeuralPIDConfig.u_limit"),
        ({"jacobian_scale": 0.0}, "NeuralPIDConfig.jacobian_scale"),
    ],
)
def test_neural_pid_config_validation(kwargs, match):
    base = {"kp_max": 1.0, "ki_max": 1.0, "kd_max": 1.0}
    with pytest.raises(ParameterError, match=match):
        NeuralPIDConfig(**{**base, **kwargs})


def test_fixed_pid_config_validation():
    with pytest.raises(ParameterError, match=r"FixedPIDConfig.ki = -2.0 is out of range"):
        FixedPIDConfig(1.0, -2.0, 0.0)
