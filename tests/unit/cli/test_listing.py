"""``stickslip list`` and its disk cache: the cached text is the computed one, read back while nothing it depends
on changes, computed again when its key changes or the file is damaged, and never needed (cache off)."""

from __future__ import annotations

import pytest

from stickslip.cli import listing
from stickslip.cli.main import main
from stickslip.runs.experiment import CATALOGUE_GROUP


@pytest.fixture
def cache(tmp_path, monkeypatch):  # type: ignore[no-untyped-def]
    """The disk cache in ``tmp_path``, and no shipped listing (as for a third-party catalogue)."""
    monkeypatch.setenv("STICKSLIP_CACHE_DIR", str(tmp_path))
    monkeypatch.setattr(listing, "BUILTIN", tmp_path / "no-listing.txt")
    return tmp_path / "catalogue"


def test_the_shipped_listing_is_the_computed_one() -> None:
    """The package's ``cli/listing.txt`` lists this version's catalogue; after changing an experiment or an
    option, ``python -m stickslip.cli.listing`` writes it again."""
    from stickslip.common.version import __version__

    assert listing.BUILTIN.read_text().startswith(f"# stickslip {__version__}:")
    assert listing.builtin_text() == listing._compute(), "stale: run  python -m stickslip.cli.listing"


def test_the_shipped_listing_is_read_without_the_numerical_stack(tmp_path, monkeypatch) -> None:
    import subprocess
    import sys

    code = ("import sys; from stickslip.cli import listing; t = listing.listing_text(); "
            "print('numba' in sys.modules, 'xarray' in sys.modules, len(t) > 1000)")  # fmt: skip
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.split() == ["False", "False", "True"]


def test_another_version_or_catalogue_is_not_listed_from_the_shipped_text(tmp_path, monkeypatch) -> None:
    shipped = tmp_path / "listing.txt"
    shipped.write_text("# stickslip 0.0.1: old\nold text\n")
    monkeypatch.setattr(listing, "BUILTIN", shipped)
    assert listing.builtin_text() is None


def test_the_listing_is_cached_and_read_back_while_the_key_holds(cache, monkeypatch, capsys) -> None:
    assert listing.GROUP == CATALOGUE_GROUP
    assert main(["list"]) == 0
    first = capsys.readouterr().out
    assert "translate" in first and "--opt t_end=" in first and first == listing._compute()
    (path,) = cache.glob("list-*.txt")
    assert path.read_text() == first and path.name == f"list-{listing.catalogue_key()}.txt"
    monkeypatch.setattr(listing, "_compute", lambda: pytest.fail("computed again"))
    assert main(["list"]) == 0
    assert capsys.readouterr().out == first


def test_another_key_or_a_damaged_file_computes_it_again(cache, monkeypatch) -> None:
    text = listing.listing_text()
    monkeypatch.setattr(listing, "catalogue_key", lambda: "other")
    calls: list[int] = []
    real = listing._compute
    monkeypatch.setattr(listing, "_compute", lambda: calls.append(1) or real())
    assert listing.listing_text() == text and calls == [1]
    (cache / "list-other.txt").write_bytes(b"\xff\xfe not text")
    assert listing.listing_text() == text and calls == [1, 1]


def test_the_key_follows_the_code(tmp_path, monkeypatch) -> None:
    """A package file whose size or time changes gives another key (a stand-in file, not the package's)."""
    f = tmp_path / "m.py"
    f.write_text("x = 1\n")
    before = listing._stat(f)
    f.write_text("x = 12\n")
    assert listing._stat(f) != before and listing._stat(tmp_path / "gone.py").endswith(":missing")
    assert listing.catalogue_key() == listing.catalogue_key()


def test_with_the_cache_off_nothing_is_written(tmp_path, monkeypatch) -> None:
    monkeypatch.setenv("STICKSLIP_CACHE_DIR", "off")
    assert "translate" in listing.listing_text()
    assert not list(tmp_path.rglob("list-*.txt"))
