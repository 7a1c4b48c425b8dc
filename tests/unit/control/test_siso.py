"""run_siso: the controller and identifier are plant-agnostic (any callable SISO plant)."""

import math

import numpy as np
import pytest

from stickslip import ParameterError
from stickslip.control.controller import FixedPID, FixedPIDConfig, NeuralPID, NeuralPIDConfig
from stickslip.control.identifier import NeuralIdentifier, NeuralIdentifierConfig
from stickslip.control.siso import LoopDivergedError, run_siso


class Narendra:
    """y(k+1) = y(k) / (1 + y(k)²) + u(k)³ (Narendra & Parthasarathy, 1990)."""

    def __init__(self):
        self.y = 0.0

    def __call__(self, u):
        self.y = self.y / (1 + self.y**2) + u**3
        return self.y


REF = 0.5 * np.sin(2 * np.pi * np.arange(3000) / 200)
CFG = NeuralPIDConfig(
    kp_max=0.8, ki_max=60.0, kd_max=0.001, ts=0.01, u_limit=1.0, eta=0.01,
    e_scale=0.1, i_scale=0.01, d_scale=10.0, y_scale=0.1, seed=0,
)  # fmt: skip
ID_CFG = NeuralIdentifierConfig(n_u=1, n_y=1, hidden=10, eta=0.1, seed=100)


def rms(a):
    return float(np.sqrt(np.mean(np.square(a))))


def test_neural_pid_tracks_the_narendra_plant():
    res = run_siso(Narendra(), REF, NeuralPID(CFG), NeuralIdentifier(ID_CFG))
    assert res.n == REF.size
    assert rms(res.e[-1000:]) < 0.25 * rms(REF)  # no control would leave rms(REF)
    for name in ("y", "u", "e", "kp", "ki", "kd", "jacobian", "y_hat"):
        assert np.all(np.isfinite(getattr(res, name))), name
    assert np.all(np.abs(res.u) <= 1.0)
    assert np.ptp(res.kp) > 0  # the gains are tuned online
    # the identifier's one-step prediction ends close to the plant
    assert rms(res.y[-500:] - res.y_hat[-500:]) < 0.1


def test_identifier_jacobian_has_the_plants_sign():
    res = run_siso(Narendra(), REF, NeuralPID(CFG), NeuralIdentifier(ID_CFG))
    # true dy/du = 3 u² >= 0
    assert np.mean(res.jacobian[-1000:] > 0) > 0.95


def test_same_seed_same_run_bit_for_bit():
    a = run_siso(Narendra(), REF[:500], NeuralPID(CFG), NeuralIdentifier(ID_CFG))
    b = run_siso(Narendra(), REF[:500], NeuralPID(CFG), NeuralIdentifier(ID_CFG))
    assert np.array_equal(a.y, b.y) and np.array_equal(a.kp, b.kp)


def test_fixed_pid_needs_no_identifier_and_u_limits_apply():
    res = run_siso(Narendra(), REF[:300], FixedPID(FixedPIDConfig(0.4, 30.0, 0.0, ts=0.01)), u_limits=(-0.5, 0.6))
    assert res.u.min() >= -0.5 and res.u.max() <= 0.6
    assert np.all(np.isnan(res.y_hat))


def test_neural_pid_without_identifier_is_rejected():
    with pytest.raises(ParameterError, match="needs an identifier"):
        run_siso(Narendra(), REF, NeuralPID(CFG))


def test_nan_from_the_plant_stops_the_run_and_keeps_the_log():
    calls = {"n": 0}

    def plant(u):
        calls["n"] += 1
        return math.nan if calls["n"] == 40 else 0.1 * u

    with pytest.raises(LoopDivergedError, match=r"non-finite y from the plant at sample 40") as err:
        run_siso(plant, REF, NeuralPID(CFG), NeuralIdentifier(ID_CFG))
    assert err.value.block == "plant" and err.value.signal == "y"
    assert err.value.partial.n == 40 and np.all(np.isfinite(err.value.partial.y))
