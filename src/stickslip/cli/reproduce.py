"""``stickslip reproduce``: its arguments, and the call of :func:`stickslip.report.reproduce.reproduce`."""

from __future__ import annotations

import argparse
from typing import Any

from stickslip.cli.arguments import out_path
from stickslip.report.reproduce import reproduce

__all__ = ["add_parser", "command"]


def add_parser(sub: Any) -> None:
    """Add the ``reproduce`` subcommand to the command line's subparsers."""
    p = sub.add_parser("reproduce", help="run every experiment and write DIR/report.html")
    p.add_argument("--out", required=True, type=out_path, metavar="DIR", help="output folder (created)")
    p.add_argument("--quick", action="store_true", help="the short version (about a minute; CI runs it)")
    p.add_argument(
        "--workers",
        type=int,
        default=None,
        metavar="N",
        help="experiments at once on local processes, and the benchmark's workers (default: cores)",
    )
    p.add_argument("--resume", action="store_true", help="keep the complete experiments in DIR, run the rest")
    p.add_argument("--force", action="store_true", help="replace what DIR holds")


def command(args: argparse.Namespace) -> int:
    """Run ``stickslip reproduce`` from parsed arguments."""
    return reproduce(args.out, quick=args.quick, workers=args.workers, resume=args.resume, force=args.force,
                     command=["stickslip", *args.argv])  # fmt: skip
