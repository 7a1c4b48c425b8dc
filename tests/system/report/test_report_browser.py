"""The report of ``stickslip reproduce --quick`` (of two experiments), opened in a real headless browser, as a
user would.

Chromium and chromedriver from the distribution's packages (``/usr/bin/chromium``, ``/usr/bin/chromedriver``;
``.ci/run`` installs them when missing), driven by Selenium (the ``test`` extra). Skipped with the reason when
they are absent, unless ``STICKSLIP_REQUIRE_BROWSER=1`` (set by ``.ci/run``), which makes that a failure. A
screenshot of the report is saved to ``$STICKSLIP_ARTIFACTS`` (default ``tests/artifacts/``, not tracked).
"""

import base64
import json
import os
import shutil
import sys
import time
from pathlib import Path

import pytest

from stickslip.report.deviations import DEVIATIONS
from tests import helpers

CHROMIUM = Path(os.environ.get("STICKSLIP_CHROMIUM", "/usr/bin/chromium"))
CHROMEDRIVER = Path(os.environ.get("STICKSLIP_CHROMEDRIVER", "/usr/bin/chromedriver"))
ARTIFACTS = Path(os.environ.get("STICKSLIP_ARTIFACTS", helpers.ROOT / "tests" / "artifacts"))
FLAGS = ("--headless=new", "--no-sandbox", "--disable-gpu", "--disable-background-networking",
         "--disable-component-update", "--disable-sync", "--no-first-run", "--disable-dev-shm-usage",
         "--window-size=1400,2200")  # fmt: skip


def _missing() -> str | None:
    try:
        import selenium  # noqa: F401
    except ImportError:
        return "selenium is not installed (pip install -e '.[test]')"
    for p in (CHROMIUM, CHROMEDRIVER):
        if not p.is_file():
            return f"{p} is missing (apt-get install chromium chromium-driver)"
    return None


def _require_browser() -> None:
    why = _missing()
    if why is None:
        return
    if os.environ.get("STICKSLIP_REQUIRE_BROWSER") == "1":
        pytest.fail(f"STICKSLIP_REQUIRE_BROWSER=1 but {why}")
    pytest.skip(why)


@pytest.fixture(scope="session")
def browser(tmp_path_factory):
    """A headless Chromium with a fresh profile, its console log captured."""
    _require_browser()
    from selenium import webdriver
    from selenium.webdriver.chrome.options import Options
    from selenium.webdriver.chrome.service import Service

    opts = Options()
    opts.binary_location = str(CHROMIUM)
    for flag in FLAGS:
        opts.add_argument(flag)
    opts.add_argument(f"--user-data-dir={tmp_path_factory.mktemp('chromium-profile')}")
    opts.set_capability("goog:loggingPrefs", {"browser": "ALL"})
    driver = webdriver.Chrome(service=Service(str(CHROMEDRIVER)), options=opts)
    driver.set_page_load_timeout(120)
    try:
        yield driver
    finally:
        driver.quit()


TWO = ("translate", "robust-friction")
"""The experiments of the report the browser opens: two closed-loop scenarios (the whole quick report, with
its benchmark and every experiment, is checked in tests/system/report/test_reproduce_e2e.py)."""


@pytest.fixture(scope="session")
def quick_report(tmp_path_factory):
    """``stickslip reproduce --quick`` of the two experiments :data:`TWO`, run once; its folder."""
    _require_browser()
    from stickslip.report.reproduce import reproduce

    out = tmp_path_factory.mktemp("reproduce") / "r"
    t0 = time.perf_counter()
    code = reproduce(out, quick=True, workers=1, names=list(TWO), command=["stickslip", "reproduce", "--quick"])
    print(f"reproduce --quick of {TWO}: {time.perf_counter() - t0:.1f} s, load {os.getloadavg()}", file=sys.stderr)
    assert code == 0
    return out


def inspect(driver, url: str) -> dict:
    """Load ``url`` and report what a user would see go wrong: images not loaded, tables, console errors."""
    driver.get_log("browser")  # drop what earlier pages logged
    driver.get(url)
    for _ in range(200):
        if driver.execute_script("return document.readyState") == "complete":
            break
        time.sleep(0.1)
    images = driver.execute_script(
        "return Array.from(document.images).map(i => [i.alt, i.complete, i.naturalWidth]);"
    )
    tables = driver.execute_script("return document.querySelectorAll('table').length;")
    errors = [e for e in driver.get_log("browser") if e.get("level") == "SEVERE"]
    return {"images": images, "broken": [a for a, done, w in images if not done or w == 0], "tables": tables,
            "errors": errors}  # fmt: skip


def test_the_checks_catch_a_broken_page(browser, tmp_path):
    """The inspection fails on what it must catch: an image that does not decode and a console error."""
    good = base64.b64encode((helpers.DATA / "pixel.png").read_bytes()).decode()
    page = tmp_path / "broken.html"
    page.write_text(f'<!DOCTYPE html><html><body><img alt="ok" src="data:image/png;base64,{good}">'
                    '<img alt="bad" src="data:image/png;base64,AAAA"><table><tr><td>1</td></tr></table>'
                    '<script>console.error("boom")</script></body></html>')  # fmt: skip
    seen = inspect(browser, page.as_uri())
    assert seen["broken"] == ["bad"] and seen["tables"] == 1
    assert any("boom" in e["message"] for e in seen["errors"])


def test_quick_report_in_a_browser(browser, quick_report):
    page = quick_report / "report.html"
    seen = inspect(browser, page.as_uri())
    ARTIFACTS.mkdir(parents=True, exist_ok=True)
    browser.save_screenshot(str(ARTIFACTS / "report_quick.png"))
    shutil.copy(quick_report / "reproduce.json", ARTIFACTS / "reproduce_quick.json")
    assert seen["errors"] == []
    figures = sum(1 for d in quick_report.iterdir() if d.is_dir() for _ in d.glob("*.png"))
    assert seen["broken"] == [] and figures >= 4
    assert len(seen["images"]) == figures  # every figure of every experiment is in the page
    assert seen["tables"] == page.read_text().count("<table>")  # every table of the file is in the page
    js = browser.execute_script
    closed = js("return document.getElementById('closed-loop').nextElementSibling.nextElementSibling.innerText;")
    assert "translate" in closed and "robust-friction" in closed
    # at 1400 px no table is wider than the page (none scrolls sideways), no table is there twice, and every
    # figure's caption says what it shows (not only its file's name)
    wide = js("return Array.from(document.querySelectorAll('table'))"
              ".filter(t => t.scrollWidth > t.clientWidth + 1)"
              ".map(t => [t.caption ? t.caption.innerText : '', t.scrollWidth, t.clientWidth]);")  # fmt: skip
    assert wide == [], wide
    tables = js("return Array.from(document.querySelectorAll('table')).map(t => t.innerHTML);")
    assert len(set(tables)) == len(tables)
    captions = js("return Array.from(document.querySelectorAll('figcaption')).map(c => c.innerText);")
    assert len(captions) == figures and all(len(c.split("(")[0].strip()) > 20 for c in captions), captions
    rows = js("return document.querySelectorAll('#deviation-table tbody tr').length;")
    assert rows == len(DEVIATIONS)
    assert js("return document.getElementById('quick-banner') !== null;")
    assert "Nothing: every experiment completed" in js("return document.body.innerText;")
    record = json.loads((quick_report / "reproduce.json").read_text())
    assert record["status"] == "complete" and record["settings"]["quick"] is True
    # a click shows a figure at the page's full width (no script: a focused figure), a click elsewhere shrinks it
    from selenium.webdriver.common.by import By

    width = "return document.querySelector('figure').getBoundingClientRect().width;"
    small, page_width = js(width), js("return document.body.clientWidth;")
    browser.find_element(By.CSS_SELECTOR, "figure img").click()
    large = js(width)
    assert small < 0.5 * page_width and large > 0.9 * (page_width - 50), (small, large, page_width)
    browser.find_element(By.TAG_NAME, "h1").click()
    assert js(width) == pytest.approx(small)
