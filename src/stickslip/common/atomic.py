"""Whole-or-absent file writes: a temporary name in the same folder, fsync, rename into place, fsync the folder.

A reader never sees a half-written file under its final name: after a crash, a kill or a full disk the final
name holds either the previous complete file or the new complete one. Leftover temporaries are named
``.<name>.tmp-<pid>-<random>`` (see :data:`TEMP_MARK`) and removed by :func:`remove_temporaries`.

Every file the package writes goes through :func:`write_bytes` (directly or through the helpers below), so a
test can inject a fault at one place (:func:`_write_chunk`). :func:`recording` collects the paths written.
"""

from __future__ import annotations

import contextlib
import io
import json
import math
import os
import secrets
from collections.abc import Iterator
from pathlib import Path
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:  # pragma: no cover
    import xarray as xr
    from matplotlib.figure import Figure

__all__ = [
    "CONVENTIONS",
    "TEMP_MARK",
    "json_safe",
    "recording",
    "remove_temporaries",
    "save_figure",
    "write_bytes",
    "write_json",
    "write_netcdf",
    "write_text",
]

TEMP_MARK = ".tmp-"
"""Marker in the names of temporary files (``.<final name>.tmp-<pid>-<hex>``)."""
_CHUNK = 1 << 20  # bytes per write call
_recorders: list[list[Path]] = []


def _write_chunk(fd: int, chunk: memoryview) -> None:
    """Write all of ``chunk`` to ``fd`` (the one place where data reaches the disk; tests hook it)."""
    while chunk:
        n = os.write(fd, chunk)
        chunk = chunk[n:]


def fsync_folder(folder: Path) -> None:
    """Flush a folder's entries (the rename) to disk; a no-op where folders cannot be opened."""
    try:
        fd = os.open(folder, os.O_RDONLY)
    except OSError:  # pragma: no cover - platforms without directory fds
        return
    try:
        os.fsync(fd)
    except OSError:  # pragma: no cover - some filesystems refuse fsync on folders
        pass
    finally:
        os.close(fd)


def write_bytes(path: str | Path, data: bytes | bytearray | memoryview, record: bool = True) -> Path:
    """Write ``data`` to ``path`` whole or not at all; returns the path.

    On any error (``OSError`` such as ENOSPC, or an interrupt) the temporary file is removed, the final name is
    untouched, and the error propagates. ``record=False``: not a result of the run (a cache file), so
    :func:`recording` does not list it.
    """
    path = Path(path)
    tmp = path.with_name(f".{path.name}{TEMP_MARK}{os.getpid()}-{secrets.token_hex(4)}")
    view = memoryview(data).cast("B")
    fd = os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o644)
    try:
        try:
            for start in range(0, len(view), _CHUNK):
                _write_chunk(fd, view[start : start + _CHUNK])
            os.fsync(fd)
        finally:
            os.close(fd)
        os.replace(tmp, path)
    except BaseException:
        with contextlib.suppress(OSError):
            os.unlink(tmp)
        raise
    fsync_folder(path.parent)
    for rec in _recorders if record else ():
        rec.append(path)
    return path


def write_text(path: str | Path, text: str) -> Path:
    """Write ``text`` (UTF-8) to ``path`` atomically."""
    return write_bytes(path, text.encode("utf-8"))


INFINITIES = {"inf": math.inf, "-inf": -math.inf}
"""How every JSON file of the project writes the infinities (JSON has none): the strings ``"inf"`` and
``"-inf"``. NaN is ``null``. One encoding in every file (metrics.json, summary.json, run.json, the sweeps' case
records), read back by :func:`read_json` and :func:`decode_float`."""


def json_safe(obj: Any) -> Any:
    """``obj`` for JSON: NaN as None (``null``), ±inf as ``"inf"``/``"-inf"`` (:data:`INFINITIES`), tuples as
    lists, keys as strings."""
    if isinstance(obj, dict):
        return {str(k): json_safe(v) for k, v in obj.items()}
    if isinstance(obj, list | tuple):
        return [json_safe(v) for v in obj]
    if isinstance(obj, float) and not math.isfinite(obj):
        return None if obj != obj else ("inf" if obj > 0 else "-inf")
    return obj


def decode_float(value: Any) -> float:
    """A number as :func:`json_safe` wrote it: ``null`` is NaN, ``"inf"``/``"-inf"`` the infinities (``"nan"``,
    which older case records hold, NaN)."""
    if value is None or value == "nan":
        return math.nan
    if isinstance(value, str) and value in INFINITIES:
        return INFINITIES[value]
    return float(value)


def _decode(obj: Any) -> Any:
    if isinstance(obj, dict):
        return {k: _decode(v) for k, v in obj.items()}
    if isinstance(obj, list):
        return [_decode(v) for v in obj]
    if isinstance(obj, str) and obj in INFINITIES:
        return INFINITIES[obj]
    return obj


def read_json(path: str | Path) -> Any:
    """A JSON file as :func:`write_json` wrote it, with ``"inf"``/``"-inf"`` read back as floats (``null`` stays
    None: the reader decides whether it means NaN)."""
    return _decode(json.loads(Path(path).read_text(encoding="utf-8")))


def write_json(path: str | Path, obj: Any) -> Path:
    """Write ``obj`` as indented JSON (:func:`json_safe`: NaN as ``null``, ±inf as ``"inf"``/``"-inf"``) to
    ``path`` atomically."""
    return write_text(path, json.dumps(json_safe(obj), indent=2, allow_nan=False) + "\n")


CONVENTIONS = "CF-1.8"
"""The ``Conventions`` attribute of every NetCDF file written (the metadata conventions they follow)."""


def write_netcdf(ds: xr.Dataset, path: str | Path, params: Any = None) -> Path:
    """Write ``ds`` as NetCDF (``engine="scipy"``) to ``path`` atomically, with ``Conventions`` = CF-1.8.

    ``params`` (a :class:`~stickslip.robot.params.RobotParams`), if given, adds every robot parameter as a global
    attribute ``param_<name>`` where the dataset does not already have one.
    """
    ds = ds.copy(deep=False)
    ds.attrs.setdefault("Conventions", CONVENTIONS)
    if params is not None:
        import dataclasses

        for name, value in dataclasses.asdict(params).items():
            ds.attrs.setdefault(f"param_{name}", value)
    return write_bytes(path, bytes(ds.to_netcdf(None, engine="scipy")))


def save_figure(fig: Figure, path: str | Path, dpi: int = 130) -> Path:
    """Write ``fig`` as PNG to ``path`` atomically."""
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=dpi, bbox_inches="tight")
    return write_bytes(path, buf.getbuffer())


@contextlib.contextmanager
def recording() -> Iterator[list[Path]]:
    """Collect the final paths of every file written through this module inside the ``with`` block."""
    written: list[Path] = []
    _recorders.append(written)
    try:
        yield written
    finally:
        _recorders.remove(written)


def remove_temporaries(folder: str | Path) -> list[Path]:
    """Delete leftover temporary files (from a killed writer) in ``folder``; returns what was removed."""
    removed: list[Path] = []
    folder = Path(folder)
    if not folder.is_dir():
        return removed
    for p in folder.iterdir():
        if p.name.startswith(".") and TEMP_MARK in p.name and p.is_file():
            with contextlib.suppress(OSError):
                p.unlink()
                removed.append(p)
    return removed
