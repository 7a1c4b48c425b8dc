"""argparse types shared by the commands."""

from __future__ import annotations

import argparse
from pathlib import Path

__all__ = ["out_path"]


def out_path(text: str) -> Path:
    """argparse type of ``--out``: a path, not an empty or blank name (``Path("")`` would be the current
    folder)."""
    if not text.strip():
        raise argparse.ArgumentTypeError(f"{text!r}: an empty name; allowed: a path (new or existing)")
    return Path(text)
