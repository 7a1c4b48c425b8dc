"""Online learning of the phase allocator's map (issue 9, item 3)."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from stickslip.common.validation import ParameterError
from stickslip.control.closed_loop import ClosedLoop
from stickslip.control.design import design_named, design_settings, make_controllers, make_identifiers
from stickslip.control.map_learning import MapLearning, block_reach, visited_entries
from stickslip.robot.maps import batch_rates
from stickslip.robot.params import RobotParams
from stickslip.studies import protocol as bm

NOMINAL = RobotParams()


def _run(robot: RobotParams, design_name: str, t_end: float = bm.TEST_T_END) -> ClosedLoop:
    """The benchmark's held-out staircase on ``robot`` with the nominal map (the fair benchmark's allocation)."""
    settings = bm.settings_for(bm.nominal_map(NOMINAL), NOMINAL)
    design = design_named(design_name, seed=0, ts=settings.ts)
    pair = make_controllers(design, "neural")
    settings = design_settings(design, settings, pair)
    x_d = bm._reference(t_end, settings.ts)
    run = ClosedLoop.start(robot, x_d, np.zeros_like(x_d), pair, make_identifiers(design), settings)
    assert run.run() == 0
    return run


def _true_rates(robot: RobotParams, rows: np.ndarray, f_top: float, r_top: float) -> np.ndarray:
    """The robot's own steady (forward, yaw) of table rows, in fractions of the nominal reach (map timing)."""
    omegas = np.column_stack([rows[:, 0] * rows[:, 2], rows[:, 1] * rows[:, 2]])
    phases = np.column_stack([np.zeros(len(rows)), rows[:, 4]])
    ideal = dataclasses.replace(robot, tau_m=0.0, mismatch=0.0)
    out = batch_rates(ideal, omegas, phases, 0.3, np.full(len(rows), 0.5))
    return np.column_stack([out[:, 0] / f_top, out[:, 2] / r_top])


def test_map_learning_reduces_the_map_error_on_a_slippery_robot() -> None:
    robot = dataclasses.replace(NOMINAL, mu=0.16)
    a = _run(robot, "map-learning").blocks["alloc"]
    vis = visited_entries(a, 20)
    assert len(vis) >= 3
    true = _true_rates(robot, a.table0[vis], *block_reach(a))
    err_map = np.hypot(*(a.table0[vis][:, 5:7] - true).T)
    err_learned = np.hypot(*(a.table[vis][:, 5:7] - true).T)
    # The nominal map is far off on this robot; learning must at least halve the mean error on the entries used.
    assert np.mean(err_learned) < 0.5 * np.mean(err_map)


def test_map_learning_keeps_a_right_map_on_the_nominal_robot() -> None:
    a = _run(NOMINAL, "map-learning").blocks["alloc"]
    vis = visited_entries(a, 50)
    assert vis
    err = np.hypot(*(a.table[vis][:, 5:7] - a.table0[vis][:, 5:7]).T)  # the map is this robot's own
    assert np.max(err) < 0.1


def test_learning_off_leaves_the_table_alone_and_fixed_baselines_do_not_learn() -> None:
    a = _run(dataclasses.replace(NOMINAL, mu=0.2), "neural", t_end=3.0).blocks["alloc"]
    assert np.array_equal(a.table, a.table0) and not a.stats.any()
    settings = bm.settings_for(bm.nominal_map(NOMINAL), NOMINAL)
    design = design_named("map-learning")
    assert design_settings(design, settings, bm.fixed_pair((600.0, 300.0, 50.0))) is settings
    assert design_settings(design, settings, make_controllers(design, "neural")).allocation.learning is not None


def test_map_learning_refusals() -> None:
    with pytest.raises(ParameterError, match=r"MapLearning\.rate"):
        MapLearning(rate=0.0)
    with pytest.raises(ParameterError, match=r"MapLearning\.settle"):
        MapLearning(settle=-1.0)
    with pytest.raises(ParameterError, match=r"PhaseAllocator\.learning"):
        bm.PhaseAllocator(learning="on")  # type: ignore[arg-type]


def test_a_copied_loop_learns_on_exactly_as_the_original() -> None:
    settings = bm.settings_for(bm.nominal_map(NOMINAL), NOMINAL)
    design = design_named("map-learning", seed=0, ts=settings.ts)
    pair = make_controllers(design, "neural")
    settings = design_settings(design, settings, pair)
    x_d = bm._reference(4.0, settings.ts)
    robot = dataclasses.replace(NOMINAL, mu=0.18)
    run = ClosedLoop.start(robot, x_d, np.zeros_like(x_d), pair, make_identifiers(design), settings)
    assert run.run(200) == 0
    other = run.copy()
    assert run.run() == 0 and other.run() == 0
    a, b = run.blocks["alloc"], other.blocks["alloc"]
    assert a.stats.any() and np.array_equal(a.table, b.table) and np.array_equal(a.stats, b.stats)
    assert np.array_equal(run.log, other.log, equal_nan=True)


def _model_block(**learning: object):  # type: ignore[no-untyped-def]
    alloc = bm.PhaseAllocator(phase_map=bm.nominal_map(NOMINAL), learning=MapLearning(model="fourier", **learning))
    return alloc.block(NOMINAL, 3.0)


def test_the_map_model_learns_a_smooth_correction_from_a_few_entries_and_predicts_the_rest() -> None:
    from stickslip.control.map_learning import N_BASIS, _family, _update_model

    a = _model_block(noise=0.05, drift=0.0)
    rng = np.random.default_rng(0)
    true = np.zeros((4, 2, N_BASIS))
    true[:, :, 0] = 0.5  # 1.5 × the nominal rates
    true[:, :, 1:6] = rng.normal(0.0, 0.3, (4, 2, 5))  # and a smooth correction in ψ and |V|

    def rates(j: int) -> tuple[float, float]:
        fam = _family(a.table0[j, 0], a.table0[j, 1])
        return tuple(a.table0[j, 5 + q] * (1 + true[fam, q, 0]) + a.basis[j] @ true[fam, q, 1:] for q in (0, 1))

    assert a.table.shape[0] == 4 * 5 * 48  # every entry: the model may find motion where the nominal map has none
    measured = rng.choice(a.table.shape[0], 120, replace=False)  # an eighth of the entries, ~30 per spin family
    for j in measured:
        _update_model(a, j, *rates(j), 50.0, 0.01)
    want = np.array([rates(j) for j in range(a.table.shape[0])])
    unseen = np.setdiff1d(np.arange(a.table.shape[0]), measured)
    err = np.abs(a.table[unseen, 5:7] - want[unseen])
    err_before = np.abs(a.table0[unseen, 5:7] - want[unseen])
    assert np.max(err) < 0.05 < 0.5 * np.mean(err_before)
    assert np.array_equal(np.flatnonzero(a.stats[:, 0]), np.sort(measured))


def test_the_speed_scale_follows_the_fastest_rate_the_map_gives_within_its_bound() -> None:
    from stickslip.control.map_learning import _update_model, speed_scale

    a = _model_block(follow_speed=True, max_speed_scale=2.5, noise=0.01)
    assert speed_scale(a) == 1.0
    top = int(np.argmax(np.abs(a.table0[:, 5])))
    _update_model(a, top, 2.0 * a.table0[top, 5], a.table0[top, 6], 50.0, 0.01)  # the best entry twice as fast
    assert speed_scale(a) == pytest.approx(np.max(np.abs(a.table[:, 5]))) and 1.8 < speed_scale(a) <= 2.5
    for _ in range(30):
        _update_model(a, top, 9.0 * a.table0[top, 5], a.table0[top, 6], 50.0, 0.01)
    assert speed_scale(a) == 2.5  # the bound
    off = _model_block(noise=0.01)
    _update_model(off, top, 2.0 * off.table0[top, 5], off.table0[top, 6], 50.0, 0.01)
    assert speed_scale(off) == 1.0  # not followed unless asked


def test_the_map_model_keeps_the_nominal_robots_map() -> None:
    settings = bm.settings_for(bm.nominal_map(NOMINAL), NOMINAL)
    learning = MapLearning(model="fourier", settle=0.3)
    design = dataclasses.replace(design_named("map-learning"), map_learning=learning)
    pair = make_controllers(design, "neural")
    settings = design_settings(design, settings, pair)
    x_d = bm._reference(bm.TEST_T_END, settings.ts)
    run = ClosedLoop.start(NOMINAL, x_d, np.zeros_like(x_d), pair, make_identifiers(design), settings)
    assert run.run() == 0
    a = run.blocks["alloc"]
    assert visited_entries(a, 30)
    assert np.max(np.abs(a.table[:, 5:7] - a.table0[:, 5:7])) < 0.15  # every entry, visited or not


def test_map_model_refusals() -> None:
    with pytest.raises(ParameterError, match=r"MapLearning\.model = 'gp'; allowed: 'entries', 'fourier'"):
        MapLearning(model="gp")
    with pytest.raises(ParameterError, match=r"MapLearning\.noise"):
        MapLearning(noise=0.0)
    with pytest.raises(ParameterError, match=r"MapLearning\.follow_speed = 'yes'"):
        MapLearning(follow_speed="yes")  # type: ignore[arg-type]
    with pytest.raises(ParameterError, match=r"MapLearning\.max_speed_scale"):
        MapLearning(max_speed_scale=0.5)
    with pytest.raises(ParameterError, match=r"MapLearning\.drift"):
        MapLearning(drift=float("nan"))
