"""The python-control example (examples/python_control_pid.py) end to end in its short form."""

import importlib.util
import sys
import warnings

import pytest

pytest.importorskip("control")

from tests import helpers

EXAMPLE = helpers.SCRIPTS / "python_control_pid.py"


def test_example_runs_in_short_form_and_its_design_does_what_it_says():
    spec = importlib.util.spec_from_file_location("python_control_pid", EXAMPLE)
    mod = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = mod  # (dataclasses look their module up)
    try:
        spec.loader.exec_module(mod)
    finally:
        del sys.modules[spec.name]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)  # python-control's note on its margin method
        out = mod.main(["--quick", "--allocation", "phase"])
    r = out["phase"]
    assert r["phase_margin"] == pytest.approx(60.0, abs=0.01) and r["kp"] > 0 and r["ki"] > 0 and r["kd"] > 0
    # the designed PID reaches x_d in the short run and beats the hand design it never saw
    assert r["arrival_time"] < 5.0 and r["designed"] < r["hand"]
    # the linear loop predicts the closed loop's overshoot for a 0.5 mm step within 5 points (measured: 3.8 on
    # the quick run's coarse phase map, 17.4 % predicted against 13.6 %; 0.8 on the default map)
    assert abs(r["overshoot_0.5mm"] - r["overshoot_predicted"]) < 0.05
