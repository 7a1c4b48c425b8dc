"""The phase maps' disk cache: one key per robot, grid and code; unreadable files recomputed; never a result."""

import os

import numpy as np
import pytest
import xarray as xr

from stickslip.common import atomic
from stickslip.robot import map_cache, maps
from stickslip.robot.params import RobotParams

GRID = (2.5, 3.0)
G = {"voltages": GRID, "n_relation": 4}


def fake_map(params: RobotParams, voltages=GRID, n_relation: int = 4) -> xr.Dataset:
    """A map-shaped dataset whose numbers depend on the robot (the cache does not look inside)."""
    rng = np.random.default_rng(int(params.mu * 1e6))
    dims = ("spin", "voltage", "relation")
    shape = (len(maps.SPINS), len(voltages), n_relation)
    return xr.Dataset(
        {name: (dims, rng.normal(size=shape), {"units": u})
         for name, u in (("forward_speed", "m/s"), ("lateral_speed", "m/s"), ("yaw_rate", "rad/s"))},
        coords={"spin": ("spin", list(maps.SPINS)), "voltage": ("voltage", np.asarray(voltages, float)),
                "relation": ("relation", np.arange(n_relation) * 2 * np.pi / n_relation)},
        attrs={"dt": 1e-5, "param_mu": params.mu},
    )  # fmt: skip


@pytest.fixture
def cache(tmp_path, monkeypatch):
    monkeypatch.setenv(map_cache.CACHE_ENV, str(tmp_path / "maps"))
    return tmp_path / "maps"


def test_a_saved_map_loads_identical(cache):
    p = RobotParams(mu=0.3)
    ds = fake_map(p)
    path = map_cache.save(ds, "phase-map", p, G)
    assert path is not None and path.parent == cache
    back = map_cache.load("phase-map", p, G)
    xr.testing.assert_identical(back, ds)
    assert np.array_equal(back.forward_speed.values, ds.forward_speed.values)  # bit for bit


def test_the_key_covers_every_parameter_the_grid_and_the_code(cache, monkeypatch):
    p = RobotParams()
    map_cache.save(fake_map(p), "phase-map", p, G)
    assert map_cache.load("phase-map", p, G) is not None
    for field, value in (("mu", p.mu * (1 + 1e-15)), ("k", p.k + 1.0), ("M", p.M * 2), ("motor_gain", 1.1)):
        assert map_cache.load("phase-map", p.replace(**{field: value}), G) is None, field
    assert map_cache.load("phase-map", p, {"voltages": (2.5, 2.9), "n_relation": 4}) is None
    assert map_cache.load("phase-map", p, {"voltages": GRID, "n_relation": 5}) is None
    assert map_cache.load("motion-map", p, G) is None  # another kind of map
    monkeypatch.setattr(map_cache, "code_fingerprint", lambda: "another version of the plant")
    assert map_cache.load("phase-map", p, G) is None


def test_the_code_fingerprint_reads_the_modules_that_compute_a_map():
    assert len(map_cache.code_fingerprint()) == 64
    assert set(map_cache._SOURCES) <= {p.name for p in (map_cache.Path(maps.__file__).parent).glob("*.py")}


def test_the_fingerprint_follows_the_code_not_its_docstrings_or_comments():
    base = {"plant.py": '"""The plant."""\n\ndef step(s):\n    """One step."""\n    return s + 1  # advance\n'}
    f = map_cache.source_fingerprint
    same = {"plant.py": '"""The plant, now documented better."""\n\ndef step(s):\n    """One step [s]."""\n'
                        "    # a comment\n    return s + 1\n"}  # fmt: skip
    assert f(base) == f(same)
    assert f(base) != f({"plant.py": base["plant.py"].replace("s + 1", "s + 2")})
    assert f(base) != f({"maps.py": base["plant.py"]})  # the module's name counts
    assert f(base) != f({**base, "maps.py": "x = 1\n"})


@pytest.mark.parametrize("damage", ["truncated", "garbage", "empty", "renamed"])
def test_an_unreadable_or_foreign_file_is_a_miss(cache, damage):
    p, q = RobotParams(mu=0.2), RobotParams(mu=0.4)
    path = map_cache.save(fake_map(p), "phase-map", p, G)
    if damage == "truncated":
        path.write_bytes(path.read_bytes()[:200])
    elif damage == "garbage":
        path.write_bytes(b"not a netcdf file")
    elif damage == "empty":
        path.write_bytes(b"")
    else:  # another robot's map under this one's name
        other = map_cache.save(fake_map(q), "phase-map", q, G)
        os.replace(other, path)
    assert map_cache.load("phase-map", p, G) is None


@pytest.mark.parametrize("value", ["off", "", "0", "none"])
def test_off_writes_and_reads_nothing(tmp_path, monkeypatch, value):
    monkeypatch.setenv(map_cache.CACHE_ENV, value)
    monkeypatch.chdir(tmp_path)
    assert map_cache.cache_dir() is None
    p = RobotParams()
    assert map_cache.save(fake_map(p), "phase-map", p, G) is None and map_cache.load("phase-map", p, G) is None
    assert list(tmp_path.iterdir()) == []


def test_the_default_folder_follows_xdg(monkeypatch, tmp_path):
    monkeypatch.delenv(map_cache.CACHE_ENV, raising=False)
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path))
    assert map_cache.cache_dir() == tmp_path / "stickslip" / "maps"
    monkeypatch.delenv("XDG_CACHE_HOME")
    monkeypatch.setenv("HOME", str(tmp_path / "home"))
    assert map_cache.cache_dir() == tmp_path / "home" / ".cache" / "stickslip" / "maps"


def test_a_write_that_fails_leaves_no_file_and_raises_nothing(cache, monkeypatch):
    def full_disk(fd, chunk):
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(atomic, "_write_chunk", full_disk)
    p = RobotParams()
    assert map_cache.save(fake_map(p), "phase-map", p, G) is None
    assert list(cache.iterdir()) == []  # not even a temporary
    cache.chmod(0o500)
    try:
        monkeypatch.undo()
        monkeypatch.setenv(map_cache.CACHE_ENV, str(cache))
        if not os.access(cache, os.W_OK):  # (root writes anyway)
            assert map_cache.save(fake_map(p), "phase-map", p, G) is None
    finally:
        cache.chmod(0o700)


def test_a_cache_file_is_not_a_result_of_the_run(cache):
    p = RobotParams()
    with atomic.recording() as written:
        map_cache.save(fake_map(p), "phase-map", p, G)
        atomic.write_text(cache / "result.txt", "a result")
    assert written == [cache / "result.txt"]


def test_cached_phase_map_computes_a_robot_once_across_processes(cache, monkeypatch):
    """A second process (here: the in-memory cache cleared) reads the map from disk instead of computing it; a
    damaged file is computed again and replaced."""
    calls = []

    def counting_map(params, voltages, n_relation):
        calls.append(params)
        return fake_map(params, voltages, n_relation)

    monkeypatch.setattr(maps, "phase_map", counting_map)
    robot = RobotParams(mu=0.123, tau_m=0.01)
    maps._cached_phase_map.cache_clear()
    try:
        first = maps.cached_phase_map(robot, GRID, 4)
        maps._cached_phase_map.cache_clear()
        second = maps.cached_phase_map(robot, GRID, 4)
        assert len(calls) == 1 and calls[0].tau_m == 0.0  # the map's robot: no lag
        xr.testing.assert_identical(first, second)
        (file,) = cache.glob("*.nc")
        file.write_bytes(b"\x00" * 10)
        maps._cached_phase_map.cache_clear()
        third = maps.cached_phase_map(robot, GRID, 4)
        assert len(calls) == 2
        xr.testing.assert_identical(third, first)
        assert map_cache.load("phase-map", robot.replace(tau_m=0.0), G) is not None  # replaced by a whole file
    finally:
        maps._cached_phase_map.cache_clear()


def test_the_motion_map_of_the_primitives_is_kept_too(cache, monkeypatch):
    calls = []

    def counting_motion_map(params, n, v_max, t_measure, t_max):
        calls.append((params, n, v_max, t_measure, t_max))
        return fake_map(params, (v_max,), n)

    monkeypatch.setattr(maps, "motion_map", counting_motion_map)
    robot = RobotParams(mu=0.321)
    maps.cached_motion_map.cache_clear()
    try:
        first = maps.cached_motion_map(robot, n=5)
        maps.cached_motion_map.cache_clear()
        xr.testing.assert_identical(maps.cached_motion_map(robot, n=5), first)
        assert calls == [(robot, 5, 3.0, 1.0, 8.0)]
        maps.cached_motion_map(robot, n=7)  # another grid
        assert len(calls) == 2 and len(list(cache.glob("motion-map-*.nc"))) == 2
    finally:
        maps.cached_motion_map.cache_clear()


def test_the_tests_seeded_maps_are_those_of_this_code(monkeypatch):
    """The maps tests/data/maps holds are keyed by this code: else ``python -m tests.data.make_maps``."""
    from stickslip.control.allocation import primitives
    from tests.helpers import SEEDED_MAPS, seeded_map_robots

    monkeypatch.setenv(map_cache.CACHE_ENV, str(SEEDED_MAPS))
    default = {"voltages": maps.PHASE_MAP_VOLTAGES, "n_relation": 48}
    stale = [n for n, robot in seeded_map_robots().items() if map_cache.load("phase-map", robot, default) is None]
    grid = dict(zip(("n", "v_max", "t_measure", "t_max"), primitives.__kwdefaults__.values(), strict=True))
    if map_cache.load("motion-map", RobotParams(), {k: type(v)(v) for k, v in grid.items()}) is None:
        stale.append("motion primitives")
    assert not stale, f"stale seeded maps ({', '.join(stale)}): run python -m tests.data.make_maps"
