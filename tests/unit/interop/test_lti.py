"""python-control interop (extra ``control``): the local model against an independent finite-difference
linearisation from simulation, its structure, the loop model (the example runs in tests/integration/interop)."""

import math

import numpy as np
import pytest

ct = pytest.importorskip("control")

from stickslip import LoopSettings, Mixer, ParameterError, PhaseAllocator, Primitives, RobotParams, simulate  # noqa: E402
from stickslip.interop.lti import local_model, loop_model, operating_point  # noqa: E402
from stickslip.robot.maps import SPINS, phase_map  # noqa: E402

P = RobotParams()


def period_mean(t, f, t0, period):
    """Mean of the recorded ``f`` over the whole motor periods after ``t0`` (trapezoid, ends interpolated)."""
    n = int((t[-1] - t0) // period)
    t1 = t0 + n * period
    tt = np.concatenate([[t0], t[(t > t0) & (t < t1)], [t1]])
    return np.trapezoid(np.interp(tt, t, f), tt) / (t1 - t0)


def simulated_rates(spin, volts, psi, t_end=1.3, t0=0.3):
    """Body-frame forward, lateral speed and yaw rate of an open-loop simulate() run, averaged over whole motor
    periods: another driver (simulate, not the phase map's batch) and another average (not its Hann window)."""
    se, sd = SPINS[spin]
    r = simulate(P, voltages=(se * volts, sd * volts), phases=(0.0, psi), t_end=t_end)
    period = 2 * math.pi / abs(r.omega_e[-1])
    c, s = np.cos(r.phi), np.sin(r.phi)
    return np.array([period_mean(r.t, r.Xdot * c + r.Ydot * s, t0, period),
                     period_mean(r.t, -r.Xdot * s + r.Ydot * c, t0, period),
                     period_mean(r.t, r.phidot, t0, period)])  # fmt: skip


def simulated_jacobian(spin, volts, psi, h=0.02):
    d_psi = (simulated_rates(spin, volts, psi + h) - simulated_rates(spin, volts, psi - h)) / (2 * h)
    if volts + h > 3.0:  # eq 20 is clamped above 3 V: backward difference, as the model takes
        d_v = (simulated_rates(spin, volts, psi) - simulated_rates(spin, volts - h, psi)) / h
    else:
        d_v = (simulated_rates(spin, volts + h, psi) - simulated_rates(spin, volts - h, psi)) / (2 * h)
    return np.column_stack([d_v, d_psi])


@pytest.mark.parametrize("point", [("++", 3.0, 1.9635), ("+-", 2.6, 0.0), ("--", 2.8, 4.0)])
def test_local_model_matches_a_finite_difference_linearisation_from_simulation(point):
    """B of the model (from the phase map) against slopes measured by simulate() at perturbed inputs.

    Tolerance: 2 % of the largest sensitivity of each rate (measured: at most 1.0 %, the lateral speed's
    ψ-slope at (+-, 3 V, 1.18); forward and yaw at most 0.33 %), from the two averaging windows.
    """
    spin, volts, psi = point
    model = local_model(P, spin=spin, voltage=volts, relation=psi)
    B = np.asarray(model.B)[0:3, :]
    F = simulated_jacobian(spin, volts, psi)
    scale = np.max(np.abs(F), axis=1, keepdims=True)
    assert np.all(np.abs(B - F) <= 0.02 * scale), (B, F)
    # the rate outputs are the same slopes, as a feedthrough
    assert np.array_equal(np.asarray(model.D)[3:6, :], B)


def test_local_model_structure_names_and_kinematics():
    op = operating_point(P)
    model = local_model(P, point=op)
    assert model.ninputs == 2 and model.noutputs == 6 and model.nstates == 3 and model.isctime()
    assert model.input_labels == ["V", "psi"]
    assert model.output_labels == ["x", "y", "phi", "forward", "lateral", "yaw"]
    A = np.asarray(model.A)
    v0, w0, _ = op.rates
    assert A[1, 2] == v0 and A[0, 2] == -w0 and np.count_nonzero(A) == 2  # ẏ = v₀ φ, ẋ = −w₀ φ
    assert 6.0e-3 < v0 < 7.0e-3  # plant.md §1.7: 6.60 mm/s at (3, 3) V, Δ = 1.96
    # the pose 1 s after a +0.05 rad relation step: the rates' steps integrated, and the heading they turn
    # (φ = 0.05 ∂r/∂ψ t) bends the nominal speeds into x and y: ∓ w₀, v₀ × 0.05 ∂r/∂ψ t²/2
    J = np.asarray(op.jacobian)
    resp = ct.forced_response(model[["x", "y", "phi"], "psi"], T=np.linspace(0, 1, 101), U=0.05)
    turn = 0.05 * J[2, 1] / 2
    expected = [0.05 * J[0, 1] - w0 * turn, 0.05 * J[1, 1] + v0 * turn, 0.05 * J[2, 1]]
    assert resp.outputs[:, -1] == pytest.approx(expected, rel=1e-9)


def test_motor_lag_adds_the_speed_state_with_the_same_steady_gain():
    lagging = RobotParams(tau_m=0.02)
    op = operating_point(lagging)
    model = local_model(lagging, point=op)
    assert model.nstates == 4 and model.state_labels[-1] == "omega"
    assert -1.0 / 0.02 in np.linalg.eigvals(np.asarray(model.A))
    ideal = local_model(P, point=op)
    s0 = 1e-9j  # (dcgain is NaN for a system with integrators, even on a channel they do not reach)
    steady = complex(model["forward", "V"](s0)).real
    assert steady == pytest.approx(complex(ideal["forward", "V"](s0)).real, rel=1e-6)
    assert complex(ideal["forward", "V"](s0)).real == op.jacobian[0][0]
    # and the lag's corner: at ω = 1/τ the forward response to V is down to 1/√2
    g = abs(complex(model["forward", "V"](1j / 0.02))) / abs(op.jacobian[0][0])
    assert g == pytest.approx(1 / math.sqrt(2), rel=1e-6)


def test_loop_model_gains_of_the_phase_allocation_and_the_mixer():
    alloc = PhaseAllocator(phase_map=phase_map(P, voltages=(2.6, 3.0), n_relation=8))  # a small map: fast
    g_phase = loop_model(P, LoopSettings(allocation=alloc))
    reach, _ = alloc.reach(P)
    assert 6.0e-3 < reach < 7.0e-3
    # K/s times a unit-gain delay: s·G(s) → K as s → 0
    s_small = 1e-6j
    assert complex(g_phase(s_small) * s_small).real == pytest.approx(reach / 3.0, rel=1e-6)
    op = operating_point(P, spin="+-", voltage=2.6, relation=0.0)
    g_mix = loop_model(P, LoopSettings(allocation=Mixer(2.05)), point=op)
    assert complex(g_mix(s_small) * s_small).real == pytest.approx(op.jacobian[0][0] * 0.95 / 3.0, rel=1e-6)
    with pytest.raises(ParameterError, match="allocation 'primitives' has no local linear model"):
        loop_model(P, LoopSettings(allocation=Primitives(dwell=5)))


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"spin": "+"}, r"spin = '\+'; allowed: \+\+, --, \+-, -\+"),
        ({"voltage": 3.5}, r"voltage = 3.5 is out of range"),
        ({"voltage": 0.21}, r"voltage = 0.21 is out of range"),
        ({"dpsi": 0.0}, r"dpsi = 0.0 is out of range"),
        ({"relation": math.nan}, r"relation = nan is out of range"),
    ],
)
def test_bad_operating_points_are_refused_in_one_line(kwargs, match):
    with pytest.raises(ParameterError, match=match) as err:
        operating_point(P, **kwargs)
    assert "\n" not in str(err.value)
