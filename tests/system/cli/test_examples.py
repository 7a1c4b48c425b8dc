"""Every example study file installed with the package (``stickslip example``), run in its quick form as a
user would."""

import json
from pathlib import Path

import pytest

from stickslip.cli import studyfile
from stickslip.cli.main import main
from tests import helpers

EXAMPLES = helpers.EXAMPLES


EXAMPLE_FILES = sorted(EXAMPLES.glob("*.toml"))


def _is_sweep(path: Path) -> bool:
    return studyfile.load(path).is_sweep


@pytest.mark.slow
@pytest.mark.parametrize("path", EXAMPLE_FILES, ids=lambda p: p.stem)
def test_every_example_runs_in_its_quick_form(tmp_path, path):
    """Every example file with --quick, as a user would run it (``-m slow --durations=0`` shows the times)."""
    out = tmp_path / path.stem
    command = "sweep" if _is_sweep(path) else "run"
    assert main([command, "--config", str(path), "--quick", "--out", str(out)]) == 0
    manifests = [json.loads(p.read_text()) for p in out.rglob("run.json")]
    assert manifests and all(m["status"] == "complete" for m in manifests)
    assert all(m["study"]["file"] == str(path) and m["study"]["text"] == path.read_text() for m in manifests)
