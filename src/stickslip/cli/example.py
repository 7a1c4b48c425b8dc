"""``stickslip example``: the example study files installed with the package (``stickslip/examples/*.toml``).

    stickslip example                      every example, with its first line
    stickslip example translate            the file on standard output
    stickslip example translate --out translate.toml [--force]

so that a user who installed the package (no clone of the repository) can start from a working study file:
``stickslip example translate > translate.toml``, edit it, ``stickslip run --config translate.toml``.
"""

from __future__ import annotations

import argparse
import sys
from importlib import resources
from pathlib import Path
from typing import Any

from stickslip.common.validation import ParameterError

__all__ = ["add_parser", "cmd_example", "example_names", "example_text"]


def _folder() -> Any:
    return resources.files("stickslip") / "examples"


def example_names() -> list[str]:
    """Names of the installed example study files (without ``.toml``), sorted."""
    return sorted(p.name[: -len(".toml")] for p in _folder().iterdir() if p.name.endswith(".toml"))


def example_text(name: str) -> str:
    """The text of the example study file ``name``; :class:`ParameterError` names the allowed ones."""
    names = example_names()
    if name.removesuffix(".toml") not in names:
        raise ParameterError(f"example {name!r} is not one of the installed examples; allowed: {', '.join(names)}")
    return (_folder() / f"{name.removesuffix('.toml')}.toml").read_text(encoding="utf-8")


def _first_line(text: str) -> str:
    line = next((ln for ln in text.splitlines() if ln.startswith("#")), "").lstrip("# ").strip()
    name, sep, rest = line.partition(": ")
    return rest if sep and " " not in name else line


def add_parser(sub: Any) -> None:
    """Add the ``example`` subcommand to the command line's subparsers."""
    p = sub.add_parser("example", help="list the example study files, or write one (to edit and run)")
    p.add_argument("name", nargs="?", metavar="NAME", help="example to print (stickslip example: every name)")
    p.add_argument("--out", type=Path, default=None, metavar="FILE", help="write it to FILE instead of printing")
    p.add_argument("--force", action="store_true", help="replace FILE if it exists")


def cmd_example(args: argparse.Namespace) -> int:
    """Run ``stickslip example`` from parsed arguments."""
    if args.name is None:
        if args.out is not None:
            raise ParameterError("--out FILE needs an example NAME; allowed: " + ", ".join(example_names()))
        names = example_names()
        width = max(len(n) for n in names)
        for name in names:
            print(f"{name:<{width}}  {_first_line(example_text(name))}")
        print("\nstickslip example NAME > NAME.toml, then stickslip run --config NAME.toml (a sweep: stickslip "
              "sweep --config)")  # fmt: skip
        return 0
    text = example_text(args.name)
    if args.out is None:
        sys.stdout.write(text)
        return 0
    from stickslip.common.atomic import write_text

    out: Path = args.out
    if out.is_dir():
        raise ParameterError(f"--out {out} is a folder; allowed: a file name, e.g. {out / (args.name + '.toml')}")
    if out.exists() and not args.force:
        raise ParameterError(f"--out {out} exists; use --force to replace it, or another file name")
    if not out.parent.is_dir():
        raise ParameterError(f"--out {out}: the folder {out.parent} does not exist")
    write_text(out, text)
    print(f"wrote {out}: stickslip {'sweep' if '[sweep]' in text else 'run'} --config {out}")
    return 0
