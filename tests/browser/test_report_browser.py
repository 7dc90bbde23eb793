"""The reports opened in a real browser: headless Chromium driven by Selenium.

Each kind of report (the seed-000 demo's index, design, certificates,
repetitive control, one ILC run and the seed-002 index) is loaded from
``file://`` and checked for: no console errors, every image decoded
(``naturalWidth > 0``), the animations' frames advancing, the table numbers
equal to the JSON they name, and no request other than ``file:`` or ``data:``
(resource timing entries and Chrome's network log). A screenshot of each page
is kept under ``test-artifacts/browser/`` at the repository root.

The browser is required: when Chromium or its driver is missing the tests
fail (``.ci/run`` installs them), they are never skipped.
"""

from __future__ import annotations

import json
import math
import re
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
ARTIFACTS = ROOT / "test-artifacts" / "browser"

CHROME_ARGS = (
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--disable-quic",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--window-size=1200,1600",
)


def _find(*names):
    for name in names:
        path = shutil.which(name) or (
            f"/usr/bin/{name}" if Path(f"/usr/bin/{name}").exists() else None
        )
        if path:
            return path
    return None


@pytest.fixture(scope="module")
def browser():
    # Selenium is in the test extra; a missing one is an error, not a skip.
    from selenium import webdriver
    from selenium.webdriver.chrome.service import Service

    chrome = _find("chromium", "chromium-browser", "google-chrome")
    driver_path = _find("chromedriver")
    if chrome is None or driver_path is None:
        pytest.fail(
            "Chromium and chromedriver are needed (apt-get install chromium chromium-driver)"
        )
    opts = webdriver.ChromeOptions()
    opts.binary_location = chrome
    profile = tempfile.mkdtemp(prefix="repetita-chrome-")
    for arg in (*CHROME_ARGS, f"--user-data-dir={profile}"):
        opts.add_argument(arg)
    opts.set_capability("goog:loggingPrefs", {"browser": "ALL", "performance": "ALL"})
    driver = webdriver.Chrome(service=Service(driver_path), options=opts)
    try:
        yield driver
    finally:
        driver.quit()
        shutil.rmtree(profile, ignore_errors=True)


def _run_demo(out: Path) -> None:
    proc = subprocess.run(
        [sys.executable, "-m", "repetita", "demo", "--outdir", str(out)],
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert proc.returncode == 0, proc.stderr


@pytest.fixture(scope="module")
def reports(tmp_path_factory):
    """A seed-000 demo folder and a small seed-002 one, with their reports."""
    from repetita.io import write_json
    from repetita.report import write_reports
    from repetita.writers.ilc import run_redundant_demo

    base = tmp_path_factory.mktemp("reports")
    _run_demo(base / "scara")
    red = base / "redundant"
    summary = run_redundant_demo(red, trials=4, cases=("straight", "singular_off"))
    write_json(red / "summary.json", summary)
    write_reports(red)
    return base


PAGES = {
    "scara-index": "scara/report.html",
    "design": "scara/design/report.html",
    "robustness": "scara/robustness/report.html",
    "rc-model": "scara/learning/rc-model/report.html",
    "ilc-straight": "redundant/straight/report.html",
    "redundant-index": "redundant/report.html",
}


def _network_urls(driver) -> list[str]:
    """URLs Chrome was asked to fetch since the last call (its performance log)."""
    urls = []
    for entry in driver.get_log("performance"):
        msg = json.loads(entry["message"])["message"]
        if msg.get("method") == "Network.requestWillBeSent":
            urls.append(msg["params"]["request"]["url"])
    return urls


def _foreign(urls) -> list[str]:
    return [u for u in urls if not (u.startswith("file:") or u.startswith("data:"))]


def _load(driver, page: Path, shot: str):
    driver.get_log("browser")  # drain what earlier pages left
    driver.get_log("performance")
    driver.get(page.as_uri())
    driver.execute_script("return document.readyState")
    ARTIFACTS.mkdir(parents=True, exist_ok=True)
    height = driver.execute_script("return document.body.scrollHeight")
    driver.set_window_size(1200, min(max(int(height), 800), 6000))
    driver.save_screenshot(str(ARTIFACTS / f"{shot}.png"))


def _rounding_tolerance(text: str) -> float:
    """Half a unit in the last digit shown, e.g. "0.52" → 0.005, "1.2e-05" → 5e-7."""
    m = re.fullmatch(r"-?\d+(?:\.(\d+))?(?:e([+-]?\d+))?", text)
    assert m, text
    decimals = len(m.group(1) or "")
    exponent = int(m.group(2) or 0)
    return 0.5 * 10.0 ** (exponent - decimals)


@pytest.mark.parametrize("name", list(PAGES))
def test_report_in_the_browser(browser, reports, name):
    page = reports / PAGES[name]
    _load(browser, page, name)

    # No console errors (a blocked request or a script error would be SEVERE).
    severe = [e for e in browser.get_log("browser") if e["level"] == "SEVERE"]
    assert severe == [], severe

    # Every image decoded.
    images = browser.execute_script(
        "return Array.from(document.images).map(i => [i.alt, i.complete, i.naturalWidth]);"
    )
    bad = [img for img in images if not (img[1] and img[2] > 0)]
    assert bad == [], bad

    # Table numbers equal the JSON they name (within the rounding shown).
    cells = browser.execute_script(
        "return Array.from(document.querySelectorAll('td[data-source]'))"
        ".map(td => [td.dataset.source, td.dataset.scale, td.textContent]);"
    )
    assert cells, "the report has no table numbers"
    cache = {}
    for source, scale, text in cells:
        fname, key = source.split(":", 1)
        if fname not in cache:
            cache[fname] = json.loads((page.parent / fname).read_text())
        value = cache[fname]
        for part in key.split("."):
            value = value[int(part)] if isinstance(value, list) else value[part]
        shown = text.split()[0]
        expected = value * float(scale)
        assert math.isclose(float(shown), expected, abs_tol=_rounding_tolerance(shown) * 1.0001), (
            source,
            text,
            value,
        )

    # Animations advance (their players update data-frame on each new frame).
    anims = browser.execute_script(
        "return Array.from(document.querySelectorAll('.anim')).map(a => a.id);"
    )
    if name in ("design", "rc-model", "ilc-straight"):
        assert anims, "this report should show the arm in motion"
    for anim_id in anims:
        first = browser.execute_script(
            "var a = document.getElementById(arguments[0]);"
            "return [a.dataset.frame, a.querySelector('img').src.length];",
            anim_id,
        )
        deadline = time.monotonic() + 5.0
        while time.monotonic() < deadline:
            now = browser.execute_script(
                "return document.getElementById(arguments[0]).dataset.frame;", anim_id
            )
            if now != first[0]:
                break
            time.sleep(0.1)
        assert now != first[0], f"{anim_id}: frames do not advance"
        width = browser.execute_script(
            "return document.getElementById(arguments[0]).querySelector('img').naturalWidth;",
            anim_id,
        )
        assert width > 0

    # No network: neither resource entries nor requests other than file: and data:.
    resources = browser.execute_script(
        "return performance.getEntriesByType('resource').map(e => e.name);"
    )
    assert _foreign(resources) == []
    assert _foreign(_network_urls(browser)) == []
    assert (ARTIFACTS / f"{name}.png").stat().st_size > 0


def test_network_check_sees_a_request(browser, tmp_path):
    """The checks above can fail: a page that loads a remote image is caught."""
    page = tmp_path / "remote.html"
    page.write_text('<!DOCTYPE html><html><body><img src="http://127.0.0.1:9/x.png"></body></html>')
    browser.get_log("performance")
    browser.get(page.as_uri())
    time.sleep(0.3)
    urls = _network_urls(browser)
    assert _foreign(urls) == ["http://127.0.0.1:9/x.png"]
    images = browser.execute_script("return Array.from(document.images).map(i => i.naturalWidth);")
    assert images == [0]
