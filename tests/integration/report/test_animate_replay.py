"""``stickslip animate``'s re-play of a real closed-loop run, bit for bit, through every plant input."""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path

import numpy as np
import pytest

from stickslip.cli.main import main
from stickslip.report.animate.replay import load_run, replay
from stickslip.robot.params import RobotParams

P = RobotParams()


@pytest.fixture(scope="module")
def result_dir(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A real closed-loop result, kept short: robust-mass (mass +30 % at half-time) for 0.3 s on the mixer, with
    motors that lag (5 ms) and differ (motor d 2 % faster), so that the re-play must follow every plant input."""
    out = tmp_path_factory.mktemp("animate") / "robust-mass"
    opts = ["--opt", "t_end=0.3", "--opt", "tune_evals=1", "--opt", "allocation=mixer"]
    code = main(["run", "robust-mass", "--quick", *opts, "--set", "tau_m=0.005", "--set", "mismatch=0.02", "--out",
                 str(out)])  # fmt: skip
    assert code == 0
    return out


def test_replay_reproduces_the_log(result_dir: Path) -> None:
    for controller in ("neural", "fixed"):
        run = load_run(result_dir, controller)
        assert run.params_after is not None and run.k_change == 15 and run.n == 30
        assert math.isclose(run.params_after.M, 1.3 * run.params.M) and run.params.tau_m == 0.005
        rp = replay(run, np.arange(1, 31) * 0.01)
        moved = np.ptp(run.signals["X"])
        assert moved > 1e-5  # the robot moved, so the comparison means something
        assert rp.max_deviation == 0.0 and rp.max_deviation_phi == 0.0  # same build, same step: bit for bit
        assert np.allclose(rp.column("X")[:-1], run.signals["X"][1:], rtol=0, atol=0)
        # the change of robot matters: re-played without it, the trajectory departs after t_change
        rp_wrong = replay(dataclasses.replace(run, params_after=None, k_change=run.n + 1), np.arange(1, 31) * 0.01)
        assert rp_wrong.max_deviation > 1e-9
