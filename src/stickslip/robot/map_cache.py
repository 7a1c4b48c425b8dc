"""Maps kept on disk, so that a robot's map is computed once, not once per process and run.

A phase map (:func:`stickslip.robot.maps.phase_map`) costs seconds of plant simulation per robot, and the same
robots' maps are asked for again and again: by every closed loop that allocates from the nominal map, by every
sweep worker, by the benchmark's limit part (the 21 robots of the μ drift) in every run of it; the motion map
behind the motion primitives (:func:`stickslip.control.allocation.primitives`) likewise. They are a pure
function of the robot, the grid and the code that computes them, so :func:`stickslip.robot.maps.cached_phase_map`
and :func:`stickslip.robot.maps.cached_motion_map` keep each one as a small NetCDF file, named by a key over all
three:

- the robot's parameters (every field of :class:`~stickslip.robot.params.RobotParams`, exactly);
- the kind of map and its grid (for a phase map: voltage magnitudes [V] and the number of relations);
- a fingerprint of the code: the syntax of the modules that compute a map (parameters, actuator, plant, maps),
  docstrings and comments left out. Any change to their code gives new keys; old files are simply not read
  again.

The folder is ``$STICKSLIP_CACHE_DIR`` if set, else ``$XDG_CACHE_HOME/stickslip/maps``, else
``~/.cache/stickslip/maps``; ``STICKSLIP_CACHE_DIR=off`` (or empty) turns the disk cache off. A file that cannot
be read (truncated, another format, a key that does not match its name) is ignored and computed again; a write
that fails (a read-only or full disk) leaves the cache as it was and the result unchanged. Writes are whole or
absent (:mod:`stickslip.common.atomic`), so processes that compute one map at once do not corrupt it. To clear
the cache, delete the folder.
"""

from __future__ import annotations

import ast
import dataclasses
import functools
import hashlib
import io
import json
import os
from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING, Any

from stickslip.robot.params import RobotParams

if TYPE_CHECKING:  # pragma: no cover
    import xarray as xr

__all__ = ["CACHE_ENV", "cache_dir", "cached", "code_fingerprint", "load", "map_key", "save", "source_fingerprint"]

CACHE_ENV = "STICKSLIP_CACHE_DIR"
"""Environment variable naming the cache folder (``off`` or empty: no disk cache)."""
_OFF = {"", "0", "off", "none", "no", "false"}
_FORMAT = "stickslip-map/1"
_SOURCES = ("params.py", "actuator.py", "plant.py", "maps.py")
"""The modules (of :mod:`stickslip.robot`) whose code computes a phase map: part of every key."""


def cache_dir() -> Path | None:
    """The folder of the disk cache, or None when it is turned off (see the module docstring)."""
    value = os.environ.get(CACHE_ENV)
    if value is not None:
        return None if value.strip().lower() in _OFF else Path(value).expanduser()
    base = os.environ.get("XDG_CACHE_HOME") or str(Path.home() / ".cache")
    return Path(base) / "stickslip" / "maps"


@functools.lru_cache(maxsize=1)
def code_fingerprint() -> str:
    """:func:`source_fingerprint` of the modules that compute a map (:data:`_SOURCES`, as installed)."""
    here = Path(__file__).resolve().parent
    return source_fingerprint({name: (here / name).read_text(encoding="utf-8") for name in _SOURCES})


def source_fingerprint(sources: dict[str, str]) -> str:
    """SHA-256 (hex) of Python ``sources`` (name: text): their syntax trees without docstrings, so that a comment
    or a docstring changes nothing, and any change to the code does."""
    h = hashlib.sha256(_FORMAT.encode())
    for name, text in sorted(sources.items()):
        tree = ast.parse(text)
        for node in ast.walk(tree):
            body = getattr(node, "body", None)
            if (isinstance(node, ast.Module | ast.ClassDef | ast.FunctionDef | ast.AsyncFunctionDef) and body
                    and isinstance(body[0], ast.Expr) and isinstance(body[0].value, ast.Constant)
                    and isinstance(body[0].value.value, str)):  # fmt: skip
                node.body = body[1:] or [ast.Pass()]
        h.update(name.encode())
        h.update(ast.dump(tree).encode())
    return h.hexdigest()


def map_key(kind: str, params: RobotParams, grid: dict[str, Any]) -> str:
    """The cache key of a map: SHA-256 (hex, 32 digits) over its ``kind``, the robot's parameters (exact
    ``repr`` of every float), its ``grid`` (keyword arguments) and :func:`code_fingerprint`."""
    text = json.dumps(
        {"format": _FORMAT, "code": code_fingerprint(), "kind": kind,
         "grid": {k: repr(v) for k, v in grid.items()},
         "params": {k: repr(v) for k, v in dataclasses.asdict(params).items()}},
        sort_keys=True,
    )  # fmt: skip
    return hashlib.sha256(text.encode()).hexdigest()[:32]


def _path(kind: str, key: str) -> Path | None:
    folder = cache_dir()
    return None if folder is None else folder / f"{kind}-{key}.nc"


def load(kind: str, params: RobotParams, grid: dict[str, Any]) -> xr.Dataset | None:
    """The cached map of this kind, robot and grid, or None (not cached, cache off, or a file that cannot be
    read)."""
    import xarray as xr

    key = map_key(kind, params, grid)
    path = _path(kind, key)
    if path is None or not path.is_file():
        return None
    try:
        with xr.open_dataset(io.BytesIO(path.read_bytes()), engine="scipy") as ds:
            ds = ds.load()
    except Exception:  # any unreadable file is a miss, computed again
        return None
    if ds.attrs.get("cache_key") != key or ds.attrs.get("cache_format") != _FORMAT:
        return None
    ds.attrs = {k: v for k, v in ds.attrs.items() if not k.startswith("cache_")}
    return ds


def save(ds: xr.Dataset, kind: str, params: RobotParams, grid: dict[str, Any]) -> Path | None:
    """Keep map ``ds`` of this kind, robot and grid; returns the file, or None (cache off, or the write
    failed)."""
    from stickslip.common.atomic import write_bytes

    key = map_key(kind, params, grid)
    path = _path(kind, key)
    if path is None:
        return None
    out = ds.copy(deep=False)
    out.attrs = {**ds.attrs, "cache_key": key, "cache_format": _FORMAT}
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        return write_bytes(path, bytes(out.to_netcdf(None, engine="scipy")), record=False)
    except OSError:
        return None


def cached(kind: str, compute: Callable[..., xr.Dataset], params: RobotParams, **grid: Any) -> xr.Dataset:
    """``compute(params, **grid)``, read from the disk cache when it holds it, else computed and kept."""
    kept = load(kind, params, grid)
    if kept is not None:
        return kept
    ds = compute(params, **grid)
    save(ds, kind, params, grid)
    return ds
