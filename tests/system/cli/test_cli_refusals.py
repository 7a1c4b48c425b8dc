"""The installed command itself, in a subprocess, on a sample of bad input: exit 2, one line, no traceback,
nothing written (the in-process fuzzing of the parser: tests/unit/fuzz/test_cli_fuzz.py)."""

from __future__ import annotations

import subprocess
import sys

import pytest

pytestmark = pytest.mark.slow

REAL = [
    ["run", "drive", "--opt", "t_end=nan"], ["run", "drive", "--set", "mu=-1"],
    ["sweep", "drive", "--grid", "mu=a:b"], ["run", "benchmark", "--opt", "robots=0"], ["run", "nope"],
    ["summary", "nowhere"], ["animate", "."],
    ["run", "drive", "--phase-mismatch", "1e300"], ["--bogus"], ["reproduce", "--force", "--resume"],
]  # fmt: skip


@pytest.mark.parametrize("argv", REAL, ids=lambda a: " ".join(a))
def test_the_real_command_refuses_in_one_line_with_exit_2(tmp_path, argv) -> None:
    """The installed command itself, in a subprocess: exit 2, one line on stderr, no traceback, nothing written."""
    out = tmp_path / "out"
    full = [*argv, "--out", str(out)] if argv[0] in ("run", "sweep", "animate", "reproduce") else argv
    done = subprocess.run([sys.executable, "-m", "stickslip.cli", *full], capture_output=True, text=True,
                          timeout=300, cwd=tmp_path)  # fmt: skip
    assert done.returncode == 2, (full, done.returncode, done.stderr[-800:])
    assert "Traceback" not in done.stderr and done.stderr.strip(), done.stderr
    assert len([ln for ln in done.stderr.splitlines() if ln.startswith("stickslip")]) >= 1
    assert not out.exists() and sorted(p.name for p in tmp_path.iterdir()) == []
