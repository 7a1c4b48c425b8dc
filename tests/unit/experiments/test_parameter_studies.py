"""The paper's parameter studies (§5): what they refuse before any work (the runs are in
tests/integration/experiments/test_parameter_studies.py)."""

import pytest

from stickslip import RobotParams, experiments
from stickslip.cli.main import main
from stickslip.common.validation import ParameterError
from stickslip.experiments.parameter_studies import STUDIES

NEW = ("mass", "actuator-location", "base-length", "eccentric-mass", "eccentric-radius")


@pytest.mark.parametrize("name", NEW)
def test_a_set_of_a_swept_field_is_refused(name):
    exp = experiments.get(name)
    for field in STUDIES[name].fields:
        value = getattr(RobotParams(), field) * 1.1
        with pytest.raises(ParameterError, match=f"--set {field}=.*experiment {name} sweeps .* cannot honour it"):
            exp.check(RobotParams().replace(**{field: value}), exp.parse_options({}), overridden=(field,))


def test_motor_lag_is_refused_with_phase_maps_and_honoured_without():
    exp = experiments.get("mass")
    lagging = RobotParams(tau_m=0.03)
    with pytest.raises(ParameterError, match=r"--set tau_m=0\.03: experiment mass computes phase maps"):
        exp.check(lagging, exp.parse_options({}), overridden=("tau_m",))
    exp.check(lagging, exp.parse_options({"relations": "0"}), overridden=("tau_m",))
    with pytest.raises(ParameterError, match="option map_voltages = 'full' acts only on the phase maps"):
        exp.check(RobotParams(), exp.parse_options({"relations": "0", "map_voltages": "full"}))


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["base-length", "--set", "k=1e7"], "k = 1e7 makes the plant step dt = 1e-5 s unstable (limit 7.58e-6 s) "
                                            "at l = 0.08 of the sweep"),
        (["mass", "--opt", "relations=3"], "option relations = 3 is out of range"),
        (["mass", "--opt", "map_voltages=all"], "option map_voltages = 'all'; allowed: coarse, full"),
        (["eccentric-mass", "--set", "m_d=1e-3"], "experiment eccentric-mass sweeps m_ecc over 0.00045 ... "),
    ],
)  # fmt: skip
def test_study_inputs_are_refused_in_one_line(tmp_path, capsys, argv, message):
    assert main(["run", *argv, "--out", str(tmp_path)]) == 2
    err = capsys.readouterr().err.strip()
    assert message in err and len(err.splitlines()) == 1
    assert not list(tmp_path.iterdir())


def test_a_stiff_leg_the_k_study_accepts_is_checked_on_every_base_length():
    """k = 1e7 N/m is stable at Table 1's l (limit 1.52e-5 s) but not at l = 80 mm (the yaw mode sqrt(k l^2/I)
    is the fastest): friction takes it, base-length refuses it."""
    p = RobotParams(k=1e7)
    experiments.get("friction").check(p, {"duration": 2.0, "record_interval": 2e-4, "relations": 0,
                                           "map_voltages": "coarse"}, overridden=("k",))  # fmt: skip
    base = experiments.get("base-length")
    with pytest.raises(ParameterError, match=r"at l = 0\.08 of the sweep"):
        base.check(p, base.parse_options({}), overridden=("k",))
