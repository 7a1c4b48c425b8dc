"""The phase map (plant.md §1.7): the relation that matters for each spin, and the issue's table."""

import math

import numpy as np
import pytest

from stickslip import RobotParams, phase_map, simulate, steady_rates
from stickslip.robot.maps import SPINS, relation

# The issue's table, measured with simulate(..., phases=(0, Δ)), t_end = 1.3 s, steady_rates after 0.3 s:
# (V_e, V_d), Δ, forward [mm/s], yaw [rad/s].
TABLE = [
    ((3.0, -3.0), 0.0, 3.42, 0.0),
    ((3.0, -3.0), 1.18, 1.81, -0.108),
    ((3.0, -3.0), 2.36, 0.0, 0.0),
    ((3.0, -3.0), 3.14, 0.0, 0.0),
    ((3.0, -3.0), 3.93, 0.0, 0.0),
    ((3.0, 3.0), 0.0, 0.0, 0.0),
    ((3.0, 3.0), 1.96, 6.60, -0.051),
    ((3.0, 3.0), math.pi, 0.19, 0.146),
    ((3.0, 3.0), 4.32, -6.40, -0.039),
]


@pytest.mark.parametrize(("volts", "delta", "fwd", "yaw"), TABLE)
def test_the_issue_table_is_reproduced_by_simulate(volts, delta, fwd, yaw):
    r = steady_rates(simulate(RobotParams(), voltages=volts, t_end=1.3, phases=(0.0, delta)))
    assert r.forward * 1e3 == pytest.approx(fwd, abs=max(0.03, 0.05 * abs(fwd)))
    assert r.phidot == pytest.approx(yaw, abs=max(0.003, 0.05 * abs(yaw)))


def test_phase_map_agrees_with_simulate_on_the_table():
    psi = [d for (_, d, _, _) in TABLE]
    ds = phase_map(RobotParams(), voltages=(3.0,), relations=psi, spins=("+-", "++"))
    for (volts, delta, fwd, yaw), i in zip(TABLE, range(len(TABLE)), strict=True):
        spin = "+-" if volts[1] < 0 else "++"
        sel = ds.sel(spin=spin, voltage=3.0).isel(relation=psi.index(delta))
        assert float(sel.forward_speed) * 1e3 == pytest.approx(fwd, abs=max(0.05, 0.06 * abs(fwd))), i
        assert float(sel.yaw_rate) == pytest.approx(yaw, abs=max(0.004, 0.15 * abs(yaw))), i


def test_the_relation_is_what_stays_constant_for_each_spin():
    """ψ = θ_d − s θ_e is constant at equal speeds: for opposite spin it is θ_d + θ_e, not θ_d − θ_e."""
    for name, (se, sd) in SPINS.items():
        w = 150.0
        r = simulate(RobotParams(), omegas=(se * w, sd * w), t_end=0.05, phases=(0.3, 1.1))
        psi = [relation(a, b, se, sd) for a, b in zip(r.theta_e, r.theta_d, strict=True)]
        assert np.ptp(psi) < 1e-9, name
        naive = (r.theta_d - r.theta_e) % (2 * np.pi)
        assert (np.ptp(naive) > 1.0) == (se != sd), name


def test_the_dead_band_stops_the_robot_whatever_the_voltage():
    ds = phase_map(RobotParams(), voltages=(2.4, 3.0), relations=(2.6, 3.14, 3.7), spins=("+-", "-+"))
    assert np.all(np.abs(ds.forward_speed.values) < 1e-6) and np.all(np.abs(ds.yaw_rate.values) < 1e-6)


def test_the_map_changes_with_the_floor():
    yaw = [float(abs(phase_map(RobotParams(mu=mu), voltages=(3.0,), n_relation=24, spins=("++",)).yaw_rate).max())
           for mu in (0.1, 0.36, 0.5)]  # fmt: skip
    assert yaw[0] > 4 * yaw[1] > 4 * yaw[2] > 0.0  # issue: 0.93, 0.146, 0.04 rad/s


def test_phase_map_rejects_bad_grids():
    from stickslip import ParameterError

    msg = r"phase_map voltages = \(3.5,\); allowed: magnitudes in \(0.2, 3\] V"
    with pytest.raises(ParameterError, match=msg):
        phase_map(RobotParams(), voltages=(3.5,))
    with pytest.raises(ParameterError, match="phase_map spins"):
        phase_map(RobotParams(), spins=("+x",))
