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
"""

from __future__ import annotations

from pathlib import Path

import pytest

TESTS = Path(__file__).resolve().parent
LAYER_MARKERS = {"integration": "integration", "system": "slow"}
"""The marker of each layer's folder; tests elsewhere are unit tests (no marker)."""


def layer_of(path: Path) -> str:
    """The layer of a test file: its first folder under ``tests/`` if that is a layer's, else ``unit``."""
    try:
        parts = path.resolve().relative_to(TESTS).parts
    except ValueError:
        return "unit"
    return parts[0] if len(parts) > 1 and parts[0] in LAYER_MARKERS else "unit"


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
