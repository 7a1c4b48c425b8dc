"""The documentation site (docs/): its examples run and print what they show, every page is in a table of
contents, every figure and page it links to exists, every public module has its API page, and (slow) the site
builds with warnings as errors.

Examples are ```pycon fences of ``>>>`` lines with the expected output below them; each page's examples run in
order in one namespace, as a reader would type them (doctest, ELLIPSIS and NORMALIZE_WHITESPACE).
"""

from __future__ import annotations

import doctest
import importlib
import importlib.util
import io
import os
import pkgutil
import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
DOCS = ROOT / "docs"
PAGES = sorted(p for p in DOCS.rglob("*.md") if "_build" not in p.parts)
FENCE = re.compile(r"^```pycon[ \t]*\n(.*?)^```[ \t]*$", re.M | re.S)
TOCTREE = re.compile(r"^```\{toctree\}[^\n]*\n(.*?)^```", re.M | re.S)
OPTIONAL = {"gymnasium", "control", "dask", "distributed"}


def _examples(page: Path) -> str:
    """The page's pycon blocks, every other line blanked, so doctest's line numbers are the page's."""
    text = page.read_text(encoding="utf-8")
    keep = ["" for _ in text.splitlines()]
    for m in FENCE.finditer(text):
        first = text.count("\n", 0, m.start(1))
        for i, line in enumerate(m.group(1).splitlines()):
            keep[first + i] = line
        keep[first + len(m.group(1).splitlines())] = ""  # the closing fence ends the last expected output
    return "\n".join(keep) + "\n"


PAGES_WITH_EXAMPLES = [p for p in PAGES if FENCE.search(p.read_text(encoding="utf-8"))]


def _rel(page: Path) -> str:
    return page.relative_to(DOCS).as_posix()


def test_the_docs_have_examples():
    assert len(PAGES_WITH_EXAMPLES) >= 5, [_rel(p) for p in PAGES_WITH_EXAMPLES]


@pytest.mark.parametrize("page", PAGES_WITH_EXAMPLES, ids=_rel)
def test_examples_run_and_print_what_the_page_shows(page: Path):
    source = _examples(page)
    for name in set(re.findall(r"^>>> (?:import|from) (\w+)", source, flags=re.M)) & OPTIONAL:
        pytest.importorskip(name, reason=f"{_rel(page)} needs the optional {name}")
    test = doctest.DocTestParser().get_doctest(source, {"__name__": "__docs__"}, _rel(page), str(page), 0)
    assert test.examples
    out = io.StringIO()
    runner = doctest.DocTestRunner(optionflags=doctest.ELLIPSIS | doctest.NORMALIZE_WHITESPACE)
    runner.run(test, out=out.write, clear_globs=True)
    assert runner.failures == 0, out.getvalue()


def _toctree_entries(page: Path) -> list[Path]:
    entries = []
    for block in TOCTREE.findall(page.read_text(encoding="utf-8")):
        for line in block.splitlines():
            line = line.strip()
            if line and not line.startswith(":"):
                entries.append((page.parent / f"{line}.md").resolve())
    return entries


def test_every_page_is_in_a_table_of_contents():
    reached, todo = set(), [(DOCS / "index.md").resolve()]
    while todo:
        page = todo.pop()
        if page in reached:
            continue
        reached.add(page)
        for entry in _toctree_entries(page):
            assert entry.is_file(), f"{page.relative_to(DOCS)} lists {entry.relative_to(DOCS)}, which is missing"
            todo.append(entry)
    orphans = sorted(_rel(p) for p in PAGES if p.resolve() not in reached)
    assert not orphans, f"pages in no toctree: {orphans}"


def _links(text: str) -> list[str]:
    return [t for t in re.findall(r"\]\(([^)\s]+)\)", text) if not re.match(r"[a-z]+:", t)]


@pytest.mark.parametrize("page", [*PAGES, ROOT / "README.md"], ids=lambda p: p.relative_to(ROOT).as_posix())
def test_every_image_and_page_linked_exists(page: Path):
    text = page.read_text(encoding="utf-8")
    for target in _links(text):
        path = (page.parent / target.split("#")[0]).resolve()
        assert path.exists(), f"{page.name} links to {target}, which is not in the repository"
        if target.split("#")[0].endswith((".png", ".gif", ".jpg", ".svg")):
            assert path.is_relative_to(DOCS / "figures"), f"{page.name}: keep figures in docs/figures ({target})"


def test_every_figure_the_readme_shows_is_also_in_the_docs():
    readme = set(re.findall(r"docs/figures/([\w.-]+)", (ROOT / "README.md").read_text(encoding="utf-8")))
    docs = {Path(t).name for p in PAGES for t in _links(p.read_text(encoding="utf-8")) if "figures/" in t}
    assert readme and readme <= docs, sorted(readme - docs)


def test_no_page_names_a_file_outside_the_repository():
    for page in [*PAGES, ROOT / "README.md", ROOT / "CHANGELOG.md"]:
        text = page.read_text(encoding="utf-8")
        assert not re.search(r"shared/|/work/|spec/(plant|control)|plant\.md|spec control\.md", text), page.name


def _public_modules() -> list[str]:
    import stickslip

    names = []
    for info in pkgutil.walk_packages(stickslip.__path__, "stickslip."):
        if any(part.startswith("_") for part in info.name.split(".")):
            continue
        names.append(info.name)
    return names


def test_every_public_module_has_an_api_page():
    documented = set()
    for page in (DOCS / "api").glob("*.md"):
        documented |= set(re.findall(r"automodule:: ([\w.]+)", page.read_text(encoding="utf-8")))
    missing = sorted(set(_public_modules()) - documented)
    assert not missing, f"modules without an API page entry: {missing}"
    unknown = sorted(m for m in documented if importlib.util.find_spec(m) is None)
    assert not unknown, f"API pages name modules that do not exist: {unknown}"


def test_the_cli_reference_is_generated_from_the_parser():
    text = (DOCS / "cli.md").read_text(encoding="utf-8")
    module = re.search(r":module: ([\w.]+)", text).group(1)
    func = re.search(r":func: (\w+)", text).group(1)
    parser = getattr(importlib.import_module(module), func)()
    assert parser.prog == "stickslip" or re.search(r":prog: stickslip", text)
    commands = next(a for a in parser._actions if a.__class__.__name__ == "_SubParsersAction").choices
    assert {"run", "sweep", "summary", "reproduce", "animate", "list", "params"} <= set(commands)


@pytest.mark.slow
def test_the_site_builds_without_a_warning(tmp_path: Path):
    if shutil.which("sphinx-build") is None and importlib.util.find_spec("sphinx") is None:
        if os.environ.get("STICKSLIP_REQUIRE_DOCS"):
            pytest.fail("STICKSLIP_REQUIRE_DOCS is set but sphinx is not installed (pip install '.[docs]')")
        pytest.skip("sphinx is not installed (pip install '.[docs]')")
    out = tmp_path / "html"
    cmd = [sys.executable, "-m", "sphinx", "-W", "--keep-going", "-b", "html", "-q", str(DOCS), str(out)]
    proc = subprocess.run(cmd, capture_output=True, text=True, cwd=ROOT, timeout=600)
    assert proc.returncode == 0, proc.stderr[-5000:]
    assert "WARNING" not in proc.stderr and "ERROR" not in proc.stderr, proc.stderr[-5000:]
    for page in PAGES:
        assert (out / page.relative_to(DOCS).with_suffix(".html")).is_file(), _rel(page)
