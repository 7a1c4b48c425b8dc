"""``stickslip list``: every experiment and its options, and a disk cache of that text.

Listing the experiments means importing every catalogue, and with them the numerical stack (NumPy, SciPy,
xarray, Numba, matplotlib): about 2 s. The text is a pure function of the installed code, so it is kept in the
disk cache of :mod:`stickslip.robot.map_cache` (``<cache>/catalogue/``), named by a key over what could change
it: the stickslip version, every ``.py`` file of the installed package (path, size, modification time) and the
catalogues' entry points (name, target, distribution and version, and the file of each target's top-level
module). A listing whose key differs is computed again; ``STICKSLIP_CACHE_DIR=off`` turns the cache off.

Before any of that, the package ships the listing of its own catalogue (``listing.txt`` beside this module,
written by ``python -m stickslip.cli.listing``, its first line the version it lists): when the installed
catalogues are the package's own and the version is the same, that text is the listing, and even the first
``stickslip list`` after an install reads one file (a test fails when the shipped text differs from the
computed one, so it is written again with the code it lists).
"""

from __future__ import annotations

import hashlib
import importlib.metadata
import importlib.util
import os
from pathlib import Path

__all__ = ["BUILTIN", "builtin_text", "catalogue_key", "listing_text", "write_builtin"]

GROUP = "stickslip.experiments"
"""The catalogues' entry-point group, :data:`stickslip.runs.experiment.CATALOGUE_GROUP` (named here, so that the
key is computed without importing the numerical stack; a test checks they are the same)."""


BUILTIN = Path(__file__).with_name("listing.txt")
"""The shipped listing of the package's own catalogue (module docstring)."""
_OWN = ("stickslip", "stickslip.experiments")
"""The package's own catalogue entry point (name, target)."""


def _header(version: str) -> str:
    return f"# stickslip {version}: the listing of its own catalogue (python -m stickslip.cli.listing)\n"


def builtin_text() -> str | None:
    """The shipped listing, when the installed catalogues are the package's own and it lists this version."""
    from stickslip.common.version import __version__

    points = {(p.name, p.value) for p in importlib.metadata.entry_points(group=GROUP)}
    if points != {_OWN}:
        return None
    try:
        text = BUILTIN.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError):
        return None
    head, _, body = text.partition("\n")
    return body if head + "\n" == _header(__version__) and body else None


def write_builtin() -> Path:
    """Write the shipped listing of the package's own catalogue (run after changing an experiment)."""
    from stickslip.common.atomic import write_text
    from stickslip.common.version import __version__

    return write_text(BUILTIN, _header(__version__) + _compute())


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
    """The text of ``stickslip list``: the shipped one (module docstring), else from the disk cache when its key
    matches, else computed (and kept)."""
    shipped = builtin_text()
    if shipped is not None:
        return shipped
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


if __name__ == "__main__":
    print(write_builtin())
