"""Measuring the workbench inside a headless chromium page (playwright), for the browser
tests and ``hcsp bench workbench``.

Measurements that must not include playwright's own round trips (click → text latency,
updates per second) run inside the page with ``performance.now()`` and a
``MutationObserver`` that reads ``textContent`` (no layout, unlike ``innerText``), so
the measuring itself costs the page little. playwright is imported by the callers (it is
a test dependency); these functions only take its ``Page``.
"""

from __future__ import annotations

import os
import re
import shutil
import time
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from playwright.sync_api import Page

CHROMIUM = "/usr/bin/chromium"
CHROMIUM_ARGS: tuple[str, ...] = (
    "--no-sandbox",
    "--disable-gpu",
    "--use-angle=swiftshader",
    "--enable-unsafe-swiftshader",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--no-first-run",
)

def find_chromium() -> str | None:
    """Debian's chromium binary, or None when it is not installed."""
    if Path(CHROMIUM).is_file() and os.access(CHROMIUM, os.X_OK):
        return CHROMIUM
    return shutil.which("chromium")


_CLICK_LATENCY_JS = """
async ([label, pattern, expected, timeoutMs]) => {
    const re = new RegExp(pattern);
    const read = () => { const m = re.exec(document.body.textContent); return m ? m[1] : null; };
    const btn = [...document.querySelectorAll('button')]
        .find(b => b.innerText.trim() === label);
    if (!btn) return {error: `no button ${label}`};
    const before = read();
    return await new Promise((resolve) => {
        let t0 = 0;
        const done = (ok) => {
            obs.disconnect(); clearTimeout(timer);
            resolve({ms: performance.now() - t0, ok, before, after: read()});
        };
        const obs = new MutationObserver(() => { if (read() === expected) done(true); });
        obs.observe(document.body, {subtree: true, childList: true, characterData: true});
        const timer = setTimeout(() => done(false), timeoutMs);
        t0 = performance.now();
        btn.click();
    });
}
"""


@dataclass(frozen=True)
class Latency:
    ms: float
    before: str | None
    after: str | None


def click_latency(
    page: Page, label: str, pattern: str, expected: str, *, timeout: float = 10.0
) -> Latency:
    """Click ``label`` in the page and time until ``pattern``'s group 1 reads ``expected``.

    Timed in the page (``performance.now()`` from the click to the DOM mutation that
    shows the text), so playwright's round trips are not counted.
    """
    result = page.evaluate(_CLICK_LATENCY_JS, [label, pattern, expected, timeout * 1000])
    assert "error" not in result, result["error"]
    assert result["ok"], (
        f"{label!r}: {pattern!r} went {result['before']!r} -> {result['after']!r}, "
        f"not {expected!r}, within {timeout} s"
    )
    return Latency(float(result["ms"]), result["before"], result["after"])


_DISTINCT_VALUES_JS = """
async ([pattern, seconds]) => {
    const re = new RegExp(pattern);
    const seen = [];
    const read = () => {
        const m = re.exec(document.body.textContent);
        if (m && (seen.length === 0 || seen[seen.length - 1][0] !== m[1])) {
            seen.push([m[1], performance.now()]);
        }
    };
    const obs = new MutationObserver(read);
    read();
    const t0 = performance.now();
    obs.observe(document.body, {subtree: true, childList: true, characterData: true});
    await new Promise(r => setTimeout(r, seconds * 1000));
    obs.disconnect();
    return {seen, elapsed: performance.now() - t0};
}
"""


@dataclass(frozen=True)
class Samples:
    values: list[str]
    times_ms: list[float]
    elapsed_s: float

    @property
    def changes(self) -> int:
        """How many times the value changed during the sampling (first value excluded)."""
        return max(len(self.values) - 1, 0)

    @property
    def rate(self) -> float:
        """Changes per second."""
        return self.changes / self.elapsed_s


def sample_changes(page: Page, pattern: str, seconds: float) -> Samples:
    """Watch ``pattern``'s group 1 in the page's text for ``seconds`` (MutationObserver)."""
    result = page.evaluate(_DISTINCT_VALUES_JS, [pattern, seconds])
    seen = result["seen"]
    return Samples(
        [str(v) for v, _ in seen], [float(t) for _, t in seen], float(result["elapsed"]) / 1000
    )


def settle(page: Page, pattern: str, *, quiet_ms: float = 400, timeout: float = 10.0) -> str:
    """Wait until the page text's ``pattern`` (group 1) stops changing for ``quiet_ms``;
    return it (AssertionError when it keeps changing for ``timeout`` s)."""
    last, since = None, time.monotonic()
    deadline = since + timeout
    while time.monotonic() < deadline:
        match = re.search(pattern, str(page.evaluate("() => document.body.innerText")))
        now = match.group(1) if match else None
        if now != last:
            last, since = now, time.monotonic()
        elif (time.monotonic() - since) * 1000 >= quiet_ms:
            return str(now)
        page.wait_for_timeout(30)
    raise AssertionError(f"{pattern!r} kept changing for {timeout} s (last {last!r})")
