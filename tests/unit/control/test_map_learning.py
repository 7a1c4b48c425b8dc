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
