"""The test layers, and the session fixtures that many tests share.

Layers, by folder (the folder sets the marker; ``pyproject.toml`` deselects the long ones by default):

- ``tests/unit/`` (and the files directly in ``tests/``): the default ``pytest`` — the robot, the control
  blocks, runs with fake experiments, every refusal, the docs. No subprocess, process pool or browser.
- ``tests/integration/`` (marker ``integration``, ``pytest -m integration``): experiments end to end, study
  files, process pools, Dask, re-plays of real runs.
- ``tests/system/`` (marker ``slow``, ``pytest -m slow``): faults and kills of the real command line, the
  report in a browser, ``reproduce`` end to end, every example study file.

Inside each folder the tests mirror the package: ``tests/unit/robot/`` tests ``stickslip.robot``, and so on.
Helpers shared by tests live in ``tests/helpers.py``.

On worker processes (pytest-xdist, ``-n 2`` by default) a large run first shares out the work that many tests
need and that would otherwise be done twice or in one worker while the other waits: compiling the Numba
kernels into their cache (the closed loop on one worker, the plant's drivers, the re-play, the environment and
the map batch on the other), and reading the maps many tests ask for (the nominal robot's, the off-nominal
robots' the validators check, the motion primitives'), which the run's maps cache gets from the seeds computed
ahead (tests/helpers.py ``SEEDED_MAPS``; a stale seed is computed once, into the cache,
:mod:`stickslip.robot.map_cache`). Each worker then waits for the others and runs its tests on a warm cache.
This changes where and when the code compiles and the maps are computed, not what any test runs or checks; a
serial run (``-n 0``) does none of it.

The maps' disk cache of a test run is ``.cache/maps`` in the repository (unless ``STICKSLIP_CACHE_DIR`` says
otherwise), not the user's: a fresh clone starts with the seeds only, and the layers of one CI run share it.
"""

from __future__ import annotations

import importlib
import os
import time
from pathlib import Path
from types import SimpleNamespace

import pytest

TESTS = Path(__file__).resolve().parent
LAYER_MARKERS = {"integration": "integration", "system": "slow"}
"""The marker of each layer's folder; tests elsewhere are unit tests (no marker)."""

os.environ.setdefault("STICKSLIP_CACHE_DIR", str(TESTS.parent / ".cache" / "maps"))


def _seed_map_cache() -> None:
    """Copy the maps computed ahead (tests/helpers.py SEEDED_MAPS) into the run's cache, each whole."""
    import shutil

    from stickslip.robot.map_cache import cache_dir
    from tests.helpers import SEEDED_MAPS

    cache = cache_dir()
    if cache is None:  # the disk cache turned off
        return
    for seed in SEEDED_MAPS.glob("*.nc"):
        if not (cache / seed.name).exists():
            cache.mkdir(parents=True, exist_ok=True)
            tmp = cache / f".{seed.name}.{os.getpid()}"
            shutil.copyfile(seed, tmp)
            os.replace(tmp, cache / seed.name)


if os.environ.get("PYTEST_XDIST_WORKER"):
    # Two workers already keep both cores busy: a map batch's threads (Numba prange) would only wait for a
    # core. The cases of a batch are independent, so their results do not depend on the thread count.
    os.environ.setdefault("NUMBA_NUM_THREADS", "1")

# after NUMBA_NUM_THREADS: this imports stickslip, and Numba reads its settings once, at its import
_seed_map_cache()


def layer_of(path: Path) -> str:
    """The layer of a test file: its first folder under ``tests/`` if that is a layer's, else ``unit``."""
    try:
        parts = path.resolve().relative_to(TESTS).parts
    except ValueError:
        return "unit"
    return parts[0] if len(parts) > 1 and parts[0] in LAYER_MARKERS else "unit"


def pytest_ignore_collect(collection_path: Path, config: pytest.Config) -> bool | None:
    """Do not even import a layer's folder whose marker the ``-m`` expression deselects (the default run)."""
    layer = layer_of(collection_path) if collection_path.is_dir() else "unit"
    marker = LAYER_MARKERS.get(layer)
    if marker is None or not config.option.markexpr:
        return None
    from _pytest.mark.expression import Expression

    selected = Expression.compile(config.option.markexpr).evaluate(lambda name, **kw: name == marker)
    return None if selected else True


@pytest.hookimpl(tryfirst=True)
def pytest_collection_modifyitems(config: pytest.Config, items: list[pytest.Item]) -> None:
    """Mark every test of ``tests/integration`` ``integration`` and of ``tests/system`` ``slow`` (before the
    ``-m`` selection runs)."""
    for item in items:
        marker = LAYER_MARKERS.get(layer_of(Path(str(item.path))))
        if marker is not None:
            item.add_marker(getattr(pytest.mark, marker))


@pytest.fixture(scope="session")
def translate_run(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """One short closed-loop result folder shared by the tests that read one: ``stickslip run translate --quick``
    for 0.3 s with one tuning run (neural and fixed PID, their NetCDF logs, metrics and figures). Read it, do not
    change it: copy it first."""
    from stickslip.cli.main import main

    out = tmp_path_factory.mktemp("translate-run") / "translate"
    argv = ["run", "translate", "--quick", "--opt", "t_end=0.3", "--opt", "tune_evals=1", "--out", str(out)]
    assert main(argv) == 0
    return out


class _Calls(list):
    """The calls ``no_work`` recorded, and the keyword arguments each ``run`` handed the runner."""

    def __init__(self) -> None:
        super().__init__()
        self.runner_kwargs: list[dict] = []


@pytest.fixture
def no_work(monkeypatch):
    """Every check of ``run`` / ``sweep`` runs, but no experiment or case: record what would have run (each
    experiment's run, and the keyword arguments ``run`` handed the runner in ``runner_kwargs``)."""
    calls = _Calls()

    def fake_run_one(exp, target, ctx, est, config, command, extra=None):
        calls.append(("run", exp.name, target, ctx, config, extra))
        return "done"

    def fake_run_plan(plan, **kwargs):
        calls.append(("sweep", plan, kwargs))
        return SimpleNamespace(failed=[], computed=len(plan.cases))

    cli = importlib.import_module("stickslip.cli.main")
    real_run_experiments = cli.run_experiments

    def recording_run_experiments(names, out, **kwargs):
        calls.runner_kwargs.append(kwargs)
        return real_run_experiments(names, out, **kwargs)

    monkeypatch.setattr(importlib.import_module("stickslip.runs.runner"), "run_one", fake_run_one)
    monkeypatch.setattr(cli, "run_experiments", recording_run_experiments)
    monkeypatch.setattr(importlib.import_module("stickslip.runs.sweep"), "run_plan", fake_run_plan)
    return calls


# -- sharing the cold-cache work between the worker processes --------------------------------------------------
WARM_UP_MIN_TESTS = 200
"""Share out the warm-up only for runs of at least this many tests (the default run), not for a few files."""
WARM_UP_TIMEOUT = 600.0
"""Seconds a worker waits for the others' warm-up before it goes on regardless."""


def _warm_closed_loop(shared: Path) -> None:
    """The compiled closed loop with every block (phase allocation, guidance off, neural and fixed PIDs)."""
    import numpy as np

    from stickslip.control.closed_loop import LoopSettings, run_closed_loop
    from stickslip.control.design import default_design, make_controllers, make_identifiers
    from stickslip.robot.params import RobotParams

    d = default_design(seed=0)
    run_closed_loop(RobotParams(), np.full(5, 0.01), np.zeros(5), *make_controllers(d, "neural"),
                    *make_identifiers(d), LoopSettings(ts=d.ts))  # fmt: skip


def _warm_plant(shared: Path) -> None:
    """The plant's own drivers: simulate's, the single steps, the re-play's and the environment's loops."""
    import numpy as np

    from stickslip.report.animate.replay import replay
    from stickslip.robot import plant
    from stickslip.robot.params import RobotParams
    from stickslip.robot.simulation import simulate
    from tests.helpers import constant_run

    p = RobotParams()
    simulate(p, voltages=(3.0, -3.0), t_end=0.01)
    s, pp, aux = plant.initial_state((0.0, 0.0)), plant.pack_params(p), np.zeros(plant.N_AUX)
    plant.step(s, pp, 150.0, -150.0, 1e-5, aux)
    plant.step_exact(s, pp, 150.0, -150.0, 1e-5, aux)
    replay(constant_run(p, 3.0, -3.0, t_end=0.02), np.array([0.01]))
    try:
        from stickslip.envs import StickSlipEnv
    except ImportError:  # the rl extra is not installed
        return
    env = StickSlipEnv()
    env.reset(seed=0)
    env.step(np.array([1.0, -1.0], dtype=np.float32))


def _warm_map_batch(shared: Path) -> None:
    """The compiled map batch (every phase and motion map runs it), on a tiny map."""
    from stickslip.robot.maps import phase_map
    from stickslip.robot.params import RobotParams

    phase_map(RobotParams(), voltages=(3.0,), n_relation=4, spins=("+-",), t_settle=0.001, t_measure=0.001)


def _warm_maps(shared: Path) -> None:
    """The maps of the seeded robots and the nominal primitives: read from the seeds (tests/helpers.py
    SEEDED_MAPS) into memory, or computed into the disk cache where the seeds are stale (the other worker's
    tests then read them there)."""
    from stickslip.control.allocation import primitives
    from stickslip.robot.maps import cached_phase_map
    from stickslip.robot.params import RobotParams
    from tests.helpers import seeded_map_robots

    for robot in seeded_map_robots().values():
        cached_phase_map(robot)
    primitives(RobotParams())


WARM_UP_TASKS = ((_warm_closed_loop, _warm_maps), (_warm_plant, _warm_map_batch))
"""Each worker's share, in order. Measured alone from a cold cache on one core: the closed loop 36 s; the
plant's drivers 28 s, the map batch 8 s (each map, computed, about 6 s more; read from the seeds, none)."""


@pytest.fixture(scope="session", autouse=True)
def _shared_warm_up(request: pytest.FixtureRequest, tmp_path_factory: pytest.TempPathFactory) -> None:
    """On xdist workers of a large run: do this worker's share of :data:`WARM_UP_TASKS`, then wait for the
    others'. A task that fails is left to the tests that need it."""
    workerinput = getattr(request.config, "workerinput", None)
    if workerinput is None or len(request.session.items) < WARM_UP_MIN_TESTS:
        return
    index = int(workerinput["workerid"].removeprefix("gw"))
    count = int(workerinput["workercount"])
    shared = tmp_path_factory.getbasetemp().parent / "warm-up"
    shared.mkdir(exist_ok=True)
    for i, tasks in enumerate(WARM_UP_TASKS):
        if i % count == index:
            for task in tasks:
                try:
                    task(shared)
                except Exception as exc:  # the tests that need it compile or compute it themselves
                    print(f"warm-up task failed on gw{index}: {exc!r}")
    (shared / f"done-gw{index}").touch()
    deadline = time.monotonic() + WARM_UP_TIMEOUT
    while time.monotonic() < deadline and not all((shared / f"done-gw{i}").exists() for i in range(count)):
        time.sleep(0.05)
