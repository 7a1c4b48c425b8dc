"""Paths a user gives: waypoints in mm, CSV files of (x, y) or (t, x, y), the figure eight; the refusals that
name the problem, and the ``path`` scenario's choice of one of them, said in its output."""

from __future__ import annotations

import math
import re
from pathlib import Path

import numpy as np
import pytest

from stickslip.cli.main import main
from stickslip.common.validation import ParameterError
from stickslip.control.paths import MIN_SPACING, figure_eight, parse_waypoints, polyline, read_path_csv
from stickslip.studies.scenarios import SCENARIOS, path_note


def test_waypoints_are_millimetres() -> None:
    pts = parse_waypoints(" 0,0; 10,0 ;10, 10 ")
    assert pts == pytest.approx(np.array([[0.0, 0.0], [0.01, 0.0], [0.01, 0.01]]))
    path = polyline(pts)
    assert path.length == pytest.approx(0.02) and not path.closed


@pytest.mark.parametrize(
    ("text", "words"),
    [("", "at least 2 points"), ("0,0", "1 point"), ("0,0;1", "point 2 = '1'"), ("0,0;a,b", "not two numbers"),
     ("0,0;nan,1", "finite"), ("0,0;0.005,0", "5 µm apart"), ("0,0;1,1;1,1", "points 2 and 3 are 0 µm apart")],
)  # fmt: skip
def test_bad_waypoints_are_refused_naming_the_point(text: str, words: str) -> None:
    with pytest.raises(ParameterError, match=words):
        parse_waypoints(text)


def test_csv_files_of_x_y_or_t_x_y_with_a_header_and_comments(tmp_path: Path) -> None:
    f = tmp_path / "p.csv"
    f.write_text("# drawn by hand\nx_mm,y_mm\n0,0\n10,0\n10,10\n")
    samples = read_path_csv(f)
    assert samples.times is None and samples.points[-1] == pytest.approx([0.01, 0.01])
    f.write_text("t,x,y\n0,0,0\n2.5,5,0\n5,5,5\n")
    samples = read_path_csv(f)
    assert samples.times == pytest.approx([0.0, 2.5, 5.0]) and samples.points[1] == pytest.approx([0.005, 0.0])


@pytest.mark.parametrize(
    ("text", "words"),
    [("0,0\n", "1 point"), ("", "no rows of numbers"), ("0,0\n1,1,1\n", "line 2 = '1,1,1' has 3 columns"),
     ("0,0\n1,x\n", "line 2"),
     ("0,0\nnan,1\n", "line 2 has NaN"), ("1,0,0\n1,1,0\n", "time at line 2 does not increase"),
     ("0,0,0,0\n1,1,1,1\n", "4 columns")],
)  # fmt: skip
def test_bad_csv_files_are_refused_naming_the_line(tmp_path: Path, text: str, words: str) -> None:
    f = tmp_path / "p.csv"
    f.write_text(text)
    with pytest.raises(ParameterError, match=words):
        read_path_csv(f)


def test_what_is_not_a_readable_file_is_refused(tmp_path: Path) -> None:
    for name, words in ((tmp_path / "missing.csv", "cannot be read"), (tmp_path, "is not a file")):
        with pytest.raises(ParameterError, match=words):
            read_path_csv(name)


def test_the_figure_eight_leaves_the_origin_along_x_and_has_two_lobes_of_its_size() -> None:
    path = figure_eight(0.01)
    v = path.vertices()
    assert path.closed and v[0] == pytest.approx([0.0, 0.0]) and v[-1] == pytest.approx([0.0, 0.0])
    assert math.atan2(*(v[1] - v[0])[::-1]) == pytest.approx(0.0, abs=0.05)  # the start heading
    turn = -math.atan2(0.5, 1.0)  # the lobes' axis, turned with the curve
    lobes = v @ np.array([math.cos(turn), math.sin(turn)])
    assert lobes.max() == pytest.approx(0.01, rel=1e-3) and lobes.min() == pytest.approx(-0.01, rel=1e-3)
    gaps = np.hypot(*np.diff(v, axis=0).T)
    assert gaps.min() > MIN_SPACING


def test_a_closed_polyline_given_its_first_point_again_is_closed_once() -> None:
    path = polyline([[0.0, 0.0], [0.01, 0.0], [0.01, 0.01], [0.0, 0.0]], closed=True)
    assert len(path.points) == 3 and path.length == pytest.approx(0.02 + math.hypot(0.01, 0.01))


def test_the_path_scenario_says_what_it_follows(tmp_path: Path) -> None:
    sc = SCENARIOS["path"]
    assert path_note(sc, {}) == "path: a figure eight of two 10 mm lobes, 47.52 mm long, closed"
    assert path_note(sc, {"waypoints": "0,0;10,0;10,10"}) == "path: 3 waypoints, 20 mm long, open"
    f = tmp_path / "p.csv"
    f.write_text("0,0,0\n4,10,0\n")
    assert path_note(sc, {"file": str(f), "closed": 1}).endswith(
        "2 samples of " + str(f) + ", 20 mm long, closed; its times (0 to 4 s) are not followed: the guidance "
        "drives at the robot's own pace"
    )
    assert path_note(SCENARIOS["square"], {}) == ""


@pytest.mark.parametrize(
    ("opts", "words"),
    [(["waypoints=0,0;1,1", "curve=figure-eight"], "options waypoints and curve both say"),
     (["waypoints=0,0;1,1", "file=x.csv"], "options waypoints and file both say"),
     (["closed=0"], "closed = 0 with the figure eight"), (["waypoints=0,0;0.001,0"], "1 µm apart"),
     (["size=0"], "option size")],
)  # fmt: skip
def test_contradicting_or_bad_path_options_exit_2_and_write_nothing(tmp_path: Path, capsys, opts: list[str],
                                                                    words: str) -> None:  # fmt: skip
    argv = ["run", "path", "--out", str(tmp_path / "o")]
    for o in opts:
        argv += ["--opt", o]
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert words in err and "Traceback" not in err and len(err.strip().splitlines()) == 1
    assert not (tmp_path / "o").exists()


def test_a_text_option_is_no_sweep_axis(tmp_path: Path, capsys) -> None:
    assert main(["sweep", "path", "--grid", "waypoints=0,0;1,1", "--out", str(tmp_path / "s")]) == 2
    assert "option waypoints is text, not an axis" in capsys.readouterr().err


def test_what_spreadsheets_write_is_read_and_a_bad_first_line_is_not_taken_for_names(tmp_path: Path) -> None:
    f = tmp_path / "p.csv"
    f.write_bytes(b"\xef\xbb\xbf0,0\r\n10,0\r\n\r\n   \r\n10,10\r\n")  # "CSV UTF-8" export: BOM, CRLF, blanks
    assert read_path_csv(f).points[0] == pytest.approx([0.0, 0.0]) and len(read_path_csv(f).points) == 3
    for text, words in (("0,0x\n10,0\n", "line 1 = '0,0x' is not numbers"),
                        ("0;0\n10;0\n", "line 1 = '0;0' has 1 column (separate the columns with commas)"),
                        ("0,0,\n10,0,\n", "line 1 = '0,0,' is not numbers")):  # fmt: skip
        f.write_text(text)
        with pytest.raises(ParameterError, match=re.escape(words)):
            read_path_csv(f)
    with pytest.raises(ParameterError, match="the name of a CSV file"):
        read_path_csv(None)  # type: ignore[arg-type]


def test_a_trailing_semicolon_ends_the_waypoints_and_far_points_are_refused() -> None:
    assert len(parse_waypoints("0,0; 10,0; 10,10;")) == 3
    with pytest.raises(ParameterError, match=r"point 2 is \(1e\+06, 0\) mm; allowed: \|x\|, \|y\| <= 1000 mm"):
        parse_waypoints("0,0;1e6,0")
    with pytest.raises(ParameterError, match="a figure eight is closed"):
        figure_eight(0.01, closed=False)


def test_size_is_refused_where_it_sizes_nothing(tmp_path: Path, capsys) -> None:
    argv = ["run", "path", "--out", str(tmp_path / "o"), "--opt", "size=0.02", "--opt", "waypoints=0,0;10,0"]
    assert main(argv) == 2 and "sizes the figure eight, not a path of waypoints" in capsys.readouterr().err


def test_a_resume_after_the_file_changed_is_another_run(tmp_path: Path, capsys, monkeypatch) -> None:
    monkeypatch.chdir(tmp_path)
    Path("p.csv").write_text("0,0\n5,5\n")
    argv = ["run", "path", "--out", "r", "--opt", "file=p.csv", "--opt", "t_end=0.3"]
    assert main(argv) == 0
    assert main([*argv, "--resume"]) == 0 and "kept" in capsys.readouterr().out  # the same file: kept
    Path("p.csv").write_text("0,0\n-20,0\n")
    assert main([*argv, "--resume"]) == 2
    assert "other settings (options.file_sha256" in capsys.readouterr().err


def test_a_study_files_path_file_is_read_next_to_it(tmp_path: Path, monkeypatch, capsys) -> None:
    (tmp_path / "study").mkdir()
    (tmp_path / "study" / "mine.csv").write_text("0,0\n10,0\n")
    toml = tmp_path / "study" / "s.toml"
    toml.write_text('experiment = "path"\nout = "o"\n[options]\nfile = "mine.csv"\nt_end = 0.3\n')
    monkeypatch.chdir(tmp_path)  # elsewhere than the study file
    assert main(["run", "--config", str(toml)]) == 0
    out = capsys.readouterr().out
    assert f"file={tmp_path / 'study' / 'mine.csv'}" in out and "2 samples of" in out


def test_a_sweep_resumed_after_its_path_file_changed_is_refused(tmp_path: Path, capsys, monkeypatch) -> None:
    monkeypatch.chdir(tmp_path)
    Path("p.csv").write_text("0,0\n5,5\n")
    argv = ["sweep", "path", "--grid", "mu=0.3,0.4", "--opt", "file=p.csv", "--opt", "t_end=0.3", "--workers", "1",
            "--out", "sw"]  # fmt: skip
    assert main(argv) == 0
    Path("p.csv").write_text("0,0\n-5,5\n")
    assert main([*argv, "--resume"]) == 2
    assert "holds a different sweep (options.file_sha256" in capsys.readouterr().err
