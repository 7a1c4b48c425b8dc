"""Tracking metrics on signals whose values are known by hand."""

import math

import numpy as np
import pytest

from stickslip.control.metrics import METRICS, tracking_metrics
from tests.helpers import T, closed_loop_log


def test_first_order_step_response():
    y = 1.0 - np.exp(-T / 0.5)
    m = tracking_metrics(T, np.ones_like(T), y, u=np.full_like(T, 2.0), saturated=(T < 1.0).astype(float))
    assert list(m) == list(METRICS)
    assert m["iae"] == pytest.approx(0.5, rel=0.02)  # ∫ e^{-t/τ} dt = τ
    assert m["ise"] == pytest.approx(0.25, rel=0.02)
    assert m["settling_time"] == pytest.approx(-0.5 * math.log(0.02), abs=0.011)  # 1.956 s
    assert m["overshoot"] == 0.0
    assert m["steady_state_error"] == pytest.approx(np.mean(np.exp(-T[900:] / 0.5)))
    assert m["effort"] == pytest.approx(4.0 * T[-1])
    assert m["saturated_fraction"] == pytest.approx(0.1)


def test_overshoot_and_no_settling():
    y = 1.0 + 0.3 * np.sin(2 * np.pi * T)  # oscillates forever around the reference
    m = tracking_metrics(T, np.ones_like(T), np.where(T < 0.01, 0.0, y), np.zeros_like(T), np.zeros_like(T))
    assert m["overshoot"] == pytest.approx(0.3, rel=0.01)
    assert math.isnan(m["settling_time"])


def test_staircase_settling_is_measured_from_the_last_step():
    r = np.where(T < 5.0, 1.0, 2.0)
    y = np.where(T < 5.0, 1.0, 2.0 - np.exp(-(T - 5.0) / 0.2))
    m = tracking_metrics(T, r, y, np.zeros_like(T), np.zeros_like(T))
    assert m["settling_time"] == pytest.approx(-0.2 * math.log(0.02), abs=0.011)


def test_no_step_means_no_settling_time():
    m = tracking_metrics(T, np.zeros_like(T), np.zeros_like(T), np.zeros_like(T), np.zeros_like(T))
    assert math.isnan(m["settling_time"]) and math.isnan(m["overshoot"]) and m["iae"] == 0.0
    m = tracking_metrics(T, np.sin(T), np.sin(T), np.zeros_like(T), np.zeros_like(T))  # tracking, no step
    assert math.isnan(m["settling_time"])


def test_window_from():
    y = np.zeros_like(T)
    m = tracking_metrics(T, np.ones_like(T), y, np.zeros_like(T), np.zeros_like(T), t_from=5.0)
    assert m["iae"] == pytest.approx(5.0, rel=0.01)


def test_stall_time_counts_motors_running_robot_still_error_outside_band():
    from stickslip.control.metrics import run_metrics, stall_time

    running = np.full_like(T, 150.0)
    stuck = closed_loop_log(e_t=np.full_like(T, 1e-3), w_e=running, w_d=running)
    assert stall_time(stuck) == pytest.approx(10.0)
    moving = closed_loop_log(e_t=np.full_like(T, 1e-3), w_e=running, w_d=running, X_m=1e-3 * T)  # 1 mm/s
    assert stall_time(moving) == 0.0
    off = closed_loop_log(e_t=np.full_like(T, 1e-3))  # motors off: idle, not a stall
    assert stall_time(off) == 0.0
    inside = closed_loop_log(e_t=np.full_like(T, 1e-4), w_e=running, w_d=running)  # inside the 0.2 mm band
    assert stall_time(inside) == 0.0
    late = closed_loop_log(e_t=np.where(T >= 8.0, 1e-3, 0.0), w_e=running, w_d=running)
    assert stall_time(late) == pytest.approx(2.0, abs=0.011)  # the run's end window is still whole
    assert run_metrics(stuck)["motor_effort"] == 0.0


def test_arrival_and_gain_variation():
    from stickslip.control.metrics import loop_metrics

    e = np.exp(-T)  # inside 0.2 mm once e <= 2e-4: t = -ln(2e-4) = 8.52 s
    kp = np.where(T < 5.0, 100.0, 50.0)
    m = loop_metrics(closed_loop_log(e_t=e, x_d=e, Kp_t=kp))["translation"]
    assert m["arrival_time"] == pytest.approx(-math.log(2e-4), abs=0.011)
    assert m["iae_after_arrival"] == pytest.approx(math.exp(-8.52) - math.exp(-T[-1]), rel=0.05)
    assert m["gains_tv"] == pytest.approx(0.5)  # one step of half the largest Kp
    assert m["gain_jump_after_arrival"] == 0.0 and m["gains_tv_after_arrival"] == 0.0  # the step came before


def test_gain_changes_after_arrival_are_relative_to_the_gains_mean_after_it():
    from stickslip.control.metrics import loop_metrics

    e = np.where(T < 2.0, 1e-3, 0.0)  # arrives at t = 2 s (sample 200) and stays
    kp = np.where(T < 1.0, 10.0, 100.0)  # a change before arrival does not count
    kp = np.where(T >= 6.0, 110.0, kp)  # +10 at 6 s
    ki = np.where((T >= 4.0) & (T < 4.01), 60.0, 50.0)  # one spike: up 10 and back
    m = loop_metrics(closed_loop_log(e_t=e, x_d=e, Kp_t=kp, Ki_t=ki))["translation"]
    kp_mean = np.mean(kp[200:])
    ki_mean = np.mean(ki[200:])
    assert m["gain_jump_after_arrival"] == pytest.approx(max(10.0 / kp_mean, 10.0 / ki_mean))
    assert m["gains_tv_after_arrival"] == pytest.approx(10.0 / kp_mean + 20.0 / ki_mean)
    never = loop_metrics(closed_loop_log(e_t=np.full_like(T, 1e-3), Kp_t=kp))["translation"]
    assert math.isnan(never["gain_jump_after_arrival"]) and math.isnan(never["gains_tv_after_arrival"])
    fixed = loop_metrics(closed_loop_log(e_t=e, Kp_t=np.full_like(T, 100.0)))["rotation"]  # Kd 0 throughout
    assert fixed["gain_jump_after_arrival"] == 0.0


def test_the_progress_along_a_path_that_doubles_back_reaches_its_end() -> None:
    import numpy as np

    from stickslip.control.guidance import Path
    from stickslip.control.metrics import path_progress

    path = Path(((0.0, 0.0), (0.01, 0.0), (0.0, 0.0)))
    x = np.r_[np.linspace(0.0, 0.0098, 50), np.linspace(0.0098, 0.0, 50)]  # turns back 0.2 mm short of the vertex
    s = path_progress(path, x, np.zeros_like(x))
    assert s[49] < 0.01 and s[-1] > 0.0195
