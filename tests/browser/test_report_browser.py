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


def _run(*argv, status: int = 0) -> None:
    proc = subprocess.run(
        [sys.executable, "-m", "repetita", *map(str, argv)],
        capture_output=True,
        text=True,
        timeout=900,
    )
    assert proc.returncode == status, proc.stderr


@pytest.fixture(scope="module")
def reports(tmp_path_factory):
    """Every demo's folder (the Panda's with 2 learning cycles, a small seed-002 one),
    a URDF arm's ILC run and a synthetic sweep of 10,000 jobs, with their reports."""
    from repetita.io import write_json
    from repetita.models.robot_data import example_robot_dir
    from repetita.report import write_reports
    from repetita.writers.ilc import run_redundant_demo
    from tests.browser.synthetic_sweep import synthetic_sweep

    base = tmp_path_factory.mktemp("reports")
    _run("demo", "--outdir", base / "scara")
    red = base / "redundant"
    summary = run_redundant_demo(red, trials=4, cases=("straight", "singular_off"))
    write_json(red / "summary.json", summary)
    write_reports(red)
    _run("demo", "payload", "--outdir", base / "payload")
    # Two learning cycles are judged not converged (exit 4); the folder is complete.
    _run("demo", "panda", "--cycles", "2", "--outdir", base / "panda", status=4)
    ur5 = example_robot_dir() / "ur_description" / "urdf" / "ur5_robot.urdf"
    _run(
        "learn",
        "ilc",
        "--example",
        "circle3d",
        "--model",
        ur5,
        "--trials",
        "2",
        "--outdir",
        base / "urdf",
        status=4,  # two trials are judged not converged; the folder is complete
    )
    synthetic_sweep(base / "sweep", 10_000)
    write_reports(base / "sweep")
    return base


#: Every folder of :func:`reports`: all its pages are checked.
FOLDERS = ("scara", "redundant", "payload", "panda", "urdf", "sweep")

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


#: Words that are a JSON key, not a name for a reader (snake_case of two or more parts).
_KEY_NAME = re.compile(r"\b[a-z][a-z0-9]*(?:_[a-z0-9]+)+\b")
#: The text a reader reads as labels: headings, captions, heads and first cells, answers.
_LABELS_JS = """
return Array.from(document.querySelectorAll(
  'h1, h2, h3, caption, th, table.summary td:first-child, body > ul > li, nav'))
  .filter(el => !el.closest('details'))
  .map(el => {
    // Column names of a results table and file names are shown as code, as they are.
    var c = el.cloneNode(true);
    c.querySelectorAll('code, .mono').forEach(x => x.remove());
    return c.innerText;
  });
"""
_EMPTY_ROWS_JS = """
return Array.from(document.querySelectorAll('table.summary tbody tr'))
  .filter(tr => Array.from(tr.cells).slice(1).every(td => /^(—|-|)$/.test(td.innerText.trim())))
  .map(tr => tr.innerText);
"""


def _pages(folder: Path) -> list[Path]:
    return sorted(folder.rglob("report.html"))


@pytest.mark.parametrize("name", FOLDERS)
def test_every_page_reads_right_at_any_width(browser, reports, name):
    """Each page of each folder: no "None", no empty row, no key name as a label, no seed
    column where the seed does not apply, and no sideways scroll on a 400 px screen."""
    pages = _pages(reports / name)
    assert pages, name
    # The arms' own names (a URDF's "ur5_robot") are names, not keys.
    arms = {
        json.loads(f.read_text()).get("model")
        for f in (reports / name).rglob("result.json")
        if isinstance(json.loads(f.read_text()).get("model"), str)
    }
    for page in pages:
        where = page.relative_to(reports)
        # The seeds' arms on their tasks; the payload demo designs the seed task first.
        seeded = where.parts[0] in ("scara", "redundant") or where.parts[:2] == (
            "payload",
            "design",
        )
        browser.set_window_size(400, 900)
        browser.get(page.as_uri())
        text = browser.execute_script("return document.body.innerText")
        assert not re.search(r"\bNone\b", text), where
        assert browser.execute_script(_EMPTY_ROWS_JS) == [], where
        labels = " ".join(browser.execute_script(_LABELS_JS))
        keys = sorted(set(_KEY_NAME.findall(labels)) - arms)
        assert keys == [], (where, keys)
        heads = browser.execute_script(
            "return Array.from(document.querySelectorAll('th')).map(th => th.innerText);"
        )
        if not seeded:
            assert not [h for h in heads if h.startswith("seed 00")], where
            assert "Differences from the published numbers" not in text, where
        width = browser.execute_script(
            "return [document.documentElement.scrollWidth, document.documentElement.clientWidth];"
        )
        assert width[0] <= width[1], (where, width)
    browser.set_window_size(1200, 1600)


def test_every_link_resolves_after_the_folders_are_copied(reports, tmp_path):
    """The pages refer only to files inside their folder: a copy elsewhere keeps them whole."""
    from html.parser import HTMLParser

    class Links(HTMLParser):
        def __init__(self):
            super().__init__()
            self.hrefs = []

        def handle_starttag(self, tag, attrs):
            href = dict(attrs).get("href") if tag == "a" else None
            if href is not None:
                self.hrefs.append(href)

    copy = tmp_path / "elsewhere"
    shutil.copytree(reports, copy, ignore=shutil.ignore_patterns("jobs"))
    checked = 0
    for page in _pages(copy):
        parser = Links()
        parser.feed(page.read_text(encoding="utf-8"))
        for href in parser.hrefs:
            if href.startswith("#"):
                continue
            assert "://" not in href and not href.startswith("/"), (page, href)
            if page.parent.name == "sweep" and href.startswith("jobs/"):
                continue  # the synthetic sweep's job folders hold no files
            target = (page.parent / href).resolve()
            assert target.exists(), (page.relative_to(copy), href)
            assert copy.resolve() in target.parents or target == copy.resolve()
            checked += 1
    assert checked > 20


@pytest.mark.parametrize("name", ["scara", "redundant", "payload", "panda", "urdf"])
def test_repetita_report_rebuilds_the_pages_as_the_run_wrote_them(reports, name):
    from repetita.report.build import without_build_time

    pages = _pages(reports / name)
    before = {p: without_build_time(p.read_text(encoding="utf-8")) for p in pages}
    _run("report", reports / name)
    assert _pages(reports / name) == pages
    for p in pages:
        assert without_build_time(p.read_text(encoding="utf-8")) == before[p], p


def test_a_sweep_of_10000_jobs_is_a_small_page_that_opens_fast(browser, reports):
    page = reports / "sweep" / "report.html"
    size = page.stat().st_size
    assert size <= 5e6, size
    browser.get(page.as_uri())
    load_ms = browser.execute_script(
        "var t = performance.getEntriesByType('navigation')[0]; return t.loadEventEnd;"
    )
    assert 0 < load_ms <= 3000, load_ms
    table = "document.getElementById('sweep-rows')"
    assert browser.execute_script(f"return {table}.dataset.rows") == "10000"
    rows = browser.execute_script(f"return {table}.tBodies[0].rows.length")
    assert rows == 100  # a page of the rows at a time
    data = json.loads(
        browser.execute_script("return document.getElementById('sweep-data').textContent")
    )
    assert len(data) == 10_000
    # Sorting by ρ sorts all 10,000 rows: the lowest of them comes first.
    col = browser.execute_script(
        f"return Array.from({table}.tHead.rows[0].cells)"
        ".findIndex(th => th.innerText === 'spectral_radius');"
    )
    browser.execute_script(f"{table}.tHead.rows[0].cells[arguments[0]].click();", col)
    shown = browser.execute_script(
        f"return Array.from({table}.tBodies[0].rows)"
        ".map(tr => parseFloat(tr.cells[arguments[0]].innerText));",
        col,
    )
    every = sorted(float(r[col]) for r in data if r[col] not in ("", None))
    assert shown == sorted(shown) and shown[0] == every[0]
    # A row links to its job's folder.
    href = browser.execute_script(
        f"return {table}.tBodies[0].rows[0].cells[0].querySelector('a').getAttribute('href')"
    )
    assert href.startswith("jobs/") and href.endswith("/")
    print(f"10,000-job sweep page: {size / 1e6:.2f} MB, loaded in {load_ms:.0f} ms")
