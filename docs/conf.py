"""Sphinx configuration of the stickslip documentation.

Build (from the repository root, after ``pip install '.[docs]'``)::

    sphinx-build -W --keep-going -b html docs docs/_build/html

Pages are Markdown (MyST); the API reference comes from the docstrings (autodoc + napoleon), the command-line
reference from the argument parser itself (sphinx-argparse).
"""

from __future__ import annotations

import sys
import warnings
from pathlib import Path

DOCS = Path(__file__).resolve().parent
ROOT = DOCS.parent
# Document this checkout's sources, whatever version of stickslip is installed.
sys.path.insert(0, str(ROOT / "src"))
sys.path.insert(0, str(DOCS / "_ext"))

import stickslip  # noqa: E402

project = "stickslip"
author = "stickslip maintainers"
copyright = "2026, stickslip maintainers"
release = stickslip.__version__
version = release

extensions = [
    "myst_parser",
    "sphinx.ext.autodoc",
    "sphinx.ext.napoleon",
    "sphinx.ext.mathjax",
    "sphinx_autodoc_typehints",
    "sphinxarg.ext",
    "docstring_text",
    "cli_output",
]

source_suffix = {".md": "markdown"}
root_doc = "index"
exclude_patterns = ["_build", "_ext"]

# MyST: $...$ and $$...$$ math, amsmath environments, ::: fences, heading anchors for [text](page.md#anchor).
myst_enable_extensions = ["dollarmath", "amsmath", "colon_fence"]
myst_heading_anchors = 3
# Command lines are shown as typed: "--opt" must not become an en dash.
smartquotes = False

# autodoc: members in source order; Google-style docstrings; type hints rendered by sphinx-autodoc-typehints.
autodoc_member_order = "bysource"
autodoc_default_options = {"members": True}
napoleon_google_docstring = True
napoleon_numpy_docstring = False
napoleon_use_rtype = False
typehints_use_signature = False
always_document_param_types = False

html_theme = "furo"
html_title = f"stickslip {release}"
html_static_path: list[str] = []

# sphinx-autodoc-typehints 3.6 calls a Sphinx API that Sphinx 9 marks for removal in Sphinx 10; that Python
# deprecation notice is about the extension, not about these pages (Sphinx's own warnings stay errors under -W).
warnings.filterwarnings("ignore", message=".*set_application.*is deprecated", module="sphinx_autodoc_typehints")
