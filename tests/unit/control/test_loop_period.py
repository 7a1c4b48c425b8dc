"""The controller period has one owner (issue 15): LoopSettings.ts. Controllers left at ts=None take it, one built
for another period is refused, wherever the loop is built, and the defaults are one constant."""

import dataclasses

import numpy as np
import pytest

import stickslip as ss
from stickslip import ParameterError
from stickslip.control import design, sampling
from stickslip.control.closed_loop import ClosedLoop
from stickslip.control.design import default_design, make_identifiers
from stickslip.robot.plant import PLANT_DT

P = ss.RobotParams()


def _fixed(ts=None):
    """The hand-designed fixed PIDs of both loops, built for ``ts`` (None: the loop's period)."""
    return (
        ss.FixedPID(ss.FixedPIDConfig(*design.HAND_T, ts=ts)),
        ss.FixedPID(ss.FixedPIDConfig(*design.HAND_R, ts=ts)),
    )


def test_one_default_period_and_one_plant_step():
    assert sampling.TS == 0.01
    assert ss.LoopSettings().ts == sampling.TS and design.TS is sampling.TS
    assert default_design().ts == sampling.TS and default_design().neural_t.ts == sampling.TS
    assert ss.LoopSettings().dt == PLANT_DT
    cfg = ss.NeuralPIDConfig(kp_max=1.0, ki_max=1.0, kd_max=1.0)
    assert cfg.ts is None and ss.FixedPIDConfig(1.0, 0.0, 0.0).ts is None  # not a period of their own
    assert ss.NeuralPID(cfg).ts == sampling.TS  # on its own: the default


def test_a_contradicting_controller_is_refused_naming_both_periods():
    ct, cr = _fixed(ts=0.01)
    msg = (
        r"controller_r was built for ts = 0.01 s but the loop runs at LoopSettings.ts = 0.02 s; allowed: a "
        r"controller built for ts = 0.02 s, or with ts = None \(it then takes the loop's\)"
    )
    with pytest.raises(ParameterError, match=msg):
        ss.run_closed_loop(P, 0.01, 0.0, _fixed(ts=0.02)[0], cr, *make_identifiers(default_design()),
                           ss.LoopSettings(ts=0.02), t_end=1.0)  # fmt: skip
    # ClosedLoop.start (the replays' entry) applies the same rule: it used to run such a loop silently
    with pytest.raises(ParameterError, match=r"controller_t was built for ts = 0.01 s but the loop runs at "
                                             r"LoopSettings.ts = 0.02 s"):  # fmt: skip
        ClosedLoop.start(P, np.zeros(5), np.zeros(5), (ct, cr), make_identifiers(default_design()),
                         ss.LoopSettings(ts=0.02))  # fmt: skip


def test_controllers_without_a_period_take_the_loops_bit_for_bit():
    d = default_design(ts=0.02)
    settings = ss.LoopSettings(ts=0.02)
    explicit = ss.run_closed_loop(P, 0.01, 0.05, *_fixed(ts=0.02), *make_identifiers(d), settings, t_end=1.0)
    loops = ss.run_closed_loop(P, 0.01, 0.05, *_fixed(), *make_identifiers(d), settings, t_end=1.0)
    for name in ("x", "u_t", "u_r", "V_e", "Ki_t"):
        assert np.array_equal(explicit[name], loops[name]), name
    # the neural design's configs without their ts: the same run as the design's at its period
    n_t = dataclasses.replace(d.neural_t, ts=None)
    n_r = dataclasses.replace(d.neural_r, ts=None)
    a = ss.run_closed_loop(P, 0.01, 0.0, ss.NeuralPID(d.neural_t), ss.NeuralPID(d.neural_r), *make_identifiers(d),
                           settings, t_end=0.5)  # fmt: skip
    b = ss.run_closed_loop(P, 0.01, 0.0, ss.NeuralPID(n_t), ss.NeuralPID(n_r), *make_identifiers(d), settings,
                           t_end=0.5)  # fmt: skip
    assert np.array_equal(a.Kp_t, b.Kp_t) and np.array_equal(a.x, b.x)


def test_a_pid_on_its_own_keeps_its_own_period_after_a_loop():
    pid = ss.FixedPID(ss.FixedPIDConfig(0.0, 1.0, 0.0))
    block = pid.block(0.02, "pid")
    assert block.cfg[0] == 0.02 and pid.ts == sampling.TS  # the loop's period in the loop's block only
    pid.control(2.0)
    assert pid.state.mem[1] == 2.0 * sampling.TS  # Σe = e T_c at 10 ms
    own = ss.FixedPID(ss.FixedPIDConfig(0.0, 1.0, 0.0, ts=0.1))
    own.control(2.0)
    assert own.state.mem[1] == pytest.approx(0.2) and own.ts == 0.1


def test_the_rule_accepts_rounding_and_uses_the_loops_value():
    assert sampling.pid_period("c", None) == sampling.TS
    assert sampling.pid_period("c", 0.005) == 0.005
    assert sampling.pid_period("c", None, 0.02) == 0.02
    assert sampling.pid_period("c", 0.1 * 0.1, 0.01) == 0.01  # 0.010000000000000002: the same period
    with pytest.raises(ParameterError, match=r"c was built for ts = 0.0101 s but the loop runs at "):
        sampling.pid_period("c", 0.0101, 0.01)


def test_a_controller_config_refuses_a_bad_period():
    with pytest.raises(ParameterError, match=r"FixedPIDConfig.ts = -0.01 is out of range"):
        ss.FixedPIDConfig(1.0, 0.0, 0.0, ts=-0.01)
    with pytest.raises(ParameterError, match=r"NeuralPIDConfig.ts = 0.0 is out of range"):
        ss.NeuralPIDConfig(kp_max=1.0, ki_max=1.0, kd_max=1.0, ts=0.0)
