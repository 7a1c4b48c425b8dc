"""The min-time controller on the identified map (issue 16, item 4), and the loop gain kept as the speed is
followed."""

from __future__ import annotations

import numpy as np
import pytest

from stickslip.common.validation import ParameterError
from stickslip.control.allocation import Mixer
from stickslip.control.closed_loop import ClosedLoop
from stickslip.control.design import F_NOMINAL, HAND_T, default_design, make_identifiers
from stickslip.control.map_learning import MapLearning, speed_scale
from stickslip.control.min_time import MIN_TIME_LEARNING, MinTimeConfig, min_time_pair, min_time_settings
from stickslip.robot.params import RobotParams
from stickslip.studies import protocol as bm

NOMINAL = RobotParams()
FAST = NOMINAL.replace(mu=0.162, k=3.86e4, M=5.9e-3)  # 3.5x the nominal top speed (issue 16's example)


def test_the_law_asks_the_designed_speed_for_an_error() -> None:
    c = MinTimeConfig(t_brake=0.1)
    assert c.kp == pytest.approx(3.0 / (F_NOMINAL * 0.1))
    assert MinTimeConfig().kp == pytest.approx(4000.0)  # the default: chosen on the nominal robot
    trans, rot = min_time_pair(c, ts=0.01)
    assert trans.config.kp == pytest.approx(c.kp) and trans.config.ki == 0.0 and trans.config.kd == 0.0
    assert not trans.adaptive and not rot.adaptive


def test_the_controller_sees_the_error_over_the_identified_speed_scale() -> None:
    """``keep_loop_gain``: u = K e / ρ at every sample, ρ the scale identified up to that sample."""
    settings = min_time_settings(bm.settings_for(bm.nominal_map(NOMINAL), NOMINAL))
    x_d = bm._reference(8.0, settings.ts)
    run = ClosedLoop.start(FAST, x_d, np.zeros_like(x_d), min_time_pair(ts=settings.ts),
                           make_identifiers(default_design()), settings)  # fmt: skip
    checked = 0
    for k in (200, 500, 790):
        assert run.run(k) == 0
        rho = speed_scale(run.blocks["alloc"])
        assert run.run(k + 1) == 0
        res = run.result()
        u, e = res["u_t"][k], res["e_t"][k]
        assert u == pytest.approx(np.clip(MinTimeConfig().kp * e / rho, -3.0, 3.0), rel=1e-9, abs=1e-12)
        checked += rho > 1.5  # the fast robot's speed has been identified by the end
    assert checked >= 1


def test_min_time_beats_the_hand_pid_on_a_fast_robot_it_was_not_designed_on() -> None:
    settings = bm.settings_for(bm.nominal_map(NOMINAL), NOMINAL)
    bound, _ = bm.limit_score(0, FAST)
    mt = bm.run_condition(0, FAST, min_time_pair(ts=settings.ts), default_design(), min_time_settings(settings))
    hand = bm.run_condition(0, FAST, bm.fixed_pair(HAND_T), default_design(), settings)
    assert not mt.diverged and bound <= mt.iae < 0.25 * hand.iae  # measured 4.5x its limit against 40x


def test_min_time_refusals() -> None:
    with pytest.raises(ParameterError, match=r"MinTimeConfig\.t_brake"):
        MinTimeConfig(t_brake=0.0)
    with pytest.raises(ParameterError, match=r"MinTimeConfig\.reach"):
        MinTimeConfig(reach=float("nan"))
    with pytest.raises(ParameterError, match=r"MinTimeConfig\.u_limit"):
        MinTimeConfig(u_limit=5.0)
    settings = bm.settings_for(bm.nominal_map(NOMINAL), NOMINAL)
    with pytest.raises(ParameterError, match="allocates through the phase map; got allocation Mixer"):
        min_time_settings(type(settings)(ts=settings.ts, allocation=Mixer()))
    with pytest.raises(ParameterError, match=r"keep_loop_gain = True needs follow_speed = True"):
        MapLearning(keep_loop_gain=True)
    with pytest.raises(ParameterError, match=r"MapLearning\.keep_loop_gain = 1; allowed: True or False"):
        MapLearning(follow_speed=True, keep_loop_gain=1)  # type: ignore[arg-type]
    assert MIN_TIME_LEARNING.follow_speed and MIN_TIME_LEARNING.keep_loop_gain


def _probes(robot: RobotParams, t_end: float,
            learning: MapLearning = MIN_TIME_LEARNING) -> tuple[list, ClosedLoop]:  # fmt: skip
    """The probes (sample, entry) of a min-time run on ``robot``, and the run."""
    settings = min_time_settings(bm.settings_for(bm.nominal_map(NOMINAL), NOMINAL), learning)
    x_d = bm._reference(t_end, settings.ts)
    run = ClosedLoop.start(robot, x_d, np.zeros_like(x_d), min_time_pair(ts=settings.ts),
                           make_identifiers(default_design()), settings)  # fmt: skip
    probes, last = [], -1
    for k in range(1, x_d.size + 1):
        assert run.run(k) == 0
        now = int(run.blocks["alloc"].mem[15])
        if now >= 0 and now != last:
            probes.append((k, now))
        last = now
    return probes, run


def test_exploration_finds_a_fast_robots_fast_family_on_its_first_move() -> None:
    probes, run = _probes(FAST, 1.0)
    a = run.blocks["alloc"]
    k, first = probes[0]
    assert k <= 2 and (a.table0[first, 0], a.table0[first, 1]) == (1.0, -1.0)  # the nominal map's slow +- family
    assert speed_scale(a) > 2.5  # found at 0.4 s: the robot is 3.5x the nominal one


def test_exploration_is_bounded_and_leaves_the_nominal_robots_map_alone() -> None:
    probes, run = _probes(NOMINAL, 20.0)
    a = run.blocks["alloc"]
    assert 1 <= len(probes) <= 6  # at most one per spin group and direction
    assert 0.9 < speed_scale(a) < 1.15
    off = MapLearning(model="fourier", settle=0.3, follow_speed=True, keep_loop_gain=True)
    assert _probes(NOMINAL, 5.0, off)[0] == []
    with pytest.raises(ParameterError, match=r"MapLearning\.explore = 1\.0 needs model = 'fourier'"):
        MapLearning(explore=1.0)
    with pytest.raises(ParameterError, match=r"MapLearning\.probe_time"):
        MapLearning(model="fourier", explore=1.0, probe_time=0.0)


def test_the_mirror_table_pairs_reversed_spins_and_the_mirror_learns_the_mirrored_rates() -> None:
    from stickslip.control.map_learning import _update_model, mirror_table

    learning = MapLearning(model="fourier", mirror=1.0, noise=0.05, drift=0.0)
    a = bm.PhaseAllocator(phase_map=bm.nominal_map(NOMINAL), learning=learning).block(NOMINAL, 3.0)
    m = mirror_table(a.table0)
    j = m[:, 0].astype(int)
    assert np.all(j >= 0) and np.array_equal(j[j], np.arange(j.size))  # an involution
    assert np.array_equal(a.table0[j, :2], -a.table0[:, :2]) and np.allclose(a.table0[j, 3:5], a.table0[:, 3:5])
    pp = (a.table0[:, 0] == 1.0) & (a.table0[:, 1] == 1.0)
    pm = (a.table0[:, 0] == 1.0) & (a.table0[:, 1] == -1.0)
    assert np.all(m[pp, 1:] == (1.0, -1.0)) and np.all(m[pm, 1:] == (-1.0, 1.0))  # read off the nominal map
    i = int(np.argmax(np.where(pm, a.table0[:, 5], -np.inf)))  # the best +- entry, measured 3x as fast
    before = a.table[j[i], 5]
    _update_model(a, i, 3.0 * a.table0[i, 5], a.table0[i, 6], 50.0, 0.01)
    assert a.table[i, 5] == pytest.approx(3.0 * a.table0[i, 5], rel=0.05)
    assert a.table[j[i], 5] == pytest.approx(-3.0 * a.table0[i, 5], rel=0.1) and before < 0.0
    assert a.stats[j[i], 0] == 0.0  # the mirror is informed, not visited
    with pytest.raises(ParameterError, match=r"MapLearning\.mirror = 1\.0 needs model = 'fourier'"):
        MapLearning(mirror=1.0)
