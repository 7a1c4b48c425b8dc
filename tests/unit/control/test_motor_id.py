"""Online identification of the motors' lag and gain (stickslip.control.motor_id)."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from stickslip.control.closed_loop import ClosedLoop
from stickslip.control.design import default_design, make_identifiers
from stickslip.control.min_time import min_time_pair
from stickslip.control.motor_id import motor_estimates, motor_memory, motor_observe
from stickslip.robot.params import RobotParams
from stickslip.studies import protocol as bm


@pytest.mark.parametrize(("tau", "g_e", "g_d"), [(0.0, 1.0, 1.0), (0.03, 0.93, 0.95), (0.012, 1.07, 1.06)])
def test_a_first_order_lag_is_identified_from_its_samples(tau: float, g_e: float, g_d: float) -> None:
    ts = 0.01
    a = math.exp(-ts / tau) if tau > 0 else 0.0
    m = motor_memory()
    rng = np.random.default_rng(0)
    w = np.zeros(2)
    for _ in range(60):
        cmd = rng.uniform(-155.0, 155.0, 2)
        motor_observe(m, w[0], w[1], cmd[0], cmd[1], ts)
        w = a * w + (1.0 - a) * np.array([g_e, g_d]) * cmd  # the plant's motors over one period
    motor_observe(m, w[0], w[1], 0.0, 0.0, ts)
    t_hat, ge_hat, gd_hat = motor_estimates(m)
    assert t_hat == pytest.approx(tau, abs=1e-6) and ge_hat == pytest.approx(g_e) and gd_hat == pytest.approx(g_d)


def test_steady_speeds_teach_nothing_and_the_estimates_stay_at_their_start() -> None:
    m = motor_memory()
    for _ in range(50):
        motor_observe(m, 100.0, 100.0, 100.0, 100.0, 0.01)
    assert motor_estimates(m) == (0.0, 1.0, 1.0)


def test_the_allocator_learns_the_robots_motors_in_closed_loop() -> None:
    nominal = RobotParams()
    robot = dataclasses.replace(nominal, tau_m=0.035, motor_gain=0.93, mismatch=0.008)
    settings = bm.settings_for(bm.nominal_map(nominal), nominal)
    settings = dataclasses.replace(settings, allocation=dataclasses.replace(settings.allocation,
                                                                            identify_motors=True))  # fmt: skip
    x_d = bm._reference(1.0, settings.ts)
    run = ClosedLoop.start(robot, x_d, np.zeros_like(x_d), min_time_pair(ts=settings.ts),
                           make_identifiers(default_design()), settings)  # fmt: skip
    assert run.run() == 0
    tau, g_e, g_d = motor_estimates(run.blocks["alloc"].motor)
    assert tau == pytest.approx(0.035, rel=1e-3) and g_e == pytest.approx(0.93, rel=1e-3)
    assert g_d == pytest.approx(0.93 * 1.008, rel=1e-3)


def test_the_identified_design_identifies_in_adaptive_runs_only() -> None:
    from stickslip.control.design import IDENTIFIED_LEARNING, design_named, design_settings, make_controllers

    nominal = RobotParams()
    settings = bm.settings_for(bm.nominal_map(nominal), nominal)
    design = design_named("identified")
    mine = design_settings(design, settings, make_controllers(design, "neural")).allocation
    assert mine.identify_motors and mine.learning == IDENTIFIED_LEARNING
    fixed = design_settings(design, settings, bm.fixed_pair((600.0, 300.0, 50.0))).allocation
    assert not fixed.identify_motors and fixed.learning is None  # the fixed baselines keep the map as given
    assert design_settings(default_design(), settings, make_controllers(default_design(), "neural")) == settings
