"""MFAC and RLS gain estimators (issue 9, item 3) on known plants, their refusals, and their closed loops."""

from __future__ import annotations

import numpy as np
import pytest

from stickslip.common.validation import ParameterError
from stickslip.control.estimators import GainEstimatorConfig
from stickslip.control.identifier import NeuralIdentifier, NeuralIdentifierConfig


def _ident(estimator: str, residual: bool, **gain: float) -> NeuralIdentifier:
    return NeuralIdentifier(
        NeuralIdentifierConfig(
            estimator=estimator,
            residual=residual,
            u_scale=1.0,
            y_scale=1.0,
            dy_scale=1.0,
            gain=GainEstimatorConfig(**gain),
        )
    )


def _drive(ident: NeuralIdentifier, plant, n: int, seed: int = 0) -> list[float]:  # type: ignore[no-untyped-def]
    rng = np.random.default_rng(seed)
    y = 0.0
    jac = []
    for _ in range(n):
        ident.observe(y)
        u = float(rng.uniform(-1.0, 1.0))
        ident.predict(u)
        jac.append(ident.jacobian_)
        y = plant(u)
    return jac


def _integrator(g: float):  # type: ignore[no-untyped-def]
    state = {"y": 0.0}

    def plant(u: float) -> float:
        state["y"] += g * u
        return state["y"]

    return plant


def _first_order(a: float, g: float):  # type: ignore[no-untyped-def]
    state = {"y": 0.0}

    def plant(u: float) -> float:
        state["y"] = a * state["y"] + g * u
        return state["y"]

    return plant


@pytest.mark.parametrize("estimator", ["mfac", "rls"])
def test_integrating_plant_gain_converges(estimator: str) -> None:
    # Δy(k+1) = 0.3 u(k): the gain of u on the increment is 0.3; start from a guess of 1.
    jac = _drive(_ident(estimator, True, phi0=1.0), _integrator(0.3), 400)
    assert abs(jac[0] - 1.0) < 1e-12
    assert abs(np.mean(jac[-50:]) - 0.3) < 0.01


def test_mfac_level_plant() -> None:
    # y(k+1) = a y(k) + g u(k): CFDL's φ = Δy(k+1)/Δu(k) is not constant; with white input its least-squares
    # value is E[Δy(k+1) Δu(k)] / E[Δu(k)²] = g (2 − a) / 2 (Δy(k) is correlated with Δu(k) through u(k−1)).
    a, g = 0.5, 2.0
    jac = _drive(_ident("mfac", False, phi0=0.5, eta=0.3), _first_order(a, g), 2000)
    assert abs(np.mean(jac[-500:]) - g * (2 - a) / 2) < 0.1


def test_rls_level_plant_exact() -> None:
    ident = _ident("rls", False, phi0=0.5, forgetting=1.0, p0=100.0, p_max=1e4)
    jac = _drive(ident, _first_order(0.5, 2.0), 300)
    assert abs(jac[-1] - 2.0) < 1e-3
    assert abs(ident.state.mem[12] - 0.5) < 1e-3  # θ_y


def test_mfac_reset_rule_fires_on_sign_and_keeps_sign() -> None:
    # The plant's gain is negative but the known sign (of phi0) is positive: every update that crosses zero
    # is reset to phi0, so the estimate never takes the wrong sign, and the resets are counted.
    ident = _ident("mfac", True, phi0=0.2, eta=1.0)
    jac = _drive(ident, _integrator(-0.5), 200)
    assert min(jac) > 0.0
    assert ident.resets_ > 50


def test_mfac_reset_on_small_du() -> None:
    ident = _ident("mfac", True, phi0=1.0, eps_du=1e-3)
    plant = _integrator(0.3)
    y = 0.0
    for k in range(100):
        ident.observe(y)
        ident.predict(0.5 if k < 50 else 0.5 + 1e-4 * (k % 2))  # then Δu within ε_u
        y = plant(0.5)
    assert ident.jacobian_ == 1.0
    assert ident.resets_ >= 1


def test_rls_projection_keeps_sign_and_floor() -> None:
    ident = _ident("rls", True, phi0=0.2, sign=1, floor=0.05)
    jac = _drive(ident, _integrator(-0.5), 300)
    assert min(jac) >= 0.05 - 1e-12
    assert abs(jac[-1] - 0.05) < 1e-12


def test_rls_covariance_bounded_without_excitation() -> None:
    ident = _ident("rls", True, phi0=0.3, forgetting=0.9, p_max=50.0)
    y = 0.0
    for _ in range(2000):  # constant input: no excitation, forgetting alone would grow P as 0.9^-k
        ident.observe(y)
        ident.predict(1.0)
        y += 0.3
    p = ident.state.mem[13:22].reshape(3, 3)
    assert np.trace(p) <= 50.0 + 1e-9
    assert np.isfinite(ident.jacobian_)


def test_unknown_estimator_refused() -> None:
    with pytest.raises(ParameterError, match=r"estimator = 'kalman'; allowed: neural, mfac, rls"):
        NeuralIdentifierConfig(estimator="kalman")
    with pytest.raises(ParameterError, match="phi0"):
        GainEstimatorConfig(phi0=0.0)
    with pytest.raises(ParameterError, match="forgetting"):
        GainEstimatorConfig(forgetting=1.5)


@pytest.mark.parametrize("estimator", ["mfac", "rls"])
def test_estimators_plug_into_run_siso(estimator: str) -> None:
    from stickslip.control.controller import NeuralPID
    from stickslip.control.siso import run_siso
    from stickslip.studies.siso_learning import ID_CONFIG, PID_CONFIG, reference, with_estimator
    from stickslip.studies.siso_plants import make_plant

    n = 600
    plant = make_plant("gain-step", n)  # ∂y/∂u = 0.2, then 0.6 from the middle on
    res = run_siso(
        plant, reference(n), NeuralPID(PID_CONFIG), NeuralIdentifier(with_estimator(ID_CONFIG, estimator))
    )
    assert np.all(np.isfinite(res.y)) and np.all(res.jacobian > 0.0)  # plugged in; the known sign kept
    # Only that is asserted: in this closed loop (a smooth sine reference, no excitation) neither estimate
    # reaches the true gain (MFAC stays near its start 1, RLS drifts to ~0.05; see the helper's note).


@pytest.mark.parametrize("design", ["mfac", "rls", "map-learning", "rls-map-learning", "safe-map-learning"])
def test_designs_run_in_the_compiled_loop(design: str) -> None:
    from stickslip.control.closed_loop import LoopSettings, run_closed_loop
    from stickslip.control.design import design_named, design_settings, make_controllers, make_identifiers
    from stickslip.robot.params import RobotParams

    d = design_named(design)
    pair = make_controllers(d, "neural")
    settings = design_settings(d, LoopSettings(ts=d.ts), pair)
    res = run_closed_loop(RobotParams(), 5e-3, 0.0, *pair, *make_identifiers(d), settings, t_end=1.0)
    assert np.all(np.isfinite(res.x)) and res.x[-1] > 1e-3  # moving towards the 5 mm reference
    if design.startswith(("mfac", "rls")):
        assert np.all(res.J_t > 0.0)  # the sign is kept (reset rule, projection)
        assert np.all(np.abs(res.J_t) < 1e-3)  # and the estimate stays of the plant's order (2.3e-5 m/V)


def test_unknown_design_and_estimator_refused() -> None:
    from stickslip.control.design import default_design, design_named, with_estimator

    allowed = "neural, paper, safe, mfac, rls, map-learning, rls-map-learning, safe-map-learning, identified"
    with pytest.raises(ParameterError, match=rf"design = 'mfac2'; allowed: {allowed}$"):
        design_named("mfac2")
    with pytest.raises(ParameterError, match=r"estimator = 'ekf'; allowed: neural, mfac, rls"):
        with_estimator(default_design(), "ekf")
