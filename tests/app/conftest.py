"""Fixtures for the browser tests: headless chromium (playwright) and in-process workbenches.

Chromium is Debian's (``apt-get install chromium``; ``.ci/run`` installs it). Without it
the browser tests are skipped with a message — except under ``CI=true``, where a missing
browser (or playwright) fails them: CI must run them.
"""

from __future__ import annotations

import os
import threading
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import TYPE_CHECKING, Any

import pytest

from tests.app.browser import CHROMIUM_ARGS, VIEWPORT, find_chromium

if TYPE_CHECKING:
    from playwright.sync_api import BrowserContext, Page, Playwright

    from hcsp_app.workbench import Workbench

REPO = Path(__file__).resolve().parents[2]
SCENES = REPO / "scenes"


def _unavailable(why: str) -> None:
    if os.environ.get("CI") == "true":
        pytest.fail(f"{why} (CI=true: the browser tests must run, not skip)", pytrace=False)
    pytest.skip(why)


@pytest.fixture(scope="session")
def chromium_path() -> str:
    """Path of the chromium binary (skip without it; fail under CI=true)."""
    path = find_chromium()
    if path is None:
        _unavailable(
            "chromium is not installed (apt-get install chromium); the browser tests need it"
        )
    assert path is not None
    return path


@pytest.fixture(scope="session")
def playwright_driver(chromium_path: str) -> Iterator[Playwright]:
    """playwright's driver, started once for the session."""
    try:
        from playwright.sync_api import sync_playwright
    except ImportError:
        _unavailable("the playwright package is not installed (pip install -e '.[test]')")
        raise
    with sync_playwright() as driver:
        yield driver


@pytest.fixture(scope="module")
def browser(
    playwright_driver: Playwright, chromium_path: str, tmp_path_factory: pytest.TempPathFactory
) -> Iterator[BrowserContext]:
    """One headless chromium per test module, with a fresh profile (``--user-data-dir``)."""
    context = playwright_driver.chromium.launch_persistent_context(
        str(tmp_path_factory.mktemp("chromium-profile")),
        executable_path=chromium_path,
        headless=True,
        args=list(CHROMIUM_ARGS),
        viewport=VIEWPORT,  # type: ignore[arg-type]
    )
    context.set_default_timeout(20_000)
    try:
        yield context
    finally:
        context.close()


@pytest.fixture
def page(browser: BrowserContext) -> Iterator[Page]:
    """A new tab (closed after the test); page errors are kept in ``page.errors``."""
    tab = browser.new_page()
    errors: list[str] = []
    tab.on("pageerror", lambda exc: errors.append(str(exc)))
    tab.errors = errors  # type: ignore[attr-defined]
    try:
        yield tab
    finally:
        tab.close()


WorkbenchFactory = Callable[..., "Workbench"]


@pytest.fixture(scope="session")
def _closing() -> Iterator[list[threading.Thread]]:
    """Workbenches closing in the background (viser's ``stop`` takes ~5 s); joined at the end."""
    threads: list[threading.Thread] = []
    yield threads
    for thread in threads:
        thread.join(timeout=60)
    stuck = [t.name for t in threads if t.is_alive()]
    assert not stuck, f"workbenches that did not close within 60 s: {stuck}"


@pytest.fixture
def workbench(_closing: list[threading.Thread]) -> Iterator[WorkbenchFactory]:
    """Start ``Workbench(scene, port=0, seed=..., ...)`` in-process; all close after the test.

    Call it as ``workbench(SCENES / "gates_3.yaml", seed=0, scenes_dir=...)``. Closing
    stops the planner thread and the render loop at once and lets viser's server stop in
    the background.
    """
    from hcsp_app.workbench import Workbench

    started: list[Workbench] = []

    def start(scene: str | Path, *, seed: int | None = 0, **kwargs: Any) -> Workbench:
        bench = Workbench(Path(scene), host="127.0.0.1", port=0, seed=seed, **kwargs)
        started.append(bench)
        return bench

    try:
        yield start
    finally:
        for bench in reversed(started):
            bench.session.pause()
            thread = threading.Thread(target=bench.close, name=f"close {bench.url}", daemon=True)
            thread.start()
            _closing.append(thread)
