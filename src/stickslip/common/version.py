"""The installed package's version, read from its metadata (``pyproject.toml`` is the one place it is set)."""

from importlib.metadata import PackageNotFoundError, version

try:
    __version__ = version("stickslip")
except PackageNotFoundError:  # pragma: no cover - a source tree that was never installed
    __version__ = "0+unknown"
