"""The README's library examples run, and print what the README says they print."""

import contextlib
import io
import re
from pathlib import Path

README = Path(__file__).resolve().parents[1] / "README.md"


def library_blocks() -> list[str]:
    blocks = re.findall(r"```python\n(.*?)```", README.read_text(), flags=re.S)
    return [b for b in blocks if "import stickslip" in b]


def test_readme_library_examples_run_and_print_what_they_claim():
    blocks = library_blocks()
    assert blocks
    for block in blocks:
        buf = io.StringIO()
        with contextlib.redirect_stdout(buf):
            exec(compile(block, "README.md", "exec"), {})
        printed = buf.getvalue()
        for line in block.splitlines():
            m = re.search(r"print\(.*# ([0-9.]+ (?:mm/s|rad/s))", line)
            if m:
                assert m.group(1) in printed, (m.group(1), printed)
