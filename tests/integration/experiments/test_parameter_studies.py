"""The paper's parameter studies (§5): mass, actuator location, base length, eccentric mass and radius.

One quick run of each study (and of ``friction``, to compare with) feeds the tests; each physics check says why
it must hold. The numbers were measured with ``stickslip run <study> --quick``, which prints them.
"""

import numpy as np
import pytest
import xarray as xr

from stickslip import RobotParams
from stickslip.cli.main import main
from stickslip.experiments.parameter_studies import STUDIES, best_rates, phase_map_sweep
from stickslip.robot.maps import cached_phase_map, phase_map

NEW = ("mass", "actuator-location", "base-length", "eccentric-mass", "eccentric-radius")


@pytest.fixture(scope="module")
def quick(tmp_path_factory):
    """Every new study and ``friction`` run with --quick into one folder; returns {name: Dataset}."""
    out = tmp_path_factory.mktemp("studies")
    assert main(["run", *NEW, "friction", "--quick", "--out", str(out)]) == 0
    return {name: xr.open_dataset(out / name / f"{name}.nc", engine="scipy") for name in (*NEW, "friction")} | {
        "_out": out
    }


@pytest.mark.parametrize("name", NEW)
def test_each_study_writes_its_netcdf_and_figures(quick, name):
    folder = quick["_out"] / name
    pngs = sorted(p.name for p in folder.glob("*.png"))
    assert pngs == sorted(f"{name}_{s}.png" for s in ("3V", "455p6rad_s", "speed", "phase-map"))
    ds = quick[name]
    study = STUDIES[name]
    assert ds.X.dims == ("drive", study.dim, "t") and ds.speed.dims == ("drive", study.dim)
    assert ds.map_forward_speed.dims == (study.dim, "spin", "voltage", "relation")
    assert list(ds[study.dim].values) == list(study.quick) and ds[study.dim].attrs["units"] == study.unit
    for key in ("forward", "backward", "yaw"):
        assert ds[f"best_{key}"].dims == (study.dim,)
        assert ds[f"best_{key}_relation"].attrs["units"] == "rad"
        assert set(ds[f"best_{key}_spin"].values.astype(str)) <= {"++", "--", "+-", "-+"}
    assert ds.attrs["swept_fields"] == " ".join(study.fields)
    assert not any(f"param_{f}" in ds.attrs for f in study.fields)  # the swept fields are coordinates, not attrs


def test_mass_study_at_table1_is_the_friction_study_at_table1(quick):
    """The same robot, run by two studies: the trajectories must be identical (would fail if the table's
    7.2 g were not Table 1's M, or the studies ran differently)."""
    m = quick["mass"].sel(M=RobotParams().M)
    f = quick["friction"].sel(mu=RobotParams().mu)
    assert np.array_equal(m.X.values, f.X.values)
    assert float(m.speed.sel(drive="3 V")) == float(f.speed.sel(drive="3 V")) == pytest.approx(3.42e-3, rel=0.01)


def test_a_heavier_robot_is_slower(quick):
    """The eccentric forces are the same, the weight that keeps the legs stuck grows with M: the steady speed
    falls with M at 455.6 rad/s, and at 3 V until the robot no longer moves (12 g: measured -0.003 mm/s)."""
    ds = quick["mass"]
    fast = ds.speed.sel(drive="455.6 rad/s").values
    assert np.all(np.diff(fast) < 0)
    slow = ds.speed.sel(drive="3 V").values
    assert slow[0] > slow[1] > 0 and abs(slow[2]) < 5e-5
    assert np.all(np.diff(np.abs(ds.best_yaw.values)) < 0)


def test_actuator_location_acts_on_yaw_only(quick):
    """In translation at phase 0 the motors' angles are opposite, so their torque -d1 (F_e sin th_e + F_d sin
    th_d) and their roll moment d1 (F_ze - F_zd) cancel exactly: d1 cannot change X, Y or phi. The yaw the phase
    map reaches comes from that lever arm: none at d1 = 0, more for larger d1."""
    ds = quick["actuator-location"]
    for j in range(1, ds.d1.size):
        assert np.array_equal(ds.X.values[:, 0], ds.X.values[:, j])
    assert np.all(ds.Y.values == 0.0) and np.all(ds.phi.values == 0.0)
    yaw = np.abs(ds.best_yaw.values)
    assert float(ds.d1[0]) == 0.0 and yaw[0] < 1e-9
    assert np.all(np.diff(yaw) > 0)


def test_base_length_barely_changes_translation_and_lowers_the_yaw_rate(quick):
    """In pure translation every leg slides with the same velocity, so the total friction is mu (M g - F_z)
    whatever the split of the load between the legs that l sets: the speed moves by < 1e-4 (measured 2e-5 over
    30 ... 80 mm). The friction torque's arm l/sqrt(3) grows with l while the motors' arm d1 does not: the best
    |yaw rate| falls."""
    ds = quick["base-length"]
    speed = ds.speed.values
    assert np.allclose(speed, speed[:, :1], rtol=1e-4, atol=0.0)
    assert np.all(np.diff(np.abs(ds.best_yaw.values)) < 0)


def test_eccentric_mass_and_radius_are_one_parameter(quick):
    """Only m r enters the model (F = m r omega^2, plant.md §1.2): the two studies at the same factors of Table 1
    agree to rounding, and more eccentric force drives the robot faster at 455.6 rad/s."""
    a, b = quick["eccentric-mass"], quick["eccentric-radius"]
    factors = a.m_ecc.values / RobotParams().m_e
    assert np.allclose(factors, b.r_ecc.values / RobotParams().r_e, rtol=1e-12)
    for var in ("speed", "yaw_rate", "map_forward_speed", "map_yaw_rate", "best_forward", "best_yaw"):
        assert np.allclose(a[var].values, b[var].values, rtol=1e-9, atol=1e-12), var
    assert np.all(np.diff(a.speed.sel(drive="455.6 rad/s").values) > 0)


def test_phase_map_summary_at_table1_is_the_phase_map_of_the_default_robot(quick):
    ds = quick["mass"].sel(M=RobotParams().M)
    best = best_rates(phase_map(RobotParams(), voltages=(2.6, 3.0), n_relation=int(ds.attrs["map_relations"])))
    for key, (rate, spin, volt, rel) in best.items():
        assert float(ds[f"best_{key}"]) == rate
        assert (ds[f"best_{key}_spin"].item(), float(ds[f"best_{key}_voltage"])) == (spin, volt)
        assert float(ds[f"best_{key}_relation"]) == rel


def test_the_default_coarse_map_finds_the_full_maps_extremes_at_table1():
    """The studies' default map (2.6 and 3.0 V, 24 relations) against the allocator's (5 voltages, 48
    relations): at Table 1 every extreme of the full map lies on the coarse grid, so they agree exactly."""
    coarse = phase_map_sweep(RobotParams(), "M", [RobotParams().M])
    full = best_rates(cached_phase_map(RobotParams()))
    for key, (rate, spin, volt, rel) in full.items():
        assert float(coarse[f"best_{key}"][0]) == rate
        assert coarse[f"best_{key}_spin"].values[0] == spin and float(coarse[f"best_{key}_voltage"][0]) == volt
        assert float(coarse[f"best_{key}_relation"][0]) == rel
    # the README's figures of the full map at Table 1
    assert full["forward"][0] == pytest.approx(6.98e-3, abs=5e-6)
    assert full["yaw"][0] == pytest.approx(0.146, abs=5e-4)
