"""``stickslip list`` and its disk cache: the cached text is the computed one, read back while nothing it depends
on changes, computed again when its key changes or the file is damaged, and never needed (cache off)."""

from __future__ import annotations

import pytest

from stickslip.cli import listing
from stickslip.cli.main import main
from stickslip.runs.experiment import CATALOGUE_GROUP


@pytest.fixture
def cache(tmp_path, monkeypatch):  # type: ignore[no-untyped-def]
    monkeypatch.setenv("STICKSLIP_CACHE_DIR", str(tmp_path))
    return tmp_path / "catalogue"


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
