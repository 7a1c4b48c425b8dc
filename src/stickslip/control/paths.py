"""Paths a user gives the guidance loop: waypoints, a CSV file of samples, a figure eight.

Every builder returns a :class:`~stickslip.control.guidance.Path` (SI units) after the same checks: finite
points, at least two, and no two consecutive points closer than :data:`MIN_SPACING` (10 µm: below the
filtered pose's resolution, where the line-of-sight bearing of a segment is noise). The texts a user writes
are in millimetres, as the figures are: ``"0,0; 10,0; 10,10"``.
"""

from __future__ import annotations

import csv
import math
from dataclasses import dataclass
from pathlib import Path as FilePath

import numpy as np
from numpy.typing import ArrayLike, NDArray

from stickslip.common.validation import ParameterError, check_int, check_real
from stickslip.control.guidance import Path

__all__ = ["MAX_FILE_BYTES", "MAX_POINTS", "MIN_SPACING", "PathSamples", "figure_eight", "parse_waypoints",
           "polyline", "read_path_csv"]  # fmt: skip

MIN_SPACING = 1e-5
"""Closest two consecutive points of a path may be [m] (10 µm)."""
MAX_POINTS = 100_000
"""Most points a path may have."""
MAX_FILE_BYTES = 20_000_000
"""Largest path file read [bytes]."""
MAX_EXTENT = 1.0
"""Largest |x| or |y| of a path's point [m] (as goto's goal)."""
_MM = 1e-3


def _checked(points: ArrayLike, what: str) -> NDArray[np.float64]:
    """``points`` as an (n, 2) array [m], refused with ``what`` named: not finite, fewer than 2, too many, or
    two consecutive points closer than :data:`MIN_SPACING`."""
    try:
        pts = np.asarray(points, dtype=np.float64)
    except (TypeError, ValueError):
        raise ParameterError(f"{what}: not (x, y) pairs of numbers") from None
    if pts.ndim != 2 or pts.shape[1] != 2:
        raise ParameterError(f"{what}: shape {pts.shape}; allowed: (x, y) pairs")
    if pts.shape[0] < 2:
        raise ParameterError(f"{what}: {pts.shape[0]} point; allowed: at least 2 points")
    if pts.shape[0] > MAX_POINTS:
        raise ParameterError(f"{what}: {pts.shape[0]} points; allowed: at most {MAX_POINTS}")
    bad = np.flatnonzero(~np.isfinite(pts).all(axis=1))
    if bad.size:
        raise ParameterError(f"{what}: point {bad[0] + 1} is {pts[bad[0]].tolist()}; allowed: finite numbers")
    far = np.flatnonzero(np.abs(pts).max(axis=1) > MAX_EXTENT)
    if far.size:
        k = int(far[0])
        raise ParameterError(f"{what}: point {k + 1} is ({pts[k, 0] * 1e3:g}, {pts[k, 1] * 1e3:g}) mm; allowed: "
                             f"|x|, |y| <= {MAX_EXTENT * 1e3:g} mm")  # fmt: skip
    gaps = np.hypot(*np.diff(pts, axis=0).T)
    close = np.flatnonzero(gaps < MIN_SPACING)
    if close.size:
        k = int(close[0])
        raise ParameterError(
            f"{what}: points {k + 1} and {k + 2} are {gaps[k] * 1e6:.4g} µm apart; allowed: at least "
            f"{MIN_SPACING * 1e6:g} µm (the pose's resolution)"
        )
    return pts


def polyline(points: ArrayLike, *, closed: bool = False, heading: float | None = None,
             **options: object) -> Path:  # fmt: skip
    """A path through ``points`` (n, 2) [m] in order, checked (module docstring); ``closed`` joins the last
    point to the first, ``heading`` [rad] is the final heading of an open one; ``options``: :class:`Path`'s."""
    pts = _checked(points, "path")
    if closed and np.hypot(*(pts[-1] - pts[0])) < MIN_SPACING:
        pts = pts[:-1]  # the first point given again at the end: the loop closes there anyway
        if pts.shape[0] < 2:
            raise ParameterError("path: a closed path needs at least 2 distinct points")
    return Path(tuple(map(tuple, pts.tolist())), closed=closed, heading=heading, **options)  # type: ignore[arg-type]


def parse_waypoints(text: str) -> NDArray[np.float64]:
    """Waypoints ``"x,y; x,y; ..."`` [mm] as an (n, 2) array [m], checked (module docstring)."""
    if not isinstance(text, str) or not text.strip():
        raise ParameterError(f"option waypoints = {text!r}; allowed: 'x,y; x,y; ...' in mm, at least 2 points")
    pts = []
    pairs = text.strip().rstrip(";").split(";")  # a trailing ';' ends the list
    for k, pair in enumerate(pairs):
        parts = [p.strip() for p in pair.split(",")]
        if len(parts) != 2:
            raise ParameterError(f"option waypoints: point {k + 1} = {pair.strip()!r}; allowed: 'x,y' in mm")
        try:
            pts.append([float(parts[0]) * _MM, float(parts[1]) * _MM])
        except ValueError:
            raise ParameterError(f"option waypoints: point {k + 1} = {pair.strip()!r} is not two numbers; "
                                 "allowed: 'x,y' in mm") from None  # fmt: skip
    return _checked(pts, "option waypoints")


@dataclass(frozen=True)
class PathSamples:
    """A path file's samples: ``points`` (n, 2) [m] and, for a (t, x, y) file, their ``times`` (n) [s]."""

    points: NDArray[np.float64]
    times: NDArray[np.float64] | None = None


def read_path_csv(file: str | FilePath) -> PathSamples:
    """A CSV file of (x, y) [mm] or (t, x, y) [s, mm] rows, comma-separated; a first line of names (two or more,
    no number among them), blank lines and ``#`` comments are skipped, a UTF-8 byte-order mark is allowed.
    Refused, naming the file and the line: unreadable or not a file, other column counts, text, NaN/inf, fewer
    than 2 points, times not increasing, points closer than :data:`MIN_SPACING` or beyond :data:`MAX_EXTENT`."""
    if not isinstance(file, str | FilePath) or not str(file).strip():
        raise ParameterError(f"option file = {file!r}; allowed: the name of a CSV file")
    path = FilePath(file)
    what = f"option file = {str(file)!r}"
    try:
        size = path.stat().st_size
    except OSError as err:
        raise ParameterError(f"{what} cannot be read ({err.strerror})") from None
    if not path.is_file():
        raise ParameterError(f"{what} is not a file; allowed: a CSV file of x,y or t,x,y rows")
    if size > MAX_FILE_BYTES:
        raise ParameterError(f"{what}: {size / 1e6:.3g} MB; allowed: at most {MAX_FILE_BYTES / 1e6:g} MB")
    try:
        with path.open(newline="", encoding="utf-8-sig") as fh:
            rows = [(k + 1, [c.strip() for c in r]) for k, r in enumerate(csv.reader(fh))
                    if r and "".join(r).strip() and not r[0].lstrip().startswith("#")]  # fmt: skip
    except (OSError, UnicodeDecodeError) as err:
        raise ParameterError(f"{what} cannot be read ({getattr(err, 'strerror', None) or err})") from None
    if rows and len(rows[0][1]) >= 2 and not any(_number(c) for c in rows[0][1]):
        rows = rows[1:]  # a line of names
    if len(rows) > MAX_POINTS:
        raise ParameterError(f"{what}: {len(rows)} rows; allowed: at most {MAX_POINTS}")
    allowed = "allowed: x,y or t,x,y numbers separated by commas on every line"
    values = []
    for line, row in rows:
        if len(row) not in (2, 3) or len(row) != len(rows[0][1]):
            hint = (
                " (separate the columns with commas)" if len(row) == 1 and any(c in row[0] for c in ";\t ") else ""
            )
            raise ParameterError(f"{what}: line {line} = {','.join(row)!r} has {len(row)} column"
                                 f"{'s' if len(row) != 1 else ''}{hint}; {allowed}")  # fmt: skip
        try:
            values.append([float(c) for c in row])
        except ValueError:
            raise ParameterError(f"{what}: line {line} = {','.join(row)!r} is not numbers; {allowed}") from None
    if not values:
        raise ParameterError(f"{what}: no rows of numbers; allowed: at least 2 points, x,y or t,x,y")
    data = np.asarray(values, dtype=np.float64)
    if not np.all(np.isfinite(data)):
        k = int(np.flatnonzero(~np.isfinite(data).all(axis=1))[0])
        raise ParameterError(f"{what}: line {rows[k][0]} has NaN or inf; allowed: finite numbers")
    times = None
    if data.shape[1] == 3:
        times = data[:, 0]
        if np.any(np.diff(times) <= 0.0):
            k = int(np.flatnonzero(np.diff(times) <= 0.0)[0]) + 1
            raise ParameterError(f"{what}: time at line {rows[k][0]} does not increase; allowed: increasing t [s]")
        data = data[:, 1:]
    return PathSamples(_checked(data * _MM, what), times)


def _number(cell: str) -> bool:
    try:
        float(cell)
    except ValueError:
        return False
    return True


def figure_eight(lobe: float, *, n: int = 96, **options: object) -> Path:
    """A closed figure eight of two lobes ``lobe`` [m] wide each, side by side along x, through the origin and
    leaving it along +x (the robot's start heading): the curve (lobe sin s, lobe/2 sin s cos s), s in [0, 2π),
    turned so that its tangent at the origin is +x; ``n`` points."""
    if "closed" in options:
        raise ParameterError("figure_eight: a figure eight is closed; allowed: no closed= keyword")
    lobe = check_real("figure-eight size", lobe, low=0.0, low_open=True, high=1.0)
    n = check_int("figure-eight n", n, low=16, high=MAX_POINTS)
    s = np.arange(n) * (2.0 * math.pi / n)
    pts = np.column_stack([lobe * np.sin(s), 0.5 * lobe * np.sin(s) * np.cos(s)])
    turn = -math.atan2(0.5, 1.0)  # the tangent at s = 0 is (lobe, lobe / 2)
    c, sn = math.cos(turn), math.sin(turn)
    pts = pts @ np.array([[c, sn], [-sn, c]])
    return polyline(pts, closed=True, **options)  # type: ignore[arg-type]
