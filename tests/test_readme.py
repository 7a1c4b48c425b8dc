"""The README is one screen: its Python examples run and print what it says they print, it stays within 200
lines, and it names no file outside the repository."""

import contextlib
import io
import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
README = ROOT / "README.md"
# A printed value annotated in a comment: "# 3.42 mm/s", "# 32.6 mm s, 3.07 s".
ANNOTATION = re.compile(r"(-?[0-9][0-9.]*) (mm/s|rad/s|mm s|rad s|mm|rad|s|%)(?=[,;)\s]|$)")


def library_blocks() -> list[str]:
    blocks = re.findall(r"```python\n(.*?)```", README.read_text(), flags=re.S)
    return [b for b in blocks if "import stickslip" in b]


def test_readme_library_examples_run_and_print_what_they_claim():
    blocks = library_blocks()
    assert blocks
    checked = 0
    for block in blocks:
        buf = io.StringIO()
        with contextlib.redirect_stdout(buf):
            exec(compile(block, "README.md", "exec"), {})
        printed = buf.getvalue()
        for line in block.splitlines():
            if "print(" not in line or "#" not in line:
                continue
            for number, unit in ANNOTATION.findall(line.split("#", 1)[1]):
                assert f"{number} {unit}" in printed, (number, unit, printed)
                checked += 1
    assert checked >= 2, "the README's examples annotate no printed value"


def test_readme_is_one_screen():
    lines = README.read_text(encoding="utf-8").splitlines()
    assert len(lines) <= 200, f"README.md has {len(lines)} lines; keep it to one screen (≤ 200) and link the docs"


def test_readme_names_no_file_outside_the_repository():
    text = README.read_text(encoding="utf-8")
    assert "shared/" not in text
    assert not re.search(r"(?<![\w.])/(work|home|tmp|root)/", text)
    for target in re.findall(r"\]\(([^)\s#]+)", text):
        if not re.match(r"[a-z]+:", target):
            assert (ROOT / target).resolve().is_relative_to(ROOT), target
            assert (ROOT / target).exists(), f"README links to {target}, which is not in the repository"


def test_readme_starts_with_the_two_commands():
    text = README.read_text(encoding="utf-8")
    commands = re.findall(r"```bash\n(.*?)\n```", text, flags=re.S)
    assert "stickslip reproduce --out results" in commands[0] and "pip install ." in commands[0]
    # .ci/run calls this one verbatim
    test_command = "python3 -m venv .venv && .venv/bin/pip install -q -e '.[test]' && .venv/bin/python -m pytest"
    assert commands[1] == test_command
