"""The report's tables as data: cells at four significant digits, the figures' units, no all-zero or duplicate
tables, wide ones fitted to the page; the closed-loop tables built from the results, not from Markdown; every
figure's caption says what it shows."""

from __future__ import annotations

import math

import pytest

from stickslip.report.captions import caption
from stickslip.report.closed_loop import closed_loop_tables
from stickslip.report.html import table_html
from stickslip.report.summary import ClosedLoopResults
from stickslip.report.tables import MAX_COLUMNS, Table, display_unit, fmt, humanise, tidy, to_markdown


@pytest.mark.parametrize(
    ("value", "text"),
    [(1.004, "1.004"), (32.6, "32.6"), (0.36, "0.36"), (72514.3, "72514"), (4.37e-4, "4.37e-4"), (1e7, "1e7"),
     (100.0, "100"), (0.0, "0"), (-2.5, "-2.5"), (math.inf, "∞"), (math.nan, "–"), (None, "–"), (3, "3"),
     (True, "yes"), ("++", "++"), (0.123456, "0.1235")],
)  # fmt: skip
def test_numbers_keep_four_significant_digits(value: object, text: str) -> None:
    assert fmt(value) == text


def test_si_units_become_the_figures_units() -> None:
    assert display_unit("m") == ("mm", 1e3) and display_unit("m s") == ("mm s", 1e3)
    assert display_unit("kg") == ("g", 1e3) and display_unit("rad/s") == ("rad/s", 1.0)
    assert display_unit(None) == ("", 1.0) and display_unit("1") == ("", 1.0)
    assert humanise("iae_after_change") == "IAE after change" and humanise("mu") == "μ"


def test_numbers_are_right_aligned_and_text_is_not() -> None:
    page = table_html(Table("t", ["name", "value"], [["a", 1.0], ["b", None]]))
    assert '<td>a</td><td class="num">1</td>' in page and '<td class="num">–</td>' in page


def test_all_zero_and_duplicate_tables_are_left_out_and_said() -> None:
    speed = Table(
        "per drive", ["speed [mm/s]: drive \\ μ", "0.1", "0.2"], [["3 V", 1.5, 2.5], ["455 rad/s", 9.0, 8.0]]
    )
    zeros: list[list[object]] = [["3 V", 0.0, 0.0], ["455 rad/s", 0.0, None]]
    lateral = Table("per drive", ["lateral rate [mm/s]: drive \\ μ", "0.1", "0.2"], zeros)  # type: ignore[arg-type]
    kept = tidy([speed, lateral, speed])
    assert [t.header[0] for t in kept] == [speed.header[0]]
    assert "Zero at every point" in kept[0].note and "lateral rate [mm/s]" in kept[0].note
    assert tidy([lateral]) == [lateral]  # when every table is zero, the zeros are the result


def test_wide_tables_are_transposed_or_split_to_fit_the_page() -> None:
    header = ["controller", *[f"m{j}" for j in range(16)]]
    wide = Table("metrics", header, [["neural", *range(16)], ["fixed", *range(16, 32)]])
    (t,) = tidy([wide])
    assert t.header == ["controller", "neural", "fixed"] and len(t.rows) == 16 and t.rows[3] == ["m3", 3, 19]
    tall = Table("grid", header, [[f"r{i}", *range(16)] for i in range(12)], note="below")
    parts = tidy([tall])
    assert len(parts) == 2 and all(len(p.header) <= MAX_COLUMNS for p in parts)
    assert all(p.header[0] == "controller" for p in parts) and parts[-1].note == "below" and parts[0].note == ""
    assert sum(len(p.header) - 1 for p in parts) == 16


def test_markdown_of_a_table_with_grouped_columns() -> None:
    t = Table("t", ["variant", "mean", "worst"], [["neural", 1.25, math.nan]], "A note.", [("", 1), ("IAE", 2)])
    assert (
        to_markdown(t) == "| variant | IAE: mean | IAE: worst |\n|---|---|---|\n| neural | 1.25 | – |\n\nA note."
    )
    assert '<th colspan="2" class="group">IAE</th>' in table_html(t)


def _record(name: str, loop: str, iae: float, after: tuple | None = None) -> dict:
    return {"scenario": name, "path": None,
            "main": {"loop": loop, "iae": (iae, 2 * iae, 3 * iae), "after": after, "sse": (6.5e-6, 4.4e-6),
                     "arrival": (3.07, None), "stall": (0.0, 0.5)},
            "limit": {lp: {"iae": iae / 2, "ratio": (2.0, 4.0)} for lp in ("translation", "rotation")},
            }  # fmt: skip


def test_closed_loop_tables_come_from_the_results_in_the_figures_units() -> None:
    records = [_record("translate", "translation", 0.0326), _record("rotate", "rotation", 0.18),
               _record("robust-mass", "translation", 0.064, (0.046, 0.047))]  # fmt: skip
    res = ClosedLoopResults(records, ["goto (no manifest)"])
    trans, rot = closed_loop_tables(res)
    assert trans.header[2:5] == ["IAE [mm s]", "IAE / robot's limit", "IAE after the change [mm s]"]
    assert "IAE after the change [rad s]" not in rot.header  # no rotation scenario changes its plant
    assert trans.rows[0][:5] == ["translate", "neural self-tuning PID", pytest.approx(32.6), 2.0, None]
    assert trans.rows[0][5] == pytest.approx(0.0065) and trans.rows[1][6] is None  # never in the band: –
    assert [r[1] for r in trans.rows[2:4]] == ["hand design (fixed PID at the tuning's start gains)",
                                               "the robot's limit"]  # fmt: skip
    assert trans.rows[2][2] == pytest.approx(97.8) and trans.rows[3][2:4] == [pytest.approx(16.3), 1.0]
    assert trans.rows[4][4] == pytest.approx(46.0) and rot.rows[0][2] == 0.18
    assert "±0.2 mm" in trans.note and "±0.01 rad" in rot.note and "goto (no manifest)" in rot.note


def test_every_kind_of_figure_has_a_caption_that_says_what_it_shows() -> None:
    assert caption("translate", "translate_tracking.png").startswith("The main loop's reference and response")
    assert "±0.2 mm" in caption("goto", "goto_tracking.png")
    assert caption("mass", "mass_3V.png").startswith("X, Y and φ against time for each value swept")
    assert caption("identifier-check", "premise.png").startswith("The premise of eq 16")
    assert caption("motion-map", "motion-map.png", "steady forward speed over the square") == (
        "Steady forward speed over the square."
    )
    assert caption("siso-suite", "siso-suite_gain-step.png", "neural PID on SISO plants") == (
        "Neural PID on SISO plants: the gain step case."
    )


def test_rounding_noise_in_a_netcdf_table_is_zero_and_tags_have_one_pair_of_brackets(tmp_path) -> None:
    import numpy as np
    import xarray as xr

    from stickslip.report.data import ExperimentData, netcdf_tables
    from stickslip.report.html import _contents

    path = tmp_path / "m.nc"
    yaw = ("V_e", np.array([0.25, 7.1e-19, -4.8e-18]), {"units": "rad/s"})
    xr.Dataset({"yaw_rate": yaw}, coords={"V_e": ("V_e", [1.0, 2.0, 3.0], {"units": "V"})}).to_netcdf(path)
    (t,) = netcdf_tables(path)
    assert [row[1] for row in t.rows] == [0.25, 0.0, 0.0]
    toc = _contents(
        [ExperimentData("benchmark", paper="(benchmark)"), ExperimentData("rotate", paper="Figs 16-19")]
    )
    assert "<small>(benchmark)</small>" in toc and "((" not in toc and "<small>(Figs 16-19)</small>" in toc
