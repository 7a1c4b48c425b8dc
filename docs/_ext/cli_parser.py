"""The argument parser of the ``stickslip`` command, for the generated command-line reference (sphinx-argparse).

The reference is built from the parser the command itself runs, so it cannot drift from it.
"""

from __future__ import annotations

import argparse
import importlib


def parser() -> argparse.ArgumentParser:
    """The parser of ``stickslip.cli.main`` (``build_parser``, or ``_build_parser`` where it is private)."""
    main = importlib.import_module("stickslip.cli.main")
    build = getattr(main, "build_parser", None) or main._build_parser
    return build()
