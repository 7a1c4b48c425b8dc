"""Open-loop experiments: the sweep and motion-map computations (the CLI tests cover the file writing)."""

import numpy as np
import pytest

from stickslip import RobotParams, motor_speed
from stickslip.experiments.parameter_studies import sweep
from stickslip.robot.maps import measuring_windows, motion_map


def test_sweep_dataset_shape_and_reference_speed():
    ds = sweep(RobotParams(), "mu", [0.2, 0.36], duration=1.3)
    assert ds.X.dims == ("drive", "mu", "t") and ds.speed.dims == ("drive", "mu")
    assert float(ds.speed.sel(drive="3 V", mu=0.36)) == pytest.approx(3.42e-3, rel=0.1)
    assert float(ds.speed.sel(drive="455.6 rad/s", mu=0.2)) == pytest.approx(97e-3, rel=0.1)
    assert np.all(ds.Y.values == 0.0)  # symmetric model, no phase mismatch: no drift (plant.md §2.9)


def test_sweep_with_phase_mismatch_drifts():
    ds = sweep(RobotParams(), "k", [1e3], duration=1.0, phases=(0.0, 0.05))
    assert np.max(np.abs(ds.phi.values)) > 1e-4


def test_motion_map_corners_match_reference_results():
    ds = motion_map(RobotParams(), n=3, t_measure=1.0)  # V in {-3, 0, 3}
    fwd = ds.forward_speed
    assert float(fwd.sel(V_e=3.0, V_d=-3.0)) == pytest.approx(3.42e-3, rel=0.1)  # T6
    assert float(fwd.sel(V_e=-3.0, V_d=3.0)) == pytest.approx(-3.42e-3, rel=0.1)
    assert float(fwd.sel(V_e=0.0, V_d=0.0)) == 0.0
    assert abs(float(ds.yaw_rate.sel(V_e=3.0, V_d=3.0))) < 1e-3  # T8: no net yaw at 3 V in rotation mode


def test_motion_map_has_the_motor_mirror_symmetry():
    ds = motion_map(RobotParams(), n=4, v_max=3.0, t_measure=0.3, t_max=0.6)
    fwd = ds.forward_speed.values
    yaw = ds.yaw_rate.values
    # (V_e, V_d) -> (-V_d, -V_e): indices (i, j) -> (n-1-j, n-1-i)
    assert np.allclose(fwd, fwd[::-1, ::-1].T, rtol=1e-9, atol=1e-12)
    assert np.allclose(yaw, -yaw[::-1, ::-1].T, rtol=1e-9, atol=1e-12)


def test_measuring_windows_cover_whole_beats():
    omegas = np.array([[154.0, -154.0], [154.0, 150.0], [154.0, 0.0], [154.0, 153.999999]])
    w = measuring_windows(omegas, t_measure=1.0, t_max=20.0)
    assert w[0] == 1.0 and w[2] == 1.0  # locked phase, or one motor off: no beat
    t_beat = 2 * np.pi / 4.0
    assert w[1] / t_beat == pytest.approx(round(w[1] / t_beat)) and w[1] >= max(1.0, 2 * t_beat)
    assert w[3] == 20.0  # capped


def test_motion_map_maps_voltages_through_eq20():
    """Would fail if the map used the voltages as speeds (2.5 rad/s cannot move the robot) or skipped the
    dead zone: at +-2.5 V eq 20 gives 147 rad/s and plant.md T7 2.10 mm/s; at +-1.4 V (below the stick
    threshold) nothing moves."""
    ds = motion_map(RobotParams(), n=2, v_max=2.5, t_measure=0.5)
    assert float(ds.forward_speed.sel(V_e=2.5, V_d=-2.5)) == pytest.approx(2.10e-3, rel=0.15)
    low = motion_map(RobotParams(), n=2, v_max=1.4, t_measure=0.2)
    assert np.all(np.abs(low.forward_speed.values) < 1e-6) and motor_speed(1.4) > 100.0
