"""The run store: atomic writes, manifests, checksums, the folder lock, and the checks before a run."""

import errno
import json
import math
import os
import warnings
from pathlib import Path

import numpy as np
import pytest

from stickslip import ParameterError, RobotParams, simulate
from stickslip.common import atomic
from stickslip.common.budget import memory_limit
from stickslip.experiments.parameter_studies import STUDIES
from stickslip.robot import simulation
from stickslip.robot.plausibility import PlausibilityWarning
from stickslip.runs import store
from stickslip.runs.experiment import REGISTRY


def test_write_bytes_replaces_whole_and_leaves_no_temporary(tmp_path):
    path = tmp_path / "a.bin"
    atomic.write_bytes(path, b"old")
    atomic.write_bytes(path, b"x" * (3 * 2**20 + 5))  # several chunks
    assert path.stat().st_size == 3 * 2**20 + 5
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a.bin"]


def test_a_full_disk_mid_file_keeps_the_old_file_and_removes_the_temporary(tmp_path, monkeypatch):
    path = tmp_path / "a.bin"
    atomic.write_bytes(path, b"old contents")
    calls = []
    real = atomic._write_chunk

    def full_after_one_chunk(fd, chunk):
        calls.append(len(chunk))
        if len(calls) > 1:
            raise OSError(errno.ENOSPC, "No space left on device")
        real(fd, chunk)

    monkeypatch.setattr(atomic, "_write_chunk", full_after_one_chunk)
    with pytest.raises(OSError, match="No space"):
        atomic.write_bytes(path, b"y" * (2 * 2**20 + 1))
    assert path.read_bytes() == b"old contents"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a.bin"]


def test_write_json_writes_nan_as_null_and_inf_as_text_and_recording_collects_paths(tmp_path):
    with atomic.recording() as written:
        atomic.write_json(tmp_path / "m.json", {"a": float("nan"), "b": (1.0, math.inf, -math.inf)})
        atomic.write_text(tmp_path / "t.txt", "hi")
    assert json.loads((tmp_path / "m.json").read_text()) == {"a": None, "b": [1.0, "inf", "-inf"]}
    assert atomic.read_json(tmp_path / "m.json") == {"a": None, "b": [1.0, math.inf, -math.inf]}
    assert [p.name for p in written] == ["m.json", "t.txt"]


def test_one_encoding_of_nan_and_inf_in_every_json_file_case_records_included(tmp_path):
    """A sweep's case record writes NaN and the infinities as metrics.json does (null, "inf", "-inf"); its
    reader gives back the floats, and reads the "nan" of older records as NaN."""
    from stickslip.runs import executors

    def measure(params, options):
        return {"a": float("nan"), "b": math.inf, "c": -math.inf, "d": 1.5}

    rec = executors.execute_case(measure, {}, {})
    atomic.write_json(tmp_path / "case.json", rec)
    assert json.loads((tmp_path / "case.json").read_text())["metrics"] == {"a": None, "b": "inf", "c": "-inf",
                                                                           "d": 1.5}  # fmt: skip
    decoded = [atomic.decode_float(v) for v in rec["metrics"].values()]
    assert math.isnan(decoded[0]) and decoded[1:] == [math.inf, -math.inf, 1.5]
    assert math.isnan(atomic.decode_float("nan"))


def test_remove_temporaries_only_touches_ours(tmp_path):
    (tmp_path / ".friction.nc.tmp-123-abcd").write_bytes(b"half")
    (tmp_path / "mine.txt").write_text("keep")
    assert [p.name for p in atomic.remove_temporaries(tmp_path)] == [".friction.nc.tmp-123-abcd"]
    assert [p.name for p in tmp_path.iterdir()] == ["mine.txt"]


def _record(folder: Path) -> store.RunRecord:
    rec = store.RunRecord(folder, "demo", {"experiment": "demo", "options": {"seed": 3}}, ["stickslip", "run"])
    rec.start()
    return rec


def test_manifest_goes_from_running_to_complete_with_sizes_and_checksums(tmp_path):
    rec = _record(tmp_path)
    assert store.read_manifest(tmp_path)["status"] == "running"
    assert store.folder_state(tmp_path).state == "incomplete"
    data = atomic.write_text(tmp_path / "data.txt", "12345")
    rec.complete([data])
    m = store.read_manifest(tmp_path)
    assert m["status"] == "complete" and m["seed"] == 3 and m["ended"] >= m["started"]
    assert m["files"] == [{"path": "data.txt", "size": 5, "sha256": store.sha256_file(data)}]
    assert store.folder_state(tmp_path).state == "complete"
    data.write_text("12346")  # same size, other contents
    st = store.folder_state(tmp_path)
    assert st.state == "incomplete" and "checksum" in st.reason
    data.unlink()
    assert "missing" in store.folder_state(tmp_path).reason


def test_failed_run_records_the_error(tmp_path):
    rec = _record(tmp_path)
    rec.fail("Traceback ...\nRuntimeError: diverged")
    st = store.folder_state(tmp_path)
    assert st.state == "incomplete" and "RuntimeError: diverged" in st.reason


@pytest.mark.parametrize("text", ["", "{", '{"status": "complete"}', "[1, 2]"])
def test_a_corrupt_manifest_is_incomplete_not_an_exception(tmp_path, text):
    (tmp_path / "run.json").write_text(text)
    with pytest.raises(store.ManifestError):
        store.read_manifest(tmp_path)
    assert store.folder_state(tmp_path).state == "incomplete"


def test_the_folder_lock_refuses_a_second_holder_until_released(tmp_path):
    first = store.FolderLock(tmp_path).acquire()
    with pytest.raises(store.FolderLockedError, match=f"in use by another stickslip run \\(pid {os.getpid()}\\)"):
        store.FolderLock(tmp_path).acquire()
    first.release()
    with store.FolderLock(tmp_path):
        pass


def test_check_folder_refuses_files_and_proc(tmp_path):
    f = tmp_path / "file"
    f.write_text("x")
    with pytest.raises(ParameterError, match="exists and is not a folder"):
        store.check_folder(f)
    with pytest.raises(ParameterError, match="is not a folder"):
        store.check_folder(f / "sub")
    with pytest.raises(ParameterError, match="pseudo-filesystem"):
        store.check_folder(Path("/proc/stickslip-test"))
    store.check_folder(tmp_path / "new" / "deep")
    assert (tmp_path / "new" / "deep").is_dir()


def test_memory_limit_from_argument_and_environment(monkeypatch):
    monkeypatch.delenv("STICKSLIP_MEMORY_LIMIT", raising=False)
    assert memory_limit() == 4 * 2**30
    monkeypatch.setenv("STICKSLIP_MEMORY_LIMIT", "512M")
    assert memory_limit() == 512 * 2**20
    assert memory_limit(1000) == 1000
    monkeypatch.setenv("STICKSLIP_MEMORY_LIMIT", "lots")
    with pytest.raises(ParameterError, match="STICKSLIP_MEMORY_LIMIT = 'lots' is not a size"):
        memory_limit()


def test_simulate_refuses_a_run_beyond_the_memory_limit_naming_record_every():
    with pytest.raises(ParameterError, match=r"record_every = 10 would record .* allowed: record_every >= \d+"):
        simulate(voltages=(3, -3), t_end=100_000.0)
    with pytest.raises(ParameterError, match="record_every"):
        simulate(voltages=(3, -3), t_end=1.0, max_memory=1e5)


def test_chunked_simulation_equals_one_call(monkeypatch):
    kwargs = {"voltages": np.array([[3, -3], [2, -2.5], [1, 3]]), "sample_period": 0.0137, "t_end": 0.0411}
    one = simulate(record_every=3, **kwargs)
    monkeypatch.setattr(simulation, "CHUNK_STEPS", 500)
    many = simulate(record_every=3, **kwargs)
    for name in ("X", "Y", "phi", "N_a", "F_fy", "omega_d"):
        assert np.array_equal(getattr(one, name), getattr(many, name)), name
    assert np.array_equal(one.final_state, many.final_state)


def test_chunked_map_batch_equals_one_uninterrupted_call():
    from stickslip.robot.actuator import motor_speed
    from stickslip.robot.maps import batch_rates

    om = np.ascontiguousarray(motor_speed(np.array([[3.0, -3.0], [2.0, 3.0], [-2.5, -3.0]])))
    windows = np.array([0.2, 0.3, 0.25])
    phases = np.array([[0.0, 0.1], [0.0, 2.0], [1.0, 0.5]])
    for p in (RobotParams(), RobotParams(tau_m=0.02, mismatch=0.01)):
        ref = batch_rates(p, om, phases, 0.1, windows, chunk_steps=10**9)
        got = batch_rates(p, om, phases, 0.1, windows, chunk_steps=3000)
        assert np.array_equal(got, ref)
    assert abs(ref[0, 0]) > 1e-4  # it moved


def test_stability_is_checked_in_every_driver_naming_the_parameter():
    from stickslip.experiments.parameter_studies import sweep
    from stickslip.robot.maps import motion_map

    stiff = RobotParams(k=1e9)
    with pytest.raises(ParameterError, match=r"dt = 1e-05 s is beyond the stability limit"):
        simulate(stiff, voltages=(3, -3), t_end=0.1)
    with pytest.raises(ParameterError, match="stability limit"):
        motion_map(stiff, n=2)
    with pytest.raises(ParameterError, match=r"at k = 1e\+07"):
        sweep(RobotParams(M=1e-4), "k", [1e3, 1e7], duration=0.1)
    msg = simulation.stability_error(stiff, 1e-5, overridden=("k",))
    assert msg.startswith("k = 1e9 makes the plant step dt = 1e-5 s unstable (limit 1.52e-6 s); allowed: k <= ")
    bound = float(msg.rsplit("k <= ", 1)[1].split()[0])
    assert RobotParams(k=bound * 0.999).max_stable_dt >= 1e-5 > RobotParams(k=bound * 1.01).max_stable_dt


def test_plausibility_warnings():
    with pytest.warns(PlausibilityWarning, match="motor speed: omegas reach"):
        simulate(omegas=(1e9, -1e9), t_end=1e-3)
    with pytest.warns(PlausibilityWarning, match=r"unloaded leg: .* in 99\.\d+% of the recorded samples"):
        simulate(RobotParams(h=100.0), voltages=(3, -3), t_end=0.2)
    with pytest.warns(PlausibilityWarning, match=r"ambiguous shape: .*rows \(3, -3\), \(0, 0\)"):
        simulate(voltages=[[3, 0], [-3, 0]], sample_period=0.01, t_end=0.02)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        simulate(voltages=(3, -3), t_end=0.5)  # Table 1 at 3 V: plausible, silent
        simulate(voltages=([3, 0], [-3, 0]), sample_period=0.01, t_end=0.02)  # a tuple is the (e, d) pair


def test_the_papers_455_rad_s_sweep_does_not_warn():
    from stickslip.experiments.parameter_studies import sweep

    with warnings.catch_warnings():
        warnings.simplefilter("error", PlausibilityWarning)
        sweep(RobotParams(), "mu", [0.36], duration=0.4)


def test_explicit_options_win_over_quick_and_special_values_are_exact():
    exp = REGISTRY["translate"]
    assert exp.parse_options({}, quick=True)["t_end"] == 3.0
    opts = exp.parse_options({"t_end": "10", "tune_evals": "50"}, quick=True)
    assert opts["t_end"] == 10.0 and opts["tune_evals"] == 50
    assert exp.parse_options({"deadzone": "0"})["deadzone"] == 0.0
    with pytest.raises(ParameterError, match=r"deadzone = -0.5 is out of range; allowed: .*>= 0"):
        exp.parse_options({"deadzone": "-0.5"})
    assert REGISTRY["motion-map"].parse_options({"grid": "41"}, quick=True)["grid"] == 41
    with pytest.raises(ParameterError, match="--opt seeds with --quick"):
        REGISTRY["neural-design"].parse_options({"seeds": "3"}, quick=True)


@pytest.mark.parametrize(
    ("name", "field", "value", "why"),
    [
        ("leg-stiffness", "k", 5000.0, "sweeps k"),
        ("friction", "mu", 0.05, "sweeps mu"),
        ("rotate-low-friction", "mu", 0.5, "runs on a mu = 0.1 surface"),
    ],
)
def test_a_set_of_a_swept_or_fixed_parameter_is_refused(name, field, value, why):
    exp = REGISTRY[name]
    params = RobotParams().replace(**{field: value})
    with pytest.raises(ParameterError, match=f"--set {field}=.*{why}.*cannot honour it"):
        exp.check(params, exp.parse_options({}), overridden=(field,))


def test_phase_mismatch_is_refused_where_unused_and_accepted_where_used():
    for name, exp in REGISTRY.items():
        opts = exp.parse_options({}, quick=True)
        if name in ("leg-stiffness", "friction", "motion-map", *STUDIES):
            exp.check(RobotParams(), opts, quick=True, phase_mismatch=0.5)
        else:
            with pytest.raises(ParameterError, match=f"--phase-mismatch 0.5: experiment {name} does not use it"):
                exp.check(RobotParams(), opts, quick=True, phase_mismatch=0.5)


def test_the_package_and_a_run_work_without_fcntl(tmp_path):
    """As on Windows, where there is no fcntl (the lock is msvcrt's there; here neither: the run is unlocked)."""
    import subprocess
    import sys

    code = ("import sys; sys.modules['fcntl'] = None; sys.modules['msvcrt'] = None\n"
            "from stickslip.cli.main import main\n"
            f"sys.exit(main(['run', 'drive', '--quick', '--out', {str(tmp_path / 'd')!r}]))\n")  # fmt: skip
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    assert (tmp_path / "d" / "run.json").is_file() and "Traceback" not in done.stderr


def test_run_json_records_the_values_a_run_used_beside_the_options_given(translate_run):
    from stickslip.experiments.scenario_runs import period
    from stickslip.runs import experiment as contract

    manifest = json.loads((translate_run / "run.json").read_text())
    given, used = manifest["config"]["options"], manifest["options_used"]
    assert given["ts"] == 0.0 and used["ts"] == 0.01  # 0: the default period
    assert used["t_end"] == given["t_end"] > 0
    translate = contract.get("translate")
    opts = translate.parse_options({})
    assert opts["t_end"] == 0.0 and translate.options_used(opts)["t_end"] == 20.0  # the scenario's own horizon
    two = translate.parse_options({"cycles": "2"})
    assert translate.options_used(two)["ts"] == period(two) > 0.08
    bench = contract.get("benchmark")
    used = bench.options_used(bench.parse_options({"robots": "8"}))
    assert used["oracle_robots"] == 8 and used["train_t_end"] == {"translate": 20.0, "track-staircase": 20.0}
