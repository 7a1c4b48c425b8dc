"""The cycle-averaged nonlinear model as a python-control NonlinearIOSystem: its response against the full
simulation, its linearisation against the local linear model, its refusals."""

import math

import numpy as np
import pytest

ct = pytest.importorskip("control")

from stickslip import ParameterError, RobotParams, simulate  # noqa: E402
from stickslip.interop.averaged import AveragedRates, averaged_model, averaged_rates  # noqa: E402
from stickslip.interop.lti import local_model, operating_point  # noqa: E402
from stickslip.robot.maps import SPINS, cached_phase_map  # noqa: E402

P = RobotParams()


@pytest.mark.parametrize(("spin", "volts", "psi"), [("++", 3.0, 1.9635), ("+-", 2.6, 0.0), ("--", 2.8, 4.0)])
def test_a_held_input_drives_where_the_full_simulation_drives(spin: str, volts: float, psi: float) -> None:
    """From the simulation's pose at 1 s (its start-up transient over), 2 s more at the held voltage and
    relation: the averaged model ends within 6 % of the distance travelled, and its heading within 3 % + 0.1 mrad,
    of the 1e-5 s simulation's (measured: 0.1 %, 4.5 %, 0.5 % and 0.9 %, 0, 0.8 %; at (+-, 2.6 V) the simulated
    speed itself wanders between 2.45 and 2.60 mm/s from second to second)."""
    se, sd = SPINS[spin]
    sim = simulate(P, voltages=(se * volts, sd * volts), phases=(0.0, psi), t_end=3.0)
    i1 = int(np.searchsorted(sim.t, 1.0))
    t = np.linspace(sim.t[i1], 3.0, 201)
    u = np.vstack([np.full_like(t, volts), np.full_like(t, psi)])
    x0 = [sim.X[i1], sim.Y[i1], sim.phi[i1]]
    avg = ct.input_output_response(averaged_model(P, spin=spin), t, u, X0=x0).outputs[:, -1]
    travelled = math.hypot(sim.X[-1] - sim.X[i1], sim.Y[-1] - sim.Y[i1])
    assert math.hypot(avg[0] - sim.X[-1], avg[1] - sim.Y[-1]) <= 0.06 * travelled
    assert abs(avg[2] - sim.phi[-1]) <= 0.03 * abs(sim.phi[-1] - sim.phi[i1]) + 1e-4


def test_its_linearisation_is_the_local_model_up_to_the_maps_grid() -> None:
    """control.linearize of the averaged model at (++, 2.9 V, ψ) against local_model (central differences of
    a fresh map at ±0.02): the kinematics (A) within 2 %, the slope in ψ of the yaw rate within 10 % (the
    averaged model interpolates the map's 48 relations linearly: its slopes are the grid's)."""
    g = averaged_model(P, spin="++")
    for psi in (1.9635, 2.0):
        lin = ct.linearize(g, [0.0, 0.0, 0.0], [2.9, psi])
        ref = local_model(P, point=operating_point(P, spin="++", voltage=2.9, relation=psi))
        assert lin.A[1, 2] == pytest.approx(ref.A[1, 2], rel=0.02)
        assert lin.B[2, 1] == pytest.approx(ref.B[2, 1], rel=0.10)


def test_rates_are_the_maps_at_its_points_and_periodic_in_the_relation() -> None:
    pm = cached_phase_map(P)
    rates = AveragedRates(pm, "+-")
    v, psi = float(pm.voltage[2]), float(pm.relation[5])
    expected = [float(pm[k].sel(spin="+-", voltage=v, relation=psi)) for k in ("forward_speed", "lateral_speed",
                                                                              "yaw_rate")]  # fmt: skip
    np.testing.assert_allclose(rates(v, psi), expected, rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(rates(v, psi + 2 * math.pi), expected, rtol=1e-12, atol=1e-15)
    assert averaged_rates(P, spin="+-", voltage=v, relation=psi) == pytest.approx(tuple(expected))


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"spin": "+0"}, r"spin = '\+0'; allowed: \+\+, --, \+-, -\+"),
        ({"voltage": 1.0}, r"averaged_rates voltage = 1.0 is out of range; allowed: .*>= 2.2 and <= 3"),
        ({"relation": float("nan")}, r"averaged_rates relation = nan"),
    ],
)
def test_bad_input_is_refused_naming_it(kwargs: dict, match: str) -> None:
    with pytest.raises(ParameterError, match=match):
        averaged_rates(P, **kwargs)
    with pytest.raises(ParameterError, match="params must be a RobotParams"):
        averaged_model("robot")  # type: ignore[arg-type]
