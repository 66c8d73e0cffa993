"""Debian's headless Chromium driven by Playwright, as every browser test opens it."""

from __future__ import annotations

import os
import shutil
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path

import pytest

from smi_console.bench.console import BROWSER_ARGS as ARGS  # the console bench's browser
from smi_console.bench.console import CHROMIUM

ARTIFACTS = Path(__file__).resolve().parents[2] / "test-artifacts" / "console"

HAVE_CHROMIUM = shutil.which("chromium") is not None or Path(CHROMIUM).exists()
IN_CI = os.environ.get("CI", "").lower() in ("1", "true", "yes")
# A page on software WebGL shares 2 slow cores with the live loop: every bound of a
# browser test is 3x what a quiet fast machine needs (CI once missed 30 s ones).
TIMEOUT_SCALE = 3  # (an int: Playwright takes the scaled milliseconds as they are)
PAGE_TIMEOUT_MS = 120_000  # Playwright's default for every call on a page (its own: 30 s)

# the marks of a browser test (skipped off CI without Debian's chromium)
MARKS = [
    pytest.mark.browser,
    pytest.mark.slow,
    pytest.mark.skipif(
        not HAVE_CHROMIUM and not IN_CI,
        reason="Debian chromium is not installed (apt-get install chromium chromium-driver)",
    ),
]


def until(cond: Callable[[], object], timeout: float, what: str) -> object:
    """``cond()`` once it is truthy, polled every 0.2 s; fails after ``timeout`` s times
    TIMEOUT_SCALE (a bound, never a wait: a passing test returns as soon as it holds)."""
    timeout *= TIMEOUT_SCALE
    t0 = time.monotonic()
    while True:
        v = cond()
        if v:
            return v
        assert time.monotonic() - t0 < timeout, f"timed out after {timeout} s waiting for {what}"
        time.sleep(0.2)


@contextmanager
def browser_page(width: int = 1400, height: int = 1000) -> Iterator:
    """A page of a freshly launched Chromium; afterwards no script error and no dialog
    may have happened on it (in CI a missing Chromium or Playwright fails the test)."""
    assert HAVE_CHROMIUM, f"CI is set but {CHROMIUM} is missing: .ci/run installs it"
    if IN_CI:
        from playwright import sync_api
    else:
        sync_api = pytest.importorskip("playwright.sync_api")
    ARTIFACTS.mkdir(parents=True, exist_ok=True)
    errors: list[str] = []
    with sync_api.sync_playwright() as p:
        browser = p.chromium.launch(executable_path=CHROMIUM, args=ARGS)
        try:
            page = browser.new_page(viewport={"width": width, "height": height})
            # software WebGL on a small CI machine: a scene change compiles its shaders on
            # the CPU, and a screenshot or a locator can wait that long (30 s was not enough)
            page.set_default_timeout(PAGE_TIMEOUT_MS)
            page.on("pageerror", lambda e: errors.append(str(e)))
            page.on("dialog", lambda d: (errors.append("dialog: " + d.message), d.dismiss()))
            yield page
        finally:
            browser.close()
    assert not errors, errors
