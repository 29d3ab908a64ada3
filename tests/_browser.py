"""Headless Chromium for the page tests (not a test module): Debian's chromium driven by Playwright.

The pages' Content-Security-Policy allows no ``eval``: give ``wait_for_function`` an arrow function
(``"() => ..."``), which Playwright compiles once; a bare expression is compiled again on every
poll, and the page refuses that.
"""

from __future__ import annotations

import os
import shutil
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

import pytest

CHROMIUM = os.environ.get("REGIONMAP_TEST_CHROMIUM", "/usr/bin/chromium")
# no sandbox as root; and nothing that phones home: the machine has no internet
ARGS = [
    "--no-sandbox",
    "--disable-gpu",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--no-first-run",
    "--disable-quic",
]
TIMEOUT_MS = 30_000


def unavailable(why: str) -> None:
    """Skip, or fail under CI (where .ci/extras.sh installs the browser)."""
    if os.environ.get("CI"):
        pytest.fail(f"browser tests cannot run under CI: {why} (.ci/extras.sh installs them)")
    pytest.skip(why)


@contextmanager
def chromium() -> Iterator[Any]:
    """A launched headless Chromium (a Playwright Browser); skips when there is none."""
    try:
        from playwright.sync_api import sync_playwright
    except ImportError:
        unavailable("the playwright package is not installed")
    if not (Path(CHROMIUM).exists() or shutil.which(CHROMIUM)):
        unavailable(f"no Chromium at {CHROMIUM}")
    with sync_playwright() as p:
        b = p.chromium.launch(executable_path=CHROMIUM, headless=True, args=ARGS)
        try:
            yield b
        finally:
            b.close()


def watch_policy(pg: Any) -> list[str]:
    """The Content-Security-Policy violations the page's console reports from now on (Chromium logs each)."""
    seen: list[str] = []
    pg.on("console", lambda m: seen.append(m.text) if "Content Security Policy" in m.text else None)
    return seen


def idle(pg: Any) -> None:
    """Wait until the page has no request in flight."""
    pg.wait_for_selector("body[data-busy='0']", state="attached")


def click_region(pg: Any, region_id: int, *, shift: bool = False) -> None:
    """Click the map at the region's label point (inside the region, wherever the polygon's bbox is)."""
    x, y = pg.evaluate(
        """(rid) => {
          const f = window.regionmap.shown.features.find((f) => f.properties.id === rid);
          const svg = document.getElementById('map-view');
          const p = svg.createSVGPoint();
          [p.x, p.y] = [f.properties.label_x, f.properties.label_y];
          const s = p.matrixTransform(svg.getScreenCTM());
          return [s.x, s.y];
        }""",
        region_id,
    )
    if shift:
        pg.keyboard.down("Shift")
    pg.mouse.click(x, y)
    if shift:
        pg.keyboard.up("Shift")
