"""Read the package's docstrings as the plain text they are written in, before napoleon turns them into RST.

The docstrings use mathematical notation that reStructuredText would misread: ``|V|`` (an absolute value) is an
RST substitution reference, and the datasheet tables (``=====  ====`` borders) are aligned by eye, with
symbols that take no column of their own (x̄, φ̄). Two rewrites, nothing else:

- a bare ``|`` outside inline literals and literal blocks is escaped, so ``|V|`` prints as written;
- a simple table (a line of ``=`` runs as its border) becomes a literal block, shown as aligned in the source;
- an indented block that follows a blank line and steps its indentation (a usage synopsis, say) becomes a
  literal block, as it is laid out in the source, instead of a block quote with unexpected indents; a line
  that ends in ``:`` and is not one of napoleon's section headers (``Args:``, ``Returns:``, ...) gets a blank
  line before the indented block it introduces, so that block is read the same way;
- a line inside a list item that lost its indentation (a reflow slip) is indented back to the item's text;
- an entry of a class's ``Attributes:`` section that names one of its properties is left to the property's
  own docstring, so the attribute is described once.

Each rewrite touches only text that reStructuredText would otherwise reject with an error or a warning.
"""

from __future__ import annotations

import inspect
import re
from typing import Any

_BORDER = re.compile(r"^\s*=+(\s+=+)+\s*$")
_LITERAL_SPAN = re.compile(r"(``.+?``)")
_BAR = re.compile(r"(?<!\\)\|")
_BULLET = re.compile(r"^(\s*)([-*+] )")
_SECTION = re.compile(
    r"^\s*(Args|Arguments|Attributes|Example|Examples|Keyword Args|Keyword Arguments|Methods|Note|Notes|"
    r"Other Parameters|Parameters|Return|Returns|Raise|Raises|References|See Also|Todo|Warning|Warnings|Warns|"
    r"Yield|Yields|Receive|Receives)\s*:\s*$"
)


def _indent(line: str) -> int:
    return len(line) - len(line.lstrip())


def _escape_bars(line: str) -> str:
    """``|`` escaped outside ````inline literals````."""
    parts = _LITERAL_SPAN.split(line)
    return "".join(p if p.startswith("``") else _BAR.sub(r"\\|", p) for p in parts)


def _tables_as_literals(lines: list[str]) -> list[str]:
    """Each simple table (from its first border to its last) as a literal block."""
    out: list[str] = []
    i = 0
    while i < len(lines):
        if not _BORDER.match(lines[i]):
            out.append(lines[i])
            i += 1
            continue
        j = i + 1
        borders = 1
        while j < len(lines) and lines[j].strip():
            if _BORDER.match(lines[j]):
                borders += 1
                if borders == 3:
                    break
            j += 1
        end = min(j, len(lines) - 1) if borders == 3 else j - 1
        base = " " * _indent(lines[i])
        if out and out[-1].strip():
            out.append("")
        out += [base + "::", ""]
        out += ["    " + line for line in lines[i : end + 1]]
        out.append("")
        i = end + 1
    return out


def _list_items_reindented(lines: list[str]) -> list[str]:
    """A line that follows a list item's text without a blank line but starts left of that text joins it."""
    out: list[str] = []
    text_column: int | None = None
    for line in lines:
        bullet = _BULLET.match(line)
        if bullet:
            text_column = len(bullet.group(1)) + len(bullet.group(2))
        elif not line.strip() or _SECTION.match(line):
            text_column = None
        elif text_column is not None and _indent(line) < text_column:
            line = " " * text_column + line.lstrip()
        out.append(line)
    return out


def _colon_lines_separated(lines: list[str]) -> list[str]:
    """A blank line between a non-section line ending in ``:`` and the indented block right after it."""
    out: list[str] = []
    for i, line in enumerate(lines):
        out.append(line)
        nxt = lines[i + 1] if i + 1 < len(lines) else ""
        if (
            line.rstrip().endswith(":")
            and not line.rstrip().endswith("::")
            and not _SECTION.match(line)
            and nxt.strip()
            and _indent(nxt) > _indent(line)
        ):
            out.append("")
    return out


def _stepped_blocks_as_literals(lines: list[str]) -> list[str]:
    """An indented block after a blank line whose own lines step in and out becomes a literal block."""
    out: list[str] = []
    i = 0
    while i < len(lines):
        line = lines[i]
        prev = out[-1] if out else ""
        before = next((p for p in reversed(out) if p.strip()), "")
        if (
            line.strip()
            and not prev.strip()
            and before
            and _indent(line) > _indent(before)
            and not before.rstrip().endswith("::")
        ):
            j = i
            while j < len(lines) and lines[j].strip() and _indent(lines[j]) >= _indent(line):
                j += 1
            block = lines[i:j]
            if len({_indent(b) for b in block}) > 1 and not block[0].lstrip().startswith((">>>", "- ", "* ")):
                out[-1:] = ["", " " * _indent(before) + "::", ""]
                out += block
                i = j
                continue
        out.append(line)
        i += 1
    return out


def _escape_outside_literals(lines: list[str]) -> list[str]:
    out: list[str] = []
    literal_indent: int | None = None
    for line in lines:
        if literal_indent is not None:
            if line.strip() and _indent(line) <= literal_indent:
                literal_indent = None
            else:
                out.append(line)
                continue
        if line.lstrip().startswith((">>>", "...")):
            out.append(line)
            continue
        out.append(_escape_bars(line))
        if line.rstrip().endswith("::"):
            literal_indent = _indent(line)
    return out


def _properties_left_to_their_docstrings(lines: list[str], cls: type) -> list[str]:
    """Drop the ``Attributes:`` entries (with their continuation lines) that name a property of ``cls``."""
    out: list[str] = []
    section: int | None = None
    dropping: int | None = None
    for line in lines:
        if re.match(r"^\s*Attributes:\s*$", line):
            section = _indent(line)
            out.append(line)
            continue
        if section is not None and line.strip() and _indent(line) <= section:
            section = None
        if dropping is not None:
            if line.strip() and _indent(line) > dropping:
                continue
            dropping = None
        entry = re.match(r"^(\s*)(\w+): ", line) if section is not None else None
        if entry and isinstance(inspect.getattr_static(cls, entry.group(2), None), property):
            dropping = len(entry.group(1))
            continue
        out.append(line)
    return out


def process_docstring(app: Any, what: str, name: str, obj: Any, options: Any, lines: list[str]) -> None:
    """autodoc-process-docstring handler: rewrite ``lines`` in place (see the module docstring)."""
    text = _list_items_reindented(_tables_as_literals(list(lines)))
    rewritten = _escape_outside_literals(_stepped_blocks_as_literals(_colon_lines_separated(text)))
    if what == "class" and isinstance(obj, type):
        rewritten = _properties_left_to_their_docstrings(rewritten, obj)
    lines[:] = rewritten


def setup(app: Any) -> dict[str, Any]:
    """Run before napoleon (priority 500), so napoleon sees the rewritten text."""
    app.connect("autodoc-process-docstring", process_docstring, priority=400)
    return {"parallel_read_safe": True, "parallel_write_safe": True}
