"""``stickslip list``: every experiment and its options, and a disk cache of that text.

Listing the experiments means importing every catalogue, and with them the numerical stack (NumPy, SciPy,
xarray, Numba, matplotlib): about 2 s. The text is a pure function of the installed code, so it is kept in the
disk cache of :mod:`stickslip.robot.map_cache` (``<cache>/catalogue/``), named by a key over what could change
it: the stickslip version, every ``.py`` file of the installed package (path, size, modification time) and the
catalogues' entry points (name, target, distribution and version, and the file of each target's top-level
module). A listing whose key differs is computed again; ``STICKSLIP_CACHE_DIR=off`` turns the cache off.
"""

from __future__ import annotations

import hashlib
import importlib.metadata
import importlib.util
import os
from pathlib import Path

__all__ = ["catalogue_key", "listing_text"]

GROUP = "stickslip.experiments"
"""The catalogues' entry-point group, :data:`stickslip.runs.experiment.CATALOGUE_GROUP` (named here, so that the
key is computed without importing the numerical stack; a test checks they are the same)."""


def _stat(path: Path) -> str:
    try:
        st = path.stat()
    except OSError:
        return f"{path}:missing"
    return f"{path}:{st.st_size}:{st.st_mtime_ns}"


def catalogue_key() -> str:
    """SHA-256 (hex) of everything the listing depends on (module docstring)."""
    import stickslip
    from stickslip.common.version import __version__

    parts = [__version__]
    root = Path(stickslip.__file__).resolve().parent
    for dirpath, dirnames, filenames in os.walk(root):
        dirnames[:] = sorted(d for d in dirnames if d != "__pycache__")
        parts += [_stat(Path(dirpath) / f) for f in sorted(filenames) if f.endswith(".py")]
    for point in sorted(importlib.metadata.entry_points(group=GROUP), key=lambda p: (p.name, p.value)):
        dist = getattr(point, "dist", None)
        parts.append(f"{point.name}={point.value}@{getattr(dist, 'name', '')}:{getattr(dist, 'version', '')}")
        top = point.value.split(":")[0].split(".")[0]
        spec = importlib.util.find_spec(top)
        if spec is not None and spec.origin:
            parts.append(_stat(Path(spec.origin)))
    return hashlib.sha256("\n".join(parts).encode()).hexdigest()


def _compute() -> str:
    from stickslip.runs.experiment import load_catalogues

    registry = load_catalogues()
    width = max(len(n) for n in registry)
    lines = []
    for exp in registry.values():
        fig = f" [{exp.figures}]" if exp.figures else ""
        mark = (" (sweepable)" if exp.measure is not None else "") + ("" if exp.in_all else " (not in 'run all')")
        lines.append(f"{exp.name:<{width}}  {exp.summary}{fig}{mark}")
        for opt_name, opt in exp.options.items():
            lines.append(f"{'':<{width}}    --opt {opt_name}={opt.default}: {opt.help}")
    return "\n".join(lines) + "\n"


def listing_text() -> str:
    """The text of ``stickslip list``, from the disk cache when its key matches, else computed (and kept)."""
    from stickslip.robot.map_cache import cache_dir

    folder = cache_dir()
    if folder is None:
        return _compute()
    path = folder / "catalogue" / f"list-{catalogue_key()}.txt"
    try:
        return path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError):
        pass
    text = _compute()
    try:
        from stickslip.common.atomic import write_text

        path.parent.mkdir(parents=True, exist_ok=True)
        write_text(path, text)
    except OSError:  # a read-only or full disk: the listing is still printed
        pass
    return text
