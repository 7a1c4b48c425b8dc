"""``stickslip animate``: the drawing's geometry, the re-play of a logged run, refusals, a GIF end to end."""

from __future__ import annotations

import json
import math
import shutil
from pathlib import Path

import numpy as np
import pytest

from stickslip.cli.main import main
from stickslip.report.animate import geometry as geo
from stickslip.report.animate.replay import LEG_STATES, replay
from stickslip.robot.params import RobotParams
from tests.helpers import constant_run

P = RobotParams()


# -- geometry ----------------------------------------------------------------------------------------------------
def test_legs_at_table_positions_and_rotate_with_phi() -> None:
    legs0 = geo.leg_points(P, 0.01, -0.002, 0.0)
    assert np.allclose(legs0, np.array(P.leg_positions) + np.array([0.01, -0.002]), rtol=0, atol=1e-15)
    phi = 0.7
    legs = geo.leg_points(P, 0.01, -0.002, phi)
    rot = np.array([[math.cos(phi), -math.sin(phi)], [math.sin(phi), math.cos(phi)]])
    assert np.allclose(legs - (0.01, -0.002), np.array(P.leg_positions) @ rot.T, rtol=0, atol=1e-15)
    # a quarter turn takes leg a = (√3l/6, l/2) to (−l/2, √3l/6); every leg stays l/√3 from the centre
    a = geo.leg_points(P, 0.0, 0.0, math.pi / 2)[0]
    assert np.allclose(a, (-P.l / 2, math.sqrt(3) * P.l / 6), rtol=0, atol=1e-15)
    assert np.allclose(np.hypot(*(legs - (0.01, -0.002)).T), P.l / math.sqrt(3), rtol=1e-12)


def test_eccentric_masses_follow_theta() -> None:
    # θ = 0: masses at the top, drawn outward from the centre line (e at −d1, d at +d1)
    e, d = geo.eccentric_points(P, 0.0, 0.0, 0.0, 0.0, 0.0)
    assert np.allclose(e, [[0.0, -P.d1 - P.r_e]], atol=1e-15)
    assert np.allclose(d, [[0.0, P.d1 + P.r_d]], atol=1e-15)
    # θ = π/2: the mass where its force points, F_xe = −F_e sin θ_e, F_xd = +F_d sin θ_d (plant.md §1.2)
    e, d = geo.eccentric_points(P, 0.0, 0.0, 0.0, math.pi / 2, math.pi / 2, scale=2.0)
    assert np.allclose(e, [[-2 * P.r_e, -P.d1]], atol=1e-15)
    assert np.allclose(d, [[2 * P.r_d, P.d1]], atol=1e-15)
    # the mass goes round its axis at radius r with the angle: its angle from "up" is θ
    th = np.linspace(0, 2 * np.pi, 9)
    e, _ = geo.eccentric_points(P, 0.0, 0.0, 0.0, th, 0.0)
    rel = e - (0.0, -P.d1)
    assert np.allclose(np.hypot(*rel.T), P.r_e)
    assert np.allclose(rel, P.r_e * np.column_stack([-np.sin(th), -np.cos(th)]), rtol=0, atol=1e-15)
    # translation (θ_e = ωt, θ_d = −ωt) draws mirror-symmetric about the body x axis, in any pose
    for t in (0.3, 1.1, 2.5):
        e, d = geo.eccentric_points(P, 0.0, 0.0, 0.0, t, -t)
        assert np.allclose(e * (1, -1), d, atol=1e-15)
    # and the masses move with the body
    e1, d1 = geo.eccentric_points(P, 0.003, 0.004, 1.0, 0.4, 2.0)
    e0, d0 = geo.eccentric_points(P, 0.0, 0.0, 0.0, 0.4, 2.0)
    assert np.allclose(e1, geo.body_to_world(0.003, 0.004, 1.0, e0))
    assert np.allclose(d1, geo.body_to_world(0.003, 0.004, 1.0, d0))


def test_target_line_is_where_x_equals_x_d() -> None:
    for phi in (0.0, 0.2, -1.3):
        pts = geo.target_line(0.02, phi, 0.01)
        assert np.allclose(pts[:, 0] * math.cos(phi) + pts[:, 1] * math.sin(phi), 0.02, atol=1e-15)
        assert math.isclose(float(np.hypot(*(pts[1] - pts[0]))), 0.02)


def test_heading_arrow_points_along_body_x() -> None:
    a = geo.heading_arrow(P, 0.001, 0.002, 0.3, length=0.01)
    assert np.allclose(a[0], (0.001, 0.002))
    assert np.allclose(a[1] - a[0], (0.01 * math.cos(0.3), 0.01 * math.sin(0.3)))


def test_frame_times_and_view() -> None:
    t = geo.frame_times(1.0, 3.0, 2.0, 20)
    assert t.size == 21 and np.allclose(np.diff(t), 0.1) and math.isclose(t[-1], 3.0)
    assert geo.frame_times(0.0, 1.0, 1.0, 3).size == 4  # 0, 1/3, 2/3, 1
    x0, x1, y0, y1 = geo.view_limits([[0, 0], [0.04, 0.01]], margin=0.0, aspect=1.6)
    assert math.isclose((x1 - x0) / (y1 - y0), 1.6) and x0 <= 0 and x1 >= 0.04 and y0 <= 0 and y1 >= 0.01


# -- re-play -------------------------------------------------------------------------------------------------


def test_leg_states_stick_slip_lifted() -> None:
    times = np.array([0.1, 0.2, 0.3])
    # at rest, and below the stick threshold (plant.md T5: ≈ 1.45 V), every leg sticks all the time (at 1.4 V
    # the legs already slip for 2 % of the first 0.1 s and 0.002 % later: micro-slip, |X| stays below 1 µm)
    for v in (0.0, 1.2):
        rp = replay(constant_run(P, v, -v), times)
        assert np.all(rp.leg_fractions[:, :, 0] == 1.0), v
    # frictionless: every leg slides all the time
    rp = replay(constant_run(P.replace(mu=0.0), 3.0, -3.0), times)
    assert np.all(rp.leg_fractions[:, :, 1] == 1.0)
    # at 3 V on Table 1 the legs stick part of each motor period and slip the rest (it moves: T6)
    rp = replay(constant_run(P, 3.0, -3.0), times)
    slip = rp.leg_fractions[:, :, 1]
    assert np.all((slip > 0.3) & (slip < 1.0)) and np.all(rp.leg_fractions[:, :, 2] == 0.0)
    assert np.allclose(rp.leg_fractions.sum(axis=2), 1.0)
    # eccentrics strong enough to lift the robot (m r ω² > M g / 2 each): legs leave the ground at times
    rp = replay(constant_run(P.replace(m_e=3e-3, m_d=3e-3), 3.0, -3.0), times)
    assert np.all(rp.leg_fractions[:, :, 2] > 0.0)
    assert LEG_STATES == ("stick", "slip", "lifted")


def test_slip_is_when_the_foot_moves_on_the_ground() -> None:
    """Independent check of the classification: a leg's ground point (its attachment minus its deflection,
    plant.md §1.5) stays put on a step when the leg sticks and moves when it slips."""
    from stickslip.robot import plant
    from stickslip.robot.actuator import motor_speed_scalar

    rp = replay(constant_run(P, 3.0, -3.0, t_end=0.1), np.array([0.08, 0.1]))
    s, p, aux = plant.initial_state((0.0, 0.0)), plant.pack_params(P), np.zeros(plant.N_AUX)
    w_e, w_d = motor_speed_scalar(3.0), motor_speed_scalar(-3.0)
    s[16], s[17] = w_e, w_d

    def ground_points() -> np.ndarray:
        return geo.leg_points(P, s[0], s[1], s[2]) - s[8:14].reshape(3, 2)

    for _ in range(8000):
        plant.step(s, p, w_e, w_d, 1e-5, aux)
    moved = np.zeros(3)
    before = ground_points()
    for _ in range(2000):
        plant.step(s, p, w_e, w_d, 1e-5, aux)
        after = ground_points()
        moved += np.hypot(*(after - before).T) > 1e-12  # a slip step moves it by ~1e-8 m; rounding ~1e-17
        before = after
    assert np.array_equal(moved / 2000, rp.leg_fractions[1, :, 1]), (moved / 2000, rp.leg_fractions[1])
    assert 0.5 < moved.min() / 2000 < 1.0


def test_replay_motor_angles_and_speeds() -> None:
    """The eccentrics turn at Ω(V) (eq 20: 154.76 rad/s at 3 V) from the logged start angle."""
    run = constant_run(P, 3.0, -3.0)
    rp = replay(run, np.array([0.05, 0.25]))
    assert np.allclose(rp.column("w_e"), 154.76, rtol=1e-3) and np.allclose(rp.column("w_d"), -154.76, rtol=1e-3)
    assert np.allclose(rp.column("theta_e"), rp.column("w_e") * rp.times, rtol=1e-9)
    assert np.allclose(rp.column("theta_d"), -rp.column("theta_e"), rtol=1e-12)


def test_replay_refuses_times_outside_the_run() -> None:
    from stickslip.common.validation import ParameterError

    run = constant_run(P, 3.0, -3.0)
    with pytest.raises(ParameterError, match="allowed: 0"):
        replay(run, np.array([0.1, 0.5]))
    with pytest.raises(ParameterError, match="ascending"):
        replay(run, np.array([0.2, 0.1]))


# -- command line ----------------------------------------------------------------------------------------------
@pytest.fixture
def result_dir(translate_run: Path) -> Path:
    """A real closed-loop result, kept short: translate for 0.3 s (the session's, tests/conftest.py)."""
    return translate_run


def _refused(capsys: pytest.CaptureFixture[str], argv: list[str], *words: str) -> str:
    assert main(argv) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1, err
    for w in words:
        assert w in err, (w, err)
    return err


def test_refuses_folder_without_closed_loop_result(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = str(tmp_path / "a.gif")
    _refused(capsys, ["animate", str(tmp_path), "--out", out], "no closed-loop result", "no run.json", "needs")
    _refused(capsys, ["animate", str(tmp_path / "nope"), "--out", out], "not a folder", "needs")
    drive = tmp_path / "drive"
    drive.mkdir()
    (drive / "run.json").write_text(json.dumps({"format": "stickslip-run/1", "experiment": "drive",
                                                "status": "complete", "files": []}))  # fmt: skip
    _refused(capsys, ["animate", str(drive), "--out", out], "drive run", "not a closed-loop scenario")
    assert not (tmp_path / "a.gif").exists()


def test_refuses_incomplete_result(result_dir: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    broken = tmp_path / "broken"
    shutil.copytree(result_dir, broken)
    with open(broken / "neural.nc", "ab") as fh:
        fh.write(b"x")
    _refused(capsys, ["animate", str(broken), "--out", str(tmp_path / "a.gif")], "incomplete", "neural.nc")
    # a run-all folder: the message names the results inside it
    _refused(capsys, ["animate", str(result_dir.parent), "--out", str(tmp_path / "a.gif")],
             str(result_dir))  # fmt: skip


def _rewrite_with_manifest(folder: Path, name: str, edit) -> None:  # type: ignore[no-untyped-def]
    """Rewrite ``folder/name`` with ``edit`` and record it in run.json as if the run had written it (so that
    only the file's content, not its size or hash, is wrong)."""
    import hashlib

    import xarray as xr

    ds = xr.load_dataset(folder / name)
    edit(ds).to_netcdf(folder / name)
    manifest = json.loads((folder / "run.json").read_text())
    data = (folder / name).read_bytes()
    for f in manifest["files"]:
        if f["path"] == name:
            f["size"], f["sha256"] = len(data), hashlib.sha256(data).hexdigest()
    (folder / "run.json").write_text(json.dumps(manifest))


@pytest.mark.parametrize(("edit", "words"), [
    (lambda ds: ds.drop_vars("V_e"), ("incomplete", "neural.nc: no V_e")),
    (lambda ds: ds.drop_attrs(), ("incomplete", "neural.nc: no ts, dt, param_M")),
])  # fmt: skip
def test_a_log_without_what_the_replay_reads_is_refused_in_one_line(
    result_dir: Path, tmp_path: Path, edit, words, capsys: pytest.CaptureFixture[str]
) -> None:
    broken = tmp_path / "broken"
    shutil.copytree(result_dir, broken)
    _rewrite_with_manifest(broken, "neural.nc", edit)
    _refused(capsys, ["animate", str(broken), "--out", str(tmp_path / "a.png")], *words)
    assert not (tmp_path / "a.png").exists()


@pytest.mark.parametrize(
    ("flags", "words"),
    [
        (["--speed", "0"], ("--speed = 0.0", "allowed", ">= 0.1")),
        (["--speed", "nan"], ("--speed = nan", "allowed")),
        (["--speed", "1000"], ("--speed = 1000", "<= 100")),
        (["--fps", "30"], ("--fps = 30", "GIF", "25")),
        (["--fps", "0"], ("--fps = 0", ">= 1")),
        (["--size", "641"], ("--size = 641", "even")),
        (["--size", "100"], ("--size = 100", ">= 320")),
        (["--start", "0.3"], ("--start = 0.3", "< 0.3")),
        (["--start", "0.2", "--end", "0.1"], ("--end = 0.1", "> 0.2")),
        (["--end", "9"], ("--end = 9", "<= 0.3")),
        (["--controller", "pid"], ("--controller 'pid'", "neural, fixed")),
    ],
)
def test_refuses_bad_options(result_dir: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str],
                             flags: list[str], words: tuple[str, ...]) -> None:  # fmt: skip
    out = tmp_path / "a.gif"
    _refused(capsys, ["animate", str(result_dir), "--out", str(out), *flags], *words)
    assert list(tmp_path.iterdir()) == []


def test_refuses_bad_out(result_dir: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str],
                         monkeypatch: pytest.MonkeyPatch) -> None:  # fmt: skip
    _refused(capsys, ["animate", str(result_dir), "--out", str(tmp_path / "a.avi")], "'.avi'", ".gif")
    _refused(capsys, ["animate", str(result_dir), "--out", str(tmp_path / "no" / "a.gif")], "does not exist")
    _refused(capsys, ["animate", str(result_dir), "--out", str(tmp_path)], "is a folder")
    # a folder nobody can write into, even root (os.access says yes there): refused before any frame is drawn
    _refused(capsys, ["animate", str(result_dir), "--out", "/proc/a.gif"], "cannot be written")
    empty = tmp_path / "bin"
    empty.mkdir()
    monkeypatch.setenv("PATH", str(empty))  # no ffmpeg anywhere
    _refused(capsys, ["animate", str(result_dir), "--out", str(tmp_path / "a.mp4")], ".mp4 needs ffmpeg",
             "not on PATH", "a.gif")  # fmt: skip
    assert sorted(p.name for p in tmp_path.iterdir()) == ["bin"]


def test_gif_end_to_end(result_dir: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    from PIL import Image

    out = tmp_path / "robot.gif"
    code = main(["animate", str(result_dir), "--out", str(out), "--speed", "1", "--fps", "20", "--start", "0.05",
                 "--end", "0.25", "--size", "320"])  # fmt: skip
    assert code == 0
    text = capsys.readouterr().out
    assert "largest deviation from the log: 0 m" in text and "5 frames, 320×200 px" in text
    with Image.open(out) as im:
        assert im.format == "GIF" and im.size == (320, 200) and im.n_frames == 5
        durations = []
        for i in range(im.n_frames):
            im.seek(i)
            durations.append(im.info["duration"])
            assert np.asarray(im.convert("RGB")).std() > 10  # something is drawn
        assert durations == [50] * 5
    assert [p.name for p in tmp_path.iterdir()] == ["robot.gif"]  # no temporary left
    still = tmp_path / "frame.png"
    assert main(["animate", str(result_dir), "--out", str(still), "--start", "0.2", "--size", "320"]) == 0
    with Image.open(still) as im:
        assert im.format == "PNG" and im.size == (320, 200)


def test_interrupt_leaves_nothing(result_dir: Path, tmp_path: Path, monkeypatch: pytest.MonkeyPatch,
                                  capsys: pytest.CaptureFixture[str]) -> None:  # fmt: skip
    from stickslip.report.animate import render as animate_render

    real = animate_render.Scene.draw

    def draw(self: animate_render.Scene, i: int) -> None:
        if i == 2:
            raise KeyboardInterrupt
        real(self, i)

    monkeypatch.setattr(animate_render.Scene, "draw", draw)
    out = tmp_path / "robot.gif"
    assert main(["animate", str(result_dir), "--out", str(out), "--size", "320", "--speed", "1"]) == 130
    assert list(tmp_path.iterdir()) == []


def test_replay_at_frame_spacing_off_the_step_grid() -> None:
    """Frames 2/30 s apart fall between plant steps: each interval is the time since the previous frame."""
    times = geo.frame_times(0.0, 0.3, 2.0, 30)
    rp = replay(constant_run(P, 3.0, -3.0), times, window=2.0 / 30)
    assert rp.times.size == times.size and np.allclose(rp.times, times, atol=0.5e-5)
    assert np.allclose(rp.leg_fractions.sum(axis=2), 1.0)
    assert np.all(rp.leg_fractions[0, :, 0] == 1.0)  # t = 0: at rest, every leg sticks


_FFMPEG = shutil.which("ffmpeg") is not None


@pytest.mark.skipif(not _FFMPEG, reason="ffmpeg is not on PATH")
def test_mp4_end_to_end_and_interrupt(result_dir: Path, tmp_path: Path, monkeypatch: pytest.MonkeyPatch,
                                      capsys: pytest.CaptureFixture[str]) -> None:  # fmt: skip
    import subprocess

    from stickslip.report.animate import render as animate_render

    out = tmp_path / "robot.mp4"
    argv = ["animate", str(result_dir), "--out", str(out), "--speed", "1", "--fps", "30", "--size", "320"]
    assert main(argv) == 0
    probe = subprocess.run(["ffprobe", "-v", "error", "-count_frames", "-show_entries",
                            "stream=width,height,nb_read_frames,codec_name", "-of", "csv=p=0", str(out)],
                           capture_output=True, text=True, check=True).stdout.strip()  # fmt: skip
    assert probe == "h264,320,200,10", probe  # 0 … 0.3 s at 1/30 s
    assert [p.name for p in tmp_path.iterdir()] == ["robot.mp4"]
    real = animate_render.Scene.draw

    def draw(self: animate_render.Scene, i: int) -> None:
        if i == 3:
            raise KeyboardInterrupt
        real(self, i)

    monkeypatch.setattr(animate_render.Scene, "draw", draw)
    again = tmp_path / "again.mp4"
    assert main(["animate", str(result_dir), "--out", str(again), "--speed", "1", "--size", "320"]) == 130
    assert [p.name for p in tmp_path.iterdir()] == ["robot.mp4"]  # neither the file nor its temporary


def test_refuses_a_gif_beyond_the_memory_limit(result_dir: Path, tmp_path: Path, monkeypatch: pytest.MonkeyPatch,
                                               capsys: pytest.CaptureFixture[str]) -> None:  # fmt: skip
    monkeypatch.setenv("STICKSLIP_MEMORY_LIMIT", "310M")
    out = tmp_path / "a.gif"
    _refused(capsys, ["animate", str(result_dir), "--out", str(out), "--speed", "0.1", "--fps", "50", "--size",
                      "1920"], "frames of 1920×1200 px need about", "--speed")  # fmt: skip
    assert not out.exists()
