"""The report's closed-loop tables, built from the scenarios' results
(:func:`~stickslip.report.summary.closed_loop_results`), in the units of the figures: one table per loop, a row
per scenario and controller."""

from __future__ import annotations

from typing import Any

from stickslip.control.metrics import BANDS, LOOP_UNITS
from stickslip.report.summary import LIMIT_NOTE, PATH_SCALES, ClosedLoopResults
from stickslip.report.tables import Cell, Table, scaled

__all__ = ["closed_loop_tables"]

_CONTROLLERS = (("neural", "neural self-tuning PID"), ("fixed", "fixed PID, tuned offline"))


def _loop_table(loop: str, records: list[dict[str, Any]]) -> Table:
    iae_unit, iae_scale, err_unit, err_scale = LOOP_UNITS[loop]
    band = BANDS[loop] * err_scale
    header = ["scenario", "controller", f"IAE [{iae_unit}]", "IAE / robot's limit",
              f"IAE after the change [{iae_unit}]", f"steady-state error [{err_unit}]", "in the band from [s]",
              "stall [s]"]  # fmt: skip
    rows: list[list[Cell]] = []
    for r in records:
        m, limit = r["main"], (r["limit"] or {}).get(loop)
        for k, (_, name) in enumerate(_CONTROLLERS):
            rows.append([r["scenario"], name, scaled(m["iae"][k], iae_scale),
                         None if limit is None else limit["ratio"][k],
                         None if m["after"] is None else scaled(m["after"][k], iae_scale),
                         scaled(m["sse"][k], err_scale), m["arrival"][k], m["stall"][k]])  # fmt: skip
        rows.append([r["scenario"], "hand design (fixed PID at the tuning's start gains)",
                     scaled(m["iae"][2], iae_scale), None, None, None, None, None])  # fmt: skip
        if limit is not None:
            rows.append([r["scenario"], "the robot's limit", scaled(limit["iae"], iae_scale), 1.0, None, None,
                         None, None])  # fmt: skip
    if all(row[4] is None for row in rows):  # no scenario of this loop changes its plant
        header.pop(4)
        rows = [row[:4] + row[5:] for row in rows]
    what = "x, the body-axis position" if loop == "translation" else "φ, the heading"
    note = (f"The main loop tracks {what}. In the band: from when its error stays within ±{band:g} {err_unit} to "
            "the end. Stall: time with the error outside the band, a motor turning and the robot not moving. "
            + LIMIT_NOTE)  # fmt: skip
    title = f"{loop.capitalize()} scenarios: each controller on the same robot and reference"
    return Table(title, header, rows, note)


def _path_table(records: list[dict[str, Any]]) -> Table:
    header = ["scenario", "controller", "path run [%]", "cross-track RMS [mm]", "cross-track max [mm]",
              "distance to the end at the end [mm]", "within 0.5 mm of the end from [s]",
              "heading error at the end [rad]", "complete at [s]", "complete for good from [s]",
              "plan's minimum time [s]", "complete / plan"]  # fmt: skip
    rows: list[list[Cell]] = []
    for r in records:
        for k, (_, name) in enumerate(_CONTROLLERS):
            rows.append(
                [r["scenario"], name, *[scaled(pair[k], PATH_SCALES[key]) for key, pair in r["path"].items()]]
            )
    return Table("Path scenarios: the guidance loop on each controller", header, rows,
                 "– : never (the robot did not come within 0.5 mm of the end, or did not arrive), or no plan (the "
                 "line-of-sight guidance). Complete: run to the end, within 0.5 mm of it and 0.05 rad of a final "
                 "heading. The plan's minimum time: the fastest way along the path at the rates the robot's map "
                 "offers with no sideslip.")  # fmt: skip


def closed_loop_tables(res: ClosedLoopResults) -> list[Table]:
    """The translation and rotation scenarios' tables and the path scenarios' table (those that have rows),
    and the incomplete scenarios in the last table's note."""
    tables = []
    for loop in ("translation", "rotation"):
        records = [r for r in res.records if r["main"] and r["main"]["loop"] == loop]
        if records:
            tables.append(_loop_table(loop, records))
    paths = [r for r in res.records if r["path"]]
    if paths:
        tables.append(_path_table(paths))
    if res.incomplete and tables:
        last = tables[-1]
        tables[-1] = Table(last.title, last.header, last.rows,
                           f"{last.note} Incomplete, not in the tables (rerun with --resume): "
                           f"{'; '.join(res.incomplete)}.")  # fmt: skip
    return tables
