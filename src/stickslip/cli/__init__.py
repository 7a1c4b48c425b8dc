"""The ``stickslip`` command line: parsing and dispatch only (:mod:`.main`), ``animate`` and study files."""

from stickslip.cli.main import main

__all__ = ["main"]
