"""``stickslip run siso-suite --quick`` end to end: its table, NetCDF and figures."""

import json

import numpy as np
import xarray as xr

from stickslip.cli.main import main
from stickslip.studies.siso_learning import CONTROLLERS


def test_cli_quick_writes_its_files(tmp_path, capsys):
    assert main(["run", "siso-suite", "--quick", "--out", str(tmp_path)]) == 0
    out = capsys.readouterr().out
    assert "narendra" in out and "gain-step" in out
    with xr.open_dataset(tmp_path / "siso-suite.nc", engine="scipy") as ds:
        assert list(ds.controller.values) == list(CONTROLLERS)
        assert ds.sizes["k"] == 600 and ds.sizes["seed"] == 1
        assert np.all(np.isfinite(ds.rmse_late.values))
    table = json.loads((tmp_path / "siso-suite.json").read_text())
    assert set(table["plants"]) == {"narendra", "time-varying", "gain-step"}
    for p in ("narendra", "time-varying", "gain-step"):
        assert (tmp_path / f"siso-suite_{p}.png").stat().st_size > 10_000
