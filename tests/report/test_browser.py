"""report.html in a real browser: Debian's Chromium driven by Playwright (pip's package, never its
browser download).  A short real sweep gives both pages: a run's report.html (the sweep's
``reports = true``) and the sweep's own.  Each page must load with no console error, no page
error and no request leaving the file; on the run's page a drag zooms the time axis of the
panels, a double-click resets it and hovering shows the values under the cursor.

Skipped, saying why, only where no Chromium can be had (``.ci/run`` installs Debian's as root).
"""
from __future__ import annotations

import os
import shutil
from pathlib import Path

import pytest

from bench.cli import main

ROOT = Path(__file__).resolve().parents[2]
DESCENT = ROOT / "sweeps" / "descent.toml"
#: tsplot.js's left and right paddings of a panel (px) and the height of its canvas.
PAD_LEFT, PAD_RIGHT, PANEL_HEIGHT = 62, 14, 196


def chromium() -> str | None:
    """Debian's Chromium (``apt-get install chromium``), or one on PATH."""
    for candidate in ("/usr/bin/chromium", shutil.which("chromium"), shutil.which("chromium-browser")):
        if candidate and os.access(candidate, os.X_OK):
            return candidate
    return None


@pytest.fixture(scope="module")
def browser():
    sync_api = pytest.importorskip("playwright.sync_api", reason="playwright is not installed (pip install "
                                   "'.[test]')")
    executable = chromium()
    if executable is None:
        pytest.skip("no Chromium on this machine (/usr/bin/chromium: apt-get install chromium; .ci/run does it "
                    "as root)")
    with sync_api.sync_playwright() as playwright:
        browser = playwright.chromium.launch(executable_path=executable, headless=True,
                                             args=["--no-sandbox", "--disable-gpu"])
        yield browser
        browser.close()


@pytest.fixture(scope="module")
def sweep_dir(tmp_path_factory) -> Path:
    """Two 6 s runs of the descent, with their own reports, and the sweep's report."""
    out = tmp_path_factory.mktemp("browser") / "sweep"
    spec = out.parent / "tiny.toml"
    spec.write_text(f'[sweep]\nname = "tiny"\nscenarios = ["{DESCENT}"]\nseed = 5\nseeds = 2\nreports = true\n'
                    '[set]\n"scenario.duration_s" = 6.0\n')
    assert main(["sweep", str(spec), "--out", str(out), "--workers", "1", "-q"]) in (0, 1)
    return out


class Page:
    """A page opened from disk, with what it logged: console errors, page errors, requests elsewhere."""

    def __init__(self, browser, path: Path):
        self.page = browser.new_page(viewport={"width": 1280, "height": 900})
        self.errors: list[str] = []
        self.requests: list[str] = []
        self.page.on("console", lambda m: self.errors.append(f"console: {m.text}") if m.type == "error" else None)
        self.page.on("pageerror", lambda e: self.errors.append(f"page error: {e}"))
        self.page.on("request", lambda r: None if r.url.startswith(("file:", "data:")) else self.requests.append(r.url))
        self.page.goto(path.resolve().as_uri())
        self.page.wait_for_load_state("load")

    def view(self) -> tuple[float, float]:
        """The time axis the panels show (s), as tsplot.js publishes it on its container."""
        start, end = self.page.get_attribute("#tsplot", "data-view").split()
        return float(start), float(end)

    def at(self, panel: int, share: float) -> tuple[float, float]:
        """The point of panel ``panel`` at ``share`` of its time axis, half-way down (page px)."""
        canvas = self.page.locator(".tsp-over").nth(panel)
        canvas.scroll_into_view_if_needed()
        box = canvas.bounding_box()
        width = box["width"] - PAD_LEFT - PAD_RIGHT
        return box["x"] + PAD_LEFT + share * width, box["y"] + PANEL_HEIGHT / 2


def test_the_run_report_renders_zooms_resets_and_reads_out_in_chromium(browser, sweep_dir):
    run_dir = next(p for p in sorted((sweep_dir / "runs").iterdir()) if (p / "report.html").is_file())
    page = Page(browser, run_dir / "report.html")
    assert page.page.locator(".tsp canvas").count() >= 2 * 7            # base and overlay of every panel
    assert page.page.locator("figure img").count() == 3                 # the paper's figures, embedded
    full = page.view()
    assert full[0] == pytest.approx(0.0, abs=0.02) and full[1] == pytest.approx(6.0, abs=0.05)

    x0, y = page.at(0, 0.25)
    x1, _ = page.at(0, 0.50)
    page.page.mouse.move(x0, y)
    page.page.mouse.down()
    page.page.mouse.move(x1, y, steps=8)
    page.page.mouse.up()
    zoomed = page.view()
    assert zoomed[0] == pytest.approx(1.5, abs=0.1) and zoomed[1] == pytest.approx(3.0, abs=0.1)

    page.page.mouse.move(*page.at(2, 0.5))                            # the read-out of every panel follows
    readouts = page.page.locator(".tsp-read").all_text_contents()
    assert readouts[0].startswith("t = 2.2") and "true depth" in readouts[0] and " m" in readouts[0]
    assert all(r.startswith(readouts[0].split("   ")[0]) for r in readouts)

    page.page.mouse.dblclick(*page.at(1, 0.5))
    assert page.view() == full
    page.page.screenshot(path=str(run_dir / "screenshot.png"), full_page=True)
    assert page.errors == [] and page.requests == []


def test_the_sweep_report_renders_in_chromium_with_its_figures_and_links(browser, sweep_dir):
    page = Page(browser, sweep_dir / "report.html")
    assert page.page.locator("h1").inner_text().startswith("Sweep tiny")
    images = page.page.locator("img")
    assert images.count() >= 1
    assert all(images.nth(i).evaluate("img => img.naturalWidth > 300") for i in range(images.count()))
    links = page.page.locator("table a").evaluate_all("links => links.map(a => a.getAttribute('href'))")
    assert links and all((sweep_dir / href).is_file() for href in links)
    page.page.screenshot(path=str(sweep_dir / "screenshot.png"), full_page=True)
    assert page.errors == [] and page.requests == []
