"""The built documentation site works in a real browser: every page loads without a console
error, a failed request or a script error, every image renders, and the search finds
"certified". ``make docs-check`` builds the site (``make docs``) and runs this; without a built
site/ the test is skipped. The browser is Debian's Chromium (``apt-get install chromium``),
driven by Playwright, on a local http.server: nothing leaves 127.0.0.1."""

from __future__ import annotations

import functools
import http.server
import shutil
import threading
from collections.abc import Iterator
from pathlib import Path

import pytest

SITE = Path(__file__).resolve().parents[2] / "site"
CHROMIUM = "/usr/bin/chromium"
CHROMIUM_FLAGS = [
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--no-first-run",
]
SEARCH_TERM = "certified"
TIMEOUT_MS = 30_000

pytestmark = pytest.mark.skipif(
    not (SITE / "index.html").is_file(), reason="site/ not built: `make docs-check` builds it"
)


def pages() -> list[str]:
    """Every page of the site, as its URL path."""
    paths = []
    for index in sorted(SITE.rglob("index.html")):
        folder = index.parent.relative_to(SITE).as_posix()
        paths.append("/" if folder == "." else f"/{folder}/")
    return paths


class _QuietHandler(http.server.SimpleHTTPRequestHandler):
    def log_message(self, format: str, *args: object) -> None:
        pass


@pytest.fixture(scope="module")
def site_url() -> Iterator[str]:
    handler = functools.partial(_QuietHandler, directory=str(SITE))
    server = http.server.ThreadingHTTPServer(("127.0.0.1", 0), handler)
    thread = threading.Thread(target=server.serve_forever, daemon=True)
    thread.start()
    try:
        yield f"http://127.0.0.1:{server.server_address[1]}"
    finally:
        server.shutdown()
        server.server_close()


@pytest.fixture(scope="module")
def browser():
    if shutil.which(CHROMIUM) is None:
        pytest.fail(f"{CHROMIUM} missing: apt-get install chromium (the docs check needs it)")
    from playwright.sync_api import sync_playwright

    with sync_playwright() as p:
        chromium = p.chromium.launch(executable_path=CHROMIUM, args=CHROMIUM_FLAGS)
        yield chromium
        chromium.close()


def test_site_has_every_section() -> None:
    found = set(pages())
    for path in ("/", "/solvers/", "/cli/", "/api/", "/notebooks/01_formulations/"):
        assert path in found


def test_every_page_loads_cleanly(browser, site_url: str) -> None:
    problems: list[str] = []
    page = browser.new_page()
    current = {"path": ""}
    page.on(
        "console",
        lambda m: m.type == "error" and problems.append(f"{current['path']}: console: {m.text}"),
    )
    page.on("pageerror", lambda e: problems.append(f"{current['path']}: script: {e}"))
    # a request the browser cancels (net::ERR_ABORTED: the previous page's search worker still
    # loading when the next page is opened) is not a failure of either page; the search itself
    # is checked by test_search_finds_certified
    page.on(
        "requestfailed",
        lambda r: (
            r.failure != "net::ERR_ABORTED"
            and problems.append(f"{current['path']}: request failed: {r.url} {r.failure}")
        ),
    )
    images = 0
    for path in pages():
        current["path"] = path
        response = page.goto(site_url + path, wait_until="load", timeout=TIMEOUT_MS)
        assert response is not None and response.ok, f"{path}: {response and response.status}"
        broken = page.eval_on_selector_all(
            "article img",
            "imgs => imgs.filter(i => !(i.complete && i.naturalWidth > 0)).map(i => i.src)",
        )
        problems += [f"{path}: image not rendered: {src}" for src in broken]
        images += page.eval_on_selector_all("article img", "imgs => imgs.length")
    page.close()
    assert not problems, "\n".join(problems)
    assert images > 0  # the reports' and simulations' figures are on their pages


def test_search_finds_certified(browser, site_url: str) -> None:
    page = browser.new_page()
    page.goto(site_url + "/", wait_until="load", timeout=TIMEOUT_MS)
    page.fill("input.md-search__input", SEARCH_TERM)
    results = page.locator(".md-search-result__item")
    results.first.wait_for(timeout=TIMEOUT_MS)
    assert results.count() > 0
    assert SEARCH_TERM in results.first.inner_text().lower()
    page.close()
