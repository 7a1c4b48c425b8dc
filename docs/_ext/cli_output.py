"""``stickslip-output`` directive: what a ``stickslip`` command prints, run while the pages are built.

``stickslip list`` (every experiment with its options) and ``stickslip params`` (Table 1) print the package's own
registries; the pages show their output as a literal block instead of a copy that could go stale.
"""

from __future__ import annotations

import contextlib
import importlib
import io
import shlex
from typing import Any

from docutils import nodes
from docutils.parsers.rst import Directive


class StickslipOutput(Directive):
    """``.. stickslip-output:: list`` runs ``stickslip list`` in this process and shows what it printed."""

    required_arguments = 1
    final_argument_whitespace = True

    def run(self) -> list[nodes.Node]:
        argv = shlex.split(self.arguments[0])
        main = importlib.import_module("stickslip.cli.main").main
        out = io.StringIO()
        with contextlib.redirect_stdout(out):
            code = main(argv)
        if code not in (0, None):
            raise self.error(f"stickslip {self.arguments[0]} exited with {code}")
        text = f"$ stickslip {self.arguments[0]}\n{out.getvalue().rstrip()}"
        return [nodes.literal_block(text, text, language="text")]


def setup(app: Any) -> dict[str, Any]:
    """Register the directive."""
    app.add_directive("stickslip-output", StickslipOutput)
    return {"parallel_read_safe": True, "parallel_write_safe": True}
