"""The documentation site, opened as a reader would: in a real headless Chromium.

The site is ``make docs``'s build (``docs/_build/html``; ``make test`` builds it before the
suite, and this module builds it with the same command if it is missing). A local HTTP
server serves it, and playwright drives Debian's Chromium (``/usr/bin/chromium``; never a
browser download). Checked: the index, one environment page and one API page load with no
console error, no page error and no failed request, every image on them has loaded
(``naturalWidth > 0``), and furo's search page finds ``HVFF-SPSet08-v0`` on the
Environments page. A screenshot of the index is written to the build folder.

Without Chromium or playwright the tests fail with the command that installs them
(``.ci/run`` installs Chromium with apt when it is missing). Set ``HVFF_DOCS_NO_BROWSER=1``
to skip them on a machine that cannot have a browser; CI (``CI`` set) refuses that.
"""

from __future__ import annotations

import functools
import os
import subprocess
import sys
import threading
from collections.abc import Iterator
from http.server import SimpleHTTPRequestHandler, ThreadingHTTPServer
from pathlib import Path
from typing import Any

import pytest

ROOT = Path(__file__).resolve().parents[2]
SITE = ROOT / "docs" / "_build" / "html"
CHROMIUM = Path("/usr/bin/chromium")
ENV_PAGE = "environments.html"
API_PAGE = "api/_autosummary/hvff_gym.envs.navigation.html"
SEARCH_TERM = "HVFF-SPSet08-v0"

# One xdist worker for the module: one build (if needed), one server, one browser.
pytestmark = [pytest.mark.slow, pytest.mark.timeout(900), pytest.mark.xdist_group("docs-site")]


def _browser_or_fail() -> None:
    """Fail (or, with ``HVFF_DOCS_NO_BROWSER=1`` outside CI, skip) without the browser."""
    problems = []
    if not CHROMIUM.exists():
        problems.append(f"{CHROMIUM} is missing: apt-get install -y chromium")
    try:
        import playwright.sync_api  # noqa: F401
    except ImportError:
        problems.append("playwright is missing: pip install -c constraints.txt -e '.[docs]'")
    if not problems:
        return
    message = "the docs browser test needs Debian's Chromium and playwright; " + "; ".join(problems)
    if os.environ.get("HVFF_DOCS_NO_BROWSER") == "1" and not os.environ.get("CI"):
        pytest.skip(message + " (skipped: HVFF_DOCS_NO_BROWSER=1)")
    pytest.fail(message + " (set HVFF_DOCS_NO_BROWSER=1 to skip it outside CI)")


@pytest.fixture(scope="module")
def site_url() -> Iterator[str]:
    """The built site served on a free local port (built first if it is missing)."""
    _browser_or_fail()
    if not (SITE / "index.html").exists():
        cmd = [sys.executable, "-m", "sphinx", "-b", "html", "-W", "--keep-going", "-q"]
        build = subprocess.run(
            [*cmd, str(ROOT / "docs"), str(SITE)], capture_output=True, text=True, timeout=850
        )
        assert build.returncode == 0, f"make docs failed:\n{build.stdout}\n{build.stderr}"
    handler = functools.partial(_QuietHandler, directory=str(SITE))
    server = ThreadingHTTPServer(("127.0.0.1", 0), handler)
    thread = threading.Thread(target=server.serve_forever, daemon=True)
    thread.start()
    try:
        yield f"http://127.0.0.1:{server.server_address[1]}"
    finally:
        server.shutdown()
        server.server_close()


class _QuietHandler(SimpleHTTPRequestHandler):
    """The standard file handler without a log line per request."""

    def log_message(self, format: str, *args: Any) -> None:
        """Say nothing."""


@pytest.fixture(scope="module")
def browser(site_url: str) -> Iterator[Any]:
    """Debian's Chromium, headless, driven by playwright."""
    from playwright.sync_api import sync_playwright

    with sync_playwright() as pw:
        chromium = pw.chromium.launch(executable_path=str(CHROMIUM), headless=True)
        try:
            yield chromium
        finally:
            chromium.close()


def _open(browser: Any, url: str) -> tuple[Any, list[str]]:
    """A new page at ``url``, loaded, and the problems it reported: console errors, page
    errors, failed requests and HTTP errors."""
    page = browser.new_page()
    problems: list[str] = []
    page.on("console", lambda m: m.type == "error" and problems.append(f"console: {m.text}"))
    page.on("pageerror", lambda e: problems.append(f"page error: {e}"))
    page.on("requestfailed", lambda r: problems.append(f"request failed: {r.url}"))
    page.on("response", lambda r: r.status >= 400 and problems.append(f"HTTP {r.status}: {r.url}"))
    page.goto(url, wait_until="load")
    page.wait_for_load_state("networkidle")
    return page, problems


def _images(page: Any) -> list[tuple[str, int]]:
    """``(src, naturalWidth)`` of every image on ``page``."""
    return [
        (src, int(width))
        for src, width in page.evaluate(
            "() => Array.from(document.images).map(i => [i.currentSrc || i.src, i.naturalWidth])"
        )
    ]


@pytest.mark.parametrize(
    ("path", "title", "min_images"),
    [("index.html", "hvff_gym", 1), (ENV_PAGE, "Environments", 1), (API_PAGE, "navigation", 0)],
)
def test_page_loads_cleanly(
    browser: Any, site_url: str, path: str, title: str, min_images: int
) -> None:
    page, problems = _open(browser, f"{site_url}/{path}")
    try:
        assert problems == []
        assert title in page.title()
        images = _images(page)
        assert len(images) >= min_images, f"{path}: expected images, found {images}"
        broken = [src for src, width in images if width <= 0]
        assert broken == [], f"{path}: images that did not load: {broken}"
        if path == "index.html":
            page.screenshot(path=str(SITE / "screenshot-index.png"), full_page=True)
            assert (SITE / "screenshot-index.png").stat().st_size > 10_000
        if path == API_PAGE:
            # autodoc rendered the class with its Markdown sections (docs/_ext/md_docstrings.py)
            assert page.locator("dt#hvff_gym\\.envs\\.navigation\\.NavigationEnv").count() == 1
            assert page.get_by_text("Observation Space", exact=True).count() >= 1
    finally:
        page.close()


def test_search_finds_an_env_id(browser: Any, site_url: str) -> None:
    page, problems = _open(browser, f"{site_url}/search.html?q={SEARCH_TERM}")
    try:
        results = page.locator("#search-results ul.search li a")
        results.first.wait_for(timeout=30_000)
        hrefs = [results.nth(k).get_attribute("href") or "" for k in range(results.count())]
        assert any(h.split("#")[0].endswith(ENV_PAGE) for h in hrefs), hrefs
        assert problems == []
    finally:
        page.close()
