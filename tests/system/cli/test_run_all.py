"""``stickslip run all --quick``: every experiment of the catalogue, nested in one folder."""


import pytest

import stickslip.experiments  # noqa: F401  (registers every experiment)
from stickslip.cli.main import main
from stickslip.runs import experiment as experiments


@pytest.mark.slow
def test_run_all_nests_outputs(tmp_path):
    assert main(["run", "all", "--out", str(tmp_path), "--quick"]) == 0
    for name, exp in experiments.REGISTRY.items():
        if exp.in_all:
            assert list((tmp_path / name).glob("*.nc")), name
        else:  # the fair benchmark runs on its own
            assert not (tmp_path / name).exists(), name
    assert {n for n, e in experiments.REGISTRY.items() if not e.in_all} == {"benchmark", "benchmark-case"}
