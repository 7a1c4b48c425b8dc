"""The quick fair benchmark end to end (``stickslip run benchmark --quick``)."""

import json

import pytest
import xarray as xr

from stickslip.cli.main import main
from stickslip.control.design import DESIGNS


@pytest.mark.slow
def test_quick_benchmark_runs(tmp_path):
    assert main(["run", "benchmark", "--quick", "--out", str(tmp_path)]) == 0
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert set(summary) == {*DESIGNS, "nominal_pid", "oracle_pid", "robust_pid"}  # the robust PID: its limit ratios
    ds = xr.open_dataset(tmp_path / "benchmark.nc", engine="scipy")
    assert ds.condition.size == 16 + 4 and ds.seed.size == 3
