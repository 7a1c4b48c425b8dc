"""The wheel a pip user installs: its licence, its type marker, its metadata and the example study files."""

import subprocess
import sys
import zipfile
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[3]

pytestmark = pytest.mark.integration


def test_the_wheel_ships_the_licence_the_type_marker_its_metadata_and_the_examples(tmp_path):
    argv = [sys.executable, "-m", "pip", "wheel", "-q", "--no-deps", "-w", str(tmp_path), str(ROOT)]
    done = subprocess.run(argv, capture_output=True, text=True, timeout=600)
    assert done.returncode == 0, done.stderr[-2000:]
    (wheel,) = tmp_path.glob("stickslip-*.whl")
    names = zipfile.ZipFile(wheel).namelist()
    assert "stickslip/py.typed" in names
    assert any(n.endswith("licenses/LICENSE") for n in names)
    meta = zipfile.ZipFile(wheel).read(next(n for n in names if n.endswith("METADATA"))).decode()
    assert "License-Expression: MIT" in meta and "Author: The stickslip developers" in meta
    assert "Classifier: Typing :: Typed" in meta
    examples = sorted(Path(n).name for n in names if n.startswith("stickslip/examples/") and n.endswith(".toml"))
    assert examples == sorted(p.name for p in (ROOT / "src" / "stickslip" / "examples").glob("*.toml"))
    assert "translate.toml" in examples
    assert "stickslip/cli/listing.txt" in names  # the shipped listing: the first `stickslip list` is quick
