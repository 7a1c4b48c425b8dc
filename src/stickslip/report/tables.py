"""Tables of the report as data: typed cells, the units the figures use, and the rules that keep a table
readable on a page (no all-zero or duplicate tables, wide ones transposed or split).

A :class:`Table` holds values, not text: :func:`fmt` writes a cell at four significant digits when it is
rendered (:mod:`stickslip.report.html`, or Markdown by :func:`to_markdown`), and numbers are right-aligned.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

__all__ = ["DISPLAY_UNITS", "MAX_COLUMNS", "Table", "display_unit", "fmt", "humanise", "is_number", "scaled",
           "tidy", "to_markdown"]  # fmt: skip

Cell = str | float | int | bool | None
"""A table cell: text, a number (formatted when rendered) or None (shown as '–')."""

MAX_COLUMNS = 10
"""Columns of a table that fits a page 1400 px wide; a wider one is transposed or split (:func:`fit`)."""

DISPLAY_UNITS: dict[str, tuple[str, float]] = {
    "m": ("mm", 1e3),
    "m/s": ("mm/s", 1e3),
    "m s": ("mm s", 1e3),
    "m² s": ("mm² s", 1e6),
    "kg": ("g", 1e3),
    "kg m²": ("g mm²", 1e9),
    "m/V": ("mm/V", 1e3),
}
"""The unit a table shows for a SI unit (the unit of the figures), and the factor from the SI value."""


def display_unit(unit: str | None) -> tuple[str, float]:
    """The unit shown for SI ``unit`` and the factor that converts a value to it (``("", 1)`` for none)."""
    if not unit or unit == "1":
        return "", 1.0
    return DISPLAY_UNITS.get(unit, (unit, 1.0))


def scaled(value: Any, scale: float) -> Any:
    """A number times ``scale`` (to the unit shown, :func:`display_unit`); anything else (None, text) as it is."""
    numeric = isinstance(value, int | float) and not isinstance(value, bool)
    return value * scale if numeric and scale != 1.0 else value


_WORDS = {"iae": "IAE", "ise": "ISE", "mu": "μ", "phi": "φ", "rms": "RMS", "rmse": "RMSE", "pid": "PID"}


def humanise(name: str) -> str:
    """A variable name as a header: words instead of underscores, IAE/ISE/RMS capitalised, Greek letters."""
    words = [_WORDS.get(w.lower(), w) for w in name.replace("_", " ").split(" ")]
    return " ".join(words)


@dataclass(frozen=True)
class Table:
    """A table: ``header`` and ``rows`` of cells, a ``title`` (what it shows) and a ``note`` below it.

    ``groups`` spans a row of labels above the header: ``[(label, columns), ...]`` covering every column
    (e.g. "IAE [mm s]" over "neural", "fixed"); ``tips`` are the header cells' explanations (shown on hover)."""

    title: str
    header: list[str]
    rows: list[list[Cell]]
    note: str = ""
    groups: list[tuple[str, int]] = field(default_factory=list)
    tips: list[str] = field(default_factory=list)


def is_number(cell: Cell) -> bool:
    """A numeric cell (right-aligned): an int or float, not a bool; None counts as one (shown as '–')."""
    return cell is None or (isinstance(cell, int | float) and not isinstance(cell, bool))


def fmt(value: Any, digits: int = 4) -> str:
    """A cell's text: numbers at ``digits`` significant digits (fixed point from 0.001 to 10⁶; no trailing
    zeros), None/NaN as '–', ±∞ as '∞', lists shortened."""
    if value is None:
        return "–"
    if isinstance(value, bool):
        return "yes" if value else "no"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        if math.isnan(value):
            return "–"
        if math.isinf(value):
            return "∞" if value > 0 else "−∞"
        if value == 0:
            return "0"
        mag = math.floor(math.log10(abs(value)))
        if -3 <= mag < 6:
            text = f"{value:.{max(digits - 1 - mag, 0)}f}"
            return text.rstrip("0").rstrip(".") if "." in text else text
        mantissa, _, exponent = f"{value:.{digits - 1}e}".partition("e")
        return f"{mantissa.rstrip('0').rstrip('.')}e{int(exponent)}"
    if isinstance(value, list | tuple):
        shown = ", ".join(fmt(v, digits) for v in value[:6])
        return f"[{shown}{', …' if len(value) > 6 else ''}]"
    return str(value)


def _header_text(t: Table) -> list[str]:
    """The header with each group's label in front (a header of one row)."""
    if not t.groups:
        return list(t.header)
    out: list[str] = []
    for label, span in t.groups:
        for h in t.header[len(out) : len(out) + span]:
            out.append(f"{label}: {h}" if label and h else (label or h))
    return out


def to_markdown(t: Table) -> str:
    """``t`` as a Markdown pipe table, its note as the paragraph below."""
    lines = ["| " + " | ".join(_header_text(t)) + " |", "|" + "---|" * len(t.header)]
    lines += ["| " + " | ".join(fmt(c) for c in row) + " |" for row in t.rows]
    return "\n".join(lines + ([f"\n{t.note}"] if t.note else []))


def _zero(cell: Cell) -> bool:
    return cell is None or (is_number(cell) and (cell == 0 or (isinstance(cell, float) and math.isnan(cell))))


def _data_columns(t: Table) -> range:
    """The columns that hold values: all but a first column of labels."""
    labels = bool(t.rows) and not all(is_number(row[0]) for row in t.rows)
    return range(1 if labels else 0, len(t.header))


def all_zero(t: Table) -> bool:
    """Every value of the table is 0 or missing (its label column aside)."""
    cols = _data_columns(t)
    return all(_zero(row[j]) for row in t.rows for j in cols)


def transpose(t: Table) -> Table:
    """Rows become columns: the first column's cells become the header."""
    header = [t.header[0], *[fmt(row[0]) for row in t.rows]]
    labels = _header_text(t)
    rows: list[list[Cell]] = [[labels[j], *[row[j] for row in t.rows]] for j in range(1, len(t.header))]
    return Table(t.title, header, rows, t.note)


def split(t: Table, width: int = MAX_COLUMNS) -> list[Table]:
    """Tables of at most ``width`` columns, each with the first column (the row labels) again."""
    per = max(width - 1, 1)
    parts = []
    labels = _header_text(t)
    for k, start in enumerate(range(1, len(t.header), per)):
        cols = [0, *range(start, min(start + per, len(t.header)))]
        parts.append(Table(f"{t.title} ({k + 1} of {math.ceil((len(t.header) - 1) / per)})",
                           [labels[j] for j in cols], [[row[j] for j in cols] for row in t.rows],
                           t.note if start + per >= len(t.header) else "",
                           tips=[t.tips[j] for j in cols] if t.tips else []))  # fmt: skip
    return parts


def fit(t: Table, width: int = MAX_COLUMNS) -> list[Table]:
    """``t`` if it fits ``width`` columns, else transposed (when that fits), else split."""
    if len(t.header) <= width:
        return [t]
    if len(t.rows) + 1 <= width:
        return [transpose(t)]
    return split(t, width)


def tidy(tables: Sequence[Table], width: int = MAX_COLUMNS) -> list[Table]:
    """What a reader should see of ``tables``: all-zero tables left out (named in a note on the last table kept;
    when every table is zero, the first is kept), duplicates left out, wide ones fitted to ``width`` columns."""
    kept: list[Table] = []
    seen: set[tuple[Any, ...]] = set()
    zero: list[str] = []
    for t in tables:
        key = (tuple(t.header), tuple(tuple(fmt(c) for c in row) for row in t.rows))
        if key in seen:
            continue
        seen.add(key)
        if t.rows and all_zero(t):
            zero.append(t.header[0] if t.header and t.header[0] else t.title)
            continue
        kept += fit(t, width)
    if zero and not kept:  # nothing else: the zeros are the result
        return [fit(t, width)[0] for t in tables[:1]]
    if zero:
        last = kept[-1]
        said = "; ".join(zero)
        kept[-1] = dataclasses.replace(last, note=(last.note + " " if last.note else "")
                                       + f"Zero at every point, so not shown as a table: {said}.")  # fmt: skip
    return kept
