"""The robot's closed loop (Fig. 11): the issue's targets, determinism, blocks against their Python twins,
divergence handling, settings checks."""

import dataclasses

import numpy as np
import pytest

from stickslip import Mixer, ParameterError, PhaseAllocator, Primitives, RobotParams
from stickslip.control.allocation import allocate
from stickslip.control.closed_loop import ClosedLoop, LoopSettings, run_closed_loop
from stickslip.control.controller import FixedPID, FixedPIDConfig, NeuralPID
from stickslip.control.design import default_design, make_controllers, make_identifiers
from stickslip.control.identifier import NeuralIdentifier
from stickslip.control.kernel import COL, LOG_COLUMNS, SIGNALS, plant_advance
from stickslip.control.measurement import X_BODY, filter_output
from stickslip.control.metrics import loop_metrics
from stickslip.control.siso import LoopDivergedError, run_siso
from stickslip.studies.scenarios import SCENARIOS, run_once, scenario_settings

P = RobotParams()


def scenario_run(name, kind="neural", t_end=None, params=P, seed=0, **settings_kw):
    sc = SCENARIOS[name]
    design = default_design(seed=seed)
    pp = sc.plant(params)
    path = None if sc.path is None else sc.path({})
    return run_once(sc, pp, scenario_settings(sc, pp, design.ts, **settings_kw), design,
                    make_controllers(design, kind), sc.t_end if t_end is None else t_end, path=path)  # fmt: skip


def test_translate_targets_with_the_phase_allocation():
    """Issue targets: inside 0.2 mm by 4.0 s and stays, steady-state error <= 20 um, IAE <= 40 mm s, no stall."""
    r = scenario_run("translate")
    m = loop_metrics(r)
    assert m["translation"]["arrival_time"] <= 4.0
    assert np.max(np.abs(r.e_t[r.t >= 4.0])) <= 0.2e-3
    assert m["translation"]["steady_state_error"] <= 20e-6
    assert m["translation"]["iae"] <= 0.040
    assert m["run"]["stall_time"] == 0.0


def test_same_seed_identical_log_other_seed_differs():
    a = scenario_run("track-staircase", t_end=6.0, seed=3)
    b = scenario_run("track-staircase", t_end=6.0, seed=3)
    c = scenario_run("track-staircase", t_end=6.0, seed=4)
    assert np.array_equal(a.x, b.x) and np.array_equal(a.Kp_t, b.Kp_t)
    assert not np.array_equal(a.x, c.x)


def test_a_run_in_chunks_equals_one_call(monkeypatch):
    whole = scenario_run("track-staircase", t_end=3.0)
    monkeypatch.setattr("stickslip.control.closed_loop.CHUNK_STEPS", 7000)  # 7 samples a call
    chunked = scenario_run("track-staircase", t_end=3.0)
    for name in LOG_COLUMNS:
        assert np.array_equal(whole[name], chunked[name], equal_nan=True), name


def test_the_mixer_does_not_rotate_the_robot_at_table1():
    """plant.md T8: V_e = V_d at the relation 0 stays below the yaw slip threshold (the old `rotate`)."""
    r = scenario_run("rotate", t_end=10.0, allocation="mixer", deadzone=0.0)
    assert np.all(np.abs(r.V_e[10:]) == 3.0) and np.array_equal(r.V_e, r.V_d)
    assert np.max(np.abs(r.phi)) < 1e-3
    assert loop_metrics(r)["run"]["stall_time"] > 9.0  # motors at full speed, robot still: a stall


def test_the_blocks_agree_with_their_python_twin():
    """run_siso on a plant made of the same allocation, plant and filter blocks gives the kernel's run with the
    rotation loop off, bit for bit."""
    d = default_design()
    settings = LoopSettings(ts=d.ts)
    n = 150
    off = FixedPIDConfig(0.0, 0.0, 0.0, ts=d.ts)
    kernel = run_closed_loop(P, 0.01, 0.0, NeuralPID(d.neural_t), FixedPID(off), *make_identifiers(d), settings,
                             t_end=n * d.ts)  # fmt: skip
    loop = ClosedLoop.start(P, np.zeros(n), np.zeros(n), (NeuralPID(d.neural_t), FixedPID(off)),
                            make_identifiers(d), settings)  # fmt: skip
    b = loop.blocks

    def plant(u: float) -> float:
        v_e, v_d = allocate(b["alloc"], u, 0.0, 3.0, 3.0, b["encoder"], d.ts)
        plant_advance(b["plant"], b["plant"].p_before, b["filter"], b["encoder"], v_e, v_d)
        return float(filter_output(b["filter"], X_BODY))

    twin = run_siso(plant, np.full(n, 0.01), NeuralPID(d.neural_t), NeuralIdentifier(d.ident_t))
    assert np.array_equal(twin.y, kernel.x)
    assert np.array_equal(twin.u, kernel.u_t) and np.array_equal(twin.kp, kernel.Kp_t)
    assert np.max(kernel.x) > 1e-3  # it moved


def test_logs_every_signal_at_the_controller_rate_with_units_from_one_table():
    r = scenario_run("translate", t_end=1.0)
    assert r.n == 100 and np.allclose(np.diff(r.t), 0.01)
    for name in ("x_d", "x", "e_t", "u_t", "V_e", "V_d", "Kp_t", "Ki_t", "Kd_t", "J_t", "y_hat_t", "phi", "J_r"):
        assert np.all(np.isfinite(r[name])), name
    assert np.all(np.abs(r.V_e) <= 3.0) and np.all(np.abs(r.V_d) <= 3.0)
    ds = r.to_dataset()
    assert set(ds.data_vars) | {"t"} == set(SIGNALS)
    for name, (unit, description) in SIGNALS.items():
        if name != "t":
            assert ds[name].attrs == {"units": unit, "long_name": description}
    assert COL.x == LOG_COLUMNS.index("x")


def test_mixer_without_deadzone_inverse_sends_the_controller_output():
    pid = FixedPID(FixedPIDConfig(100.0, 0.0, 0.0, ts=0.01))
    rot = FixedPID(FixedPIDConfig(1.0, 0.0, 0.0, ts=0.01))
    d = default_design()
    r = run_closed_loop(P, 0.01, 0.0, pid, rot, NeuralIdentifier(d.ident_t), NeuralIdentifier(d.ident_r),
                        LoopSettings(ts=0.01, allocation=Mixer()), t_end=0.5)  # fmt: skip
    assert np.allclose(r.u_t, 100.0 * r.e_t) and np.array_equal(r.V_e, r.u_t) and np.array_equal(r.V_d, -r.u_t)


def test_a_controller_built_for_another_period_is_rejected():
    d = default_design()
    ct, cr = make_controllers(d, "fixed")
    with pytest.raises(ParameterError, match=r"controller_t was built for ts = 0.01 s but the loop runs at "
                                             r"LoopSettings.ts = 0.02 s"):  # fmt: skip
        run_closed_loop(P, 0.01, 0.0, ct, cr, *make_identifiers(d), LoopSettings(ts=0.02), t_end=1.0)


def test_diverging_identifier_stops_the_run_names_block_and_keeps_log():
    d = default_design()
    bad = NeuralIdentifier(dataclasses.replace(d.ident_t, eta=1e12))
    ct, cr = make_controllers(d, "neural")
    with pytest.raises(LoopDivergedError, match=r"non-finite J_t from the translation identifier at t = ") as err:
        run_closed_loop(P, 0.02, 0.0, ct, cr, bad, NeuralIdentifier(d.ident_r), LoopSettings(), t_end=5.0)
    partial = err.value.partial
    assert 0 < partial.n < 500 and np.all(np.isfinite(partial.x))
    assert err.value.time == pytest.approx(partial.n * 0.01)


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"ts": 1.5e-5}, "whole multiple of dt"),
        ({"allocation": "magic"}, "LoopSettings.allocation = 'magic' is not a valid allocation"),
        ({"v_limit": 4.0}, "LoopSettings.v_limit = 4.0 is out of range"),
    ],
)
def test_loop_settings_validation(kwargs, match):
    with pytest.raises(ParameterError, match=match):
        LoopSettings(**kwargs)


@pytest.mark.parametrize(
    ("make", "match"),
    [
        (lambda: Mixer(3.0), "Mixer.deadzone_inverse = 3.0 is out of range"),
        (lambda: Primitives(dwell=0), "Primitives.dwell = 0 is out of range"),
        (lambda: PhaseAllocator(max_speed_difference=0.0), "PhaseAllocator.max_speed_difference = 0.0"),
        (lambda: PhaseAllocator(max_forward=1.0).block(P, 3.0),
         r"PhaseAllocator.max_forward = 1.0 m/s cannot be reached by the phase map; allowed: > 0 and <= 0.006"),
    ],
)  # fmt: skip
def test_allocation_options_validation(make, match):
    with pytest.raises(ParameterError, match=match):
        make()


def test_reference_length_mismatch_is_rejected():
    d = default_design()
    ct, cr = make_controllers(d, "fixed")
    with pytest.raises(ParameterError, match="x_d has 10 samples and phi_d 20"):
        run_closed_loop(P, np.zeros(10), np.zeros(20), ct, cr, *make_identifiers(d))


@pytest.mark.parametrize(
    ("x_d", "words"),
    [
        (np.zeros((10, 2)), r"x_d = .*shape \(10, 2\)\); allowed: a real number or a 1-D array"),
        (["0.01", "0.02"], r"x_d = .*dtype <U4.*allowed: a real number or a 1-D array"),
        ("0.01", r"x_d = '0.01' .*allowed: a real number"),
        (np.zeros(10, dtype=complex), r"dtype complex128"),
    ],
)
def test_a_reference_that_is_not_a_real_series_is_refused_not_flattened(x_d, words):
    d = default_design()
    ct, cr = make_controllers(d, "fixed")
    with pytest.raises(ParameterError, match=words):
        run_closed_loop(P, x_d, np.zeros(10), ct, cr, *make_identifiers(d))


def test_an_unstable_plant_step_is_refused_naming_k():
    d = default_design()
    ct, cr = make_controllers(d, "fixed")
    with pytest.raises(ParameterError, match=r"above the stability limit .* of params \(k = 1e\+09 N/m"):
        run_closed_loop(RobotParams(k=1e9), 0.01, 0.0, ct, cr, *make_identifiers(d), t_end=1.0)


def test_a_run_too_long_for_memory_is_refused_before_anything_is_allocated(monkeypatch):
    design = default_design()
    pair, ids = make_controllers(design, "neural"), make_identifiers(design)
    monkeypatch.delenv("STICKSLIP_MEMORY_LIMIT", raising=False)
    words = (
        r"t_end = 1e\+06 s \(1e\+08 samples of 0.01 s\) would log about .* GiB \(limit 4 GiB, "
        r"STICKSLIP_MEMORY_LIMIT\); allowed: t_end <= 6.71"
    )
    with pytest.raises(ParameterError, match=words):
        run_closed_loop(RobotParams(), 0.01, 0.0, *pair, *ids, t_end=1e6)
    too_long = r"t_end = 1000000000.0 is out of range; allowed: a finite number >= 0.01 and <= 1e\+06"
    with pytest.raises(ParameterError, match=too_long):
        run_closed_loop(RobotParams(), 0.01, 0.0, *pair, *ids, t_end=1e9)
    monkeypatch.setenv("STICKSLIP_MEMORY_LIMIT", "1M")  # the same rule for the blocks' own entry
    x_d = np.zeros(10_000)
    with pytest.raises(ParameterError, match=r"limit 1 MiB"):
        ClosedLoop.start(RobotParams(), x_d, x_d, pair, ids, LoopSettings())


@pytest.mark.parametrize("phases", [(1e300, 0.0), (0.0, -7.0), (float("nan"), 0.0)])
def test_an_initial_motor_angle_beyond_a_turn_is_refused(phases):
    from stickslip import simulate

    design = default_design()
    pair, ids = make_controllers(design, "neural"), make_identifiers(design)
    with pytest.raises(ParameterError, match=r"phases\[[01]\] = .*; allowed: a finite number >= -6.28319"):
        run_closed_loop(RobotParams(), 0.01, 0.0, *pair, *ids, t_end=0.1, phases=phases)
    with pytest.raises(ParameterError, match=r"phases\[[01]\] = .*; allowed: a finite number >= -6.28319"):
        simulate(voltages=(3.0, -3.0), t_end=0.01, phases=phases)


def test_the_compiled_loop_releases_the_gil_so_other_threads_run_meanwhile():
    """A Dask worker's event loop (or any thread) keeps running while a chunk of the closed loop computes."""
    import threading
    import time

    from stickslip.control.kernel import closed_loop_kernel

    design = default_design()
    settings = LoopSettings()
    x_d = np.full(4000, 0.01)
    run = ClosedLoop.start(RobotParams(), x_d, np.zeros_like(x_d), make_controllers(design, "fixed"),
                           make_identifiers(design), settings)  # fmt: skip
    run.run(10)  # compiled and warm
    b = run.blocks
    ticks = []
    done = threading.Event()

    def count() -> None:
        while not done.is_set():
            ticks.append(time.perf_counter())
            time.sleep(0.001)

    counter = threading.Thread(target=count, daemon=True)
    counter.start()
    t0 = time.perf_counter()
    closed_loop_kernel(
        b["plant"],
        b["filter"],
        b["encoder"],
        (b["ctl_t"], b["ctl_r"]),
        (b["id_t"], b["id_r"]),
        b["alloc"],
        b["guidance"],
        b["ref"],
        10,
        4000,
        run.log,
    )  # one call: 40 s of robot, ~0.3 s
    t1 = time.perf_counter()
    done.set()
    counter.join()
    during = [t for t in ticks if t0 < t < t1]
    # with the GIL held for the whole call the counter would not tick at all until it returns
    assert t1 - t0 > 0.05 and len(during) >= 0.25 * (t1 - t0) / 0.001, (t1 - t0, len(during))
