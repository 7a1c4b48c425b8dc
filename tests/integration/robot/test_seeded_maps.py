"""The maps the tests get computed ahead (tests/data/maps) equal the maps this code computes."""

import numpy as np
import pytest

from stickslip.control.allocation import primitives
from stickslip.robot import map_cache, maps
from stickslip.robot.params import RobotParams
from tests.helpers import SEEDED_MAPS, seeded_map_robots


@pytest.mark.parametrize("name", ["nominal", "mu-5"])
def test_a_seeded_phase_map_is_what_the_code_computes(monkeypatch, name):
    robot = seeded_map_robots()[name]
    monkeypatch.setenv(map_cache.CACHE_ENV, str(SEEDED_MAPS))
    seed = map_cache.load("phase-map", robot, {"voltages": maps.PHASE_MAP_VOLTAGES, "n_relation": 48})
    assert seed is not None, "stale seeded maps: run python -m tests.data.make_maps"
    fresh = maps.phase_map(robot)
    for var in ("forward_speed", "lateral_speed", "yaw_rate", "omega"):
        np.testing.assert_allclose(seed[var].values, fresh[var].values, rtol=1e-12, atol=1e-15, err_msg=var)
    assert list(seed.spin.values) == list(fresh.spin.values) and seed.attrs == fresh.attrs


def test_the_seeded_primitives_are_what_the_code_computes(monkeypatch):
    monkeypatch.setenv(map_cache.CACHE_ENV, str(SEEDED_MAPS))
    maps.cached_motion_map.cache_clear()
    try:
        seeded = primitives(RobotParams())
        monkeypatch.setenv(map_cache.CACHE_ENV, "off")
        maps.cached_motion_map.cache_clear()
        fresh = primitives(RobotParams())
    finally:
        maps.cached_motion_map.cache_clear()
    as_rows = lambda table: [(p.V_e, p.V_d, p.forward, p.yaw) for p in table]  # noqa: E731
    assert np.allclose(as_rows(seeded), as_rows(fresh), rtol=1e-12, atol=1e-15)
