"""What the figures say beyond their curves: the plane view's start, goal and labelled instants, the tracking
figure's arrival bands and arrival times, and the note on a panel that is identically zero."""

import math

import numpy as np
import pytest
import xarray as xr

from stickslip.control.guidance import Path
from stickslip.control.metrics import BANDS, arrival_time, loop_metrics
from stickslip.plots import figures as plots
from tests.helpers import T, closed_loop_log


def _driving(x_end: float = 0.01):  # type: ignore[no-untyped-def]
    """A made-up run that drives straight along X to ``x_end`` [m] with that as its translation reference."""
    return closed_loop_log(X=x_end * T / T[-1], X_m=x_end * T / T[-1], x_d=np.full_like(T, x_end))


def _gid(artists, gid):  # type: ignore[no-untyped-def]
    return [a for a in artists if a.get_gid() == gid]


def test_the_plane_view_marks_the_start_and_the_goal_and_labels_three_instants():
    fig = plots.closed_loop_plane({"neural": _driving(), "fixed": _driving()}, "title")
    ax = fig.axes[0]
    labels = [t.get_text() for t in _gid(ax.texts, "instant")]
    assert labels == ["t = 0.0 s", "t = 5.0 s", "t = 10.0 s"]  # once each: the two robots overlap
    (start,) = _gid(ax.lines, "start")
    assert (start.get_xdata()[0], start.get_ydata()[0]) == (0.0, 0.0)
    (goal,) = _gid(ax.lines, "goal")
    assert goal.get_marker() == "*"
    assert goal.get_xdata()[0] == pytest.approx(10.0)  # the reference x_d = 10 mm at heading 0
    assert goal.get_ydata()[0] == pytest.approx(0.0)
    assert "start" in fig.get_suptitle() and "goal" in fig.get_suptitle()


def test_the_plane_views_goal_is_the_end_of_its_path():
    path = Path(((0.0, 0.0), (0.012, 0.0), (0.015, 0.01)))
    ax = plots.closed_loop_plane({"neural": _driving()}, "title", path).axes[0]
    (goal,) = _gid(ax.lines, "goal")
    assert (goal.get_xdata()[0], goal.get_ydata()[0]) == pytest.approx((15.0, 10.0))
    assert len(_gid(ax.texts, "instant")) == 3
    assert goal.get_label() == "goal (end of the path)"
    square = Path(((0.0, 0.0), (0.01, 0.0), (0.01, 0.01), (0.0, 0.01)), closed=True)
    (goal,) = _gid(plots.closed_loop_plane({"neural": _driving()}, "title", square).axes[0].lines, "goal")
    assert (goal.get_xdata()[0], goal.get_ydata()[0], goal.get_label()) == (
        0.0,
        0.0,
        "goal (end of the path: back at its start)",
    )


def test_robots_apart_get_a_time_label_each():
    ax = plots.closed_loop_plane({"neural": _driving(0.01), "fixed": _driving(-0.03)}, "title").axes[0]
    assert len(_gid(ax.texts, "instant")) == 5  # both start at the origin: one label there


def _tracking_run():  # type: ignore[no-untyped-def]
    """Translation error 1 mm e^{-t}: inside the 0.2 mm band from t = ln 5 s; rotation error 0.05 rad: never."""
    return closed_loop_log(e_t=1e-3 * np.exp(-T), e_r=np.full_like(T, 0.05))


def test_the_tracking_figure_shades_the_arrival_bands_in_the_panels_units():
    axes = plots.closed_loop_tracking({"neural": _tracking_run()}, "title").axes
    for row, loop, scale in ((1, "translation", 1e3), (4, "rotation", 1.0)):
        (band,) = _gid(axes[row].patches, f"band {loop}")
        assert band.get_y() == pytest.approx(-BANDS[loop] * scale)
        assert band.get_y() + band.get_height() == pytest.approx(BANDS[loop] * scale)
    assert not any(p.get_gid() for ax in (axes[0], axes[2], axes[3]) for p in ax.patches)


def test_the_tracking_figure_marks_the_arrival_time_of_the_metrics_and_none_where_a_loop_never_arrives():
    run = _tracking_run()
    axes = plots.closed_loop_tracking({"neural": run}, "title").axes
    expected = loop_metrics(run)["translation"]["arrival_time"]
    assert expected == pytest.approx(math.log(5.0), abs=0.011)
    (line,) = _gid(axes[1].lines, "arrival translation neural")
    assert list(line.get_xdata()) == [expected, expected]
    assert line.get_color() == plots._style("neural")["color"]
    assert any("in band from" in t.get_text() for t in axes[1].texts)
    assert not _gid(axes[4].lines, "arrival rotation neural")
    assert math.isnan(loop_metrics(run)["rotation"]["arrival_time"])


def test_arrival_time_is_the_metric():
    run = _tracking_run()
    assert arrival_time(run.t, run.e_t, BANDS["translation"]) == loop_metrics(run)["translation"]["arrival_time"]


def _sweep(Y, phi, **attrs):  # type: ignore[no-untyped-def]
    """A made-up parameter-study Dataset of one drive and two values of mu."""
    t = np.linspace(0.0, 1.0, 11)
    shape = (1, 2, t.size)
    data = {"X": 1e-3 * np.broadcast_to(t, shape), "Y": np.broadcast_to(Y, shape),
            "phi": np.broadcast_to(phi, shape)}  # fmt: skip
    ds = xr.Dataset({k: (("drive", "mu", "t"), v) for k, v in data.items()},
                    coords={"drive": ["3 V"], "mu": [0.2, 0.36], "t": t})  # fmt: skip
    ds.attrs.update({"swept": "mu", "swept_fields": "mu", "phase_mismatch": 0.0, "param_m_e": 9e-4,
                     "param_m_d": 9e-4, "param_r_e": 1e-3, "param_r_d": 1e-3, "param_mismatch": 0.0})  # fmt: skip
    ds.attrs.update(attrs)
    return ds


def _notes(fig):  # type: ignore[no-untyped-def]
    return [[t.get_text() for t in _gid(ax.texts, "zero note")] for ax in fig.axes]


def test_a_zero_panel_of_a_symmetric_translation_says_zero_by_symmetry_and_a_moving_one_says_nothing():
    notes = _notes(plots.sweep_trajectories(_sweep(0.0, 1e-15), "3 V"))
    assert notes[0] == []  # X moves
    assert notes[1] == notes[2] == ["zero by symmetry (equal and opposite motor speeds, mirror-image robot)"]


def test_a_panel_that_moves_gets_no_note():
    notes = _notes(plots.sweep_trajectories(_sweep(1e-6, 1e-9), "3 V"))
    assert notes == [[], [], []]  # 1e-6 m = 1e-3 mm, 1e-9 rad: both above 1e-12 in the panel's unit


@pytest.mark.parametrize("attrs", [{"param_m_d": 1e-3}, {"phase_mismatch": 0.5}, {"param_mismatch": 0.01},
                                   {"swept_fields": "m_e"}])  # fmt: skip
def test_a_zero_panel_without_the_symmetry_is_not_said_to_be_zero_by_symmetry(attrs):
    notes = _notes(plots.sweep_trajectories(_sweep(0.0, 0.0, **attrs), "3 V"))
    assert notes[1] == ["zero throughout (|value| ≤ 1e-12 mm)"]
    assert notes[2] == ["zero throughout (|value| ≤ 1e-12 rad)"]


def test_mirror_symmetry_of_the_robot():
    robot = {"m_e": 1.0, "m_d": 1.0, "r_e": 2.0, "r_d": 2.0, "mismatch": 0.0}
    assert plots.mirror_symmetric(robot)
    assert plots.mirror_symmetric({**robot, "m_d": 3.0}, swept=("m_e", "m_d"))  # swept together: equal
    assert not plots.mirror_symmetric(robot, swept=("r_d",))
    assert not plots.mirror_symmetric({**robot, "r_d": 2.5})
    assert not plots.mirror_symmetric({**robot, "mismatch": 0.1})


def test_the_robot_outlines_are_scaled_to_what_the_figure_spans():
    """A 20 mm drive: the legs at 1/10 scale (a 4 mm triangle, a fifth of the span, not the 10 mm of 1/4); a
    run that hardly moves: 1/20 (the 2 mm floor), so that the outline stays visible."""

    def side(fig):  # type: ignore[no-untyped-def]
        outline = next(ln for ln in fig.axes[0].lines if len(ln.get_xdata()) == 4)  # the closed leg triangle
        xy = np.column_stack([outline.get_xdata(), outline.get_ydata()])
        return float(np.hypot(*(xy[0] - xy[2])))

    far = plots.closed_loop_plane({"neural": _driving(0.02)}, "title")
    assert "legs at 1/10 scale" in far.get_suptitle() and side(far) == pytest.approx(4.0)
    near = plots.closed_loop_plane({"neural": _driving(2e-4)}, "title")
    assert "legs at 1/20 scale" in near.get_suptitle() and side(near) == pytest.approx(2.0)
