"""Drive viser's React GUI in headless chromium (playwright) the way a user does.

viser 1.1.1 renders its GUI with Mantine components; what these helpers rely on:

* a button is ``<button>`` whose label is its text (``get_by_role("button", name=...)``);
* a number input, text input or dropdown is an ``<input>`` named by a ``<label for=id>``
  beside it (a dropdown is a Mantine Select: ``role="combobox"``, its options open as
  ``role="option"`` elements in a portal);
* a checkbox is an ``<input type="checkbox">`` named by a ``<label for=id>`` the same way;
* a slider's ``<label for=id>`` names the Mantine Slider root, whose thumb carries
  ``role="slider"`` and ``aria-valuemin/max/now``; its track is ``.mantine-Slider-track``;
* markdown renders as ``<p>`` text; a notification is ``.mantine-Notification-root``
  (``role="alert"``) with ``.mantine-Notification-title`` and ``-description``.

Measurements inside the page (click → text latency, updates per second) are
:mod:`hcsp_app.page_probe`'s, shared with ``hcsp bench workbench``.
"""

from __future__ import annotations

import io
import re
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from hcsp_app.page_probe import (  # noqa: F401  (the browser tests use them from here)
    CHROMIUM,
    CHROMIUM_ARGS,
    Latency,
    Samples,
    click_latency,
    find_chromium,
    sample_changes,
)

if TYPE_CHECKING:  # playwright is imported by the fixtures, which skip without it
    from playwright.sync_api import Locator, Page

VIEWPORT = {"width": 1280, "height": 800}
SCREENSHOTS = Path(__file__).resolve().parent / "screenshots"

# Fields of the workbench's status text, e.g. "Iteration: 12  Nodes: 30  Solved: no".
STATUS_FIELDS: tuple[str, ...] = ("Iteration", "Nodes", "Solved", "Failed", "Updates")


# -- reading the page -----------------------------------------------------------------


def page_text(page: Page) -> str:
    """The rendered text of the whole page (GUI panel, markdown, notifications)."""
    return str(page.evaluate("() => document.body.innerText"))


def wait_for_text(page: Page, pattern: str, *, timeout: float = 30.0) -> re.Match[str]:
    """Wait until the page's text matches the regex ``pattern``; return the match."""
    page.wait_for_function(
        "(src) => new RegExp(src).test(document.body.innerText)",
        arg=pattern,
        timeout=timeout * 1000,
        polling=50,
    )
    match = re.search(pattern, page_text(page))
    assert match is not None, f"{pattern!r} matched in the page and then no more"
    return match


def status(page: Page) -> dict[str, int | str]:
    """The status numbers shown in the page: ``{"Iteration": 3, "Solved": "no", ...}``.

    Fields the page does not show are absent.
    """
    text = page_text(page)
    out: dict[str, int | str] = {}
    for name in STATUS_FIELDS:
        match = re.search(rf"\b{name}:\s*(\w+)", text)
        if match is not None:
            value = match.group(1)
            out[name] = int(value) if value.isdigit() else value
    return out


def wait_for_status(
    page: Page,
    predicate: Callable[[dict[str, int | str]], bool],
    *,
    timeout: float = 30.0,
    what: str = "status",
) -> dict[str, int | str]:
    """Poll :func:`status` until ``predicate`` holds; return the status that satisfied it."""
    deadline = time.monotonic() + timeout
    last: dict[str, int | str] = {}
    while time.monotonic() < deadline:
        last = status(page)
        if predicate(last):
            return last
        page.wait_for_timeout(50)
    raise AssertionError(f"timed out after {timeout} s waiting for {what}; last status {last}")


def iteration(page: Page) -> int:
    """The ``Iteration:`` number in the page."""
    value = status(page).get("Iteration")
    assert isinstance(value, int), f"no 'Iteration: <n>' in the page: {page_text(page)[:500]!r}"
    return value


@dataclass(frozen=True)
class Notification:
    title: str
    message: str


def notifications(page: Page) -> list[Notification]:
    """Every notification toast on the page, oldest first."""
    items = page.evaluate(
        """() => [...document.querySelectorAll('.mantine-Notification-root')].map(n => [
            (n.querySelector('.mantine-Notification-title') || {}).innerText || '',
            (n.querySelector('.mantine-Notification-description') || {}).innerText || '',
        ])"""
    )
    return [Notification(str(t), str(m)) for t, m in items]


def wait_for_notification(page: Page, pattern: str, *, timeout: float = 15.0) -> Notification:
    """Wait for a notification whose title or message matches the regex ``pattern``."""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        for note in notifications(page):
            if re.search(pattern, f"{note.title}\n{note.message}"):
                return note
        page.wait_for_timeout(50)
    raise AssertionError(
        f"no notification matching {pattern!r} within {timeout} s; shown: {notifications(page)}"
    )


def dismiss_notifications(page: Page, *, timeout: float = 30.0) -> None:
    """Close every notification (e.g. chromium's "Software WebGL rendering detected").

    Toasts that arrive while closing are closed too; fails naming those that stay.
    The wait is generous: on a loaded 2-core machine mantine's close animation
    can take seconds.
    """
    from playwright.sync_api import TimeoutError as PlaywrightTimeout

    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        page.evaluate(
            """() => document.querySelectorAll(
                '.mantine-Notification-root .mantine-Notification-closeButton'
            ).forEach(b => b.click())"""
        )
        try:
            page.wait_for_function(
                "() => !document.querySelector('.mantine-Notification-root')",
                timeout=1000,
                polling=50,
            )
            return
        except PlaywrightTimeout:
            continue
    if page.evaluate("() => !document.querySelector('.mantine-Notification-root')"):
        return
    raise AssertionError(f"notifications would not close: {notifications(page)}")


# -- opening the workbench ------------------------------------------------------------


def open_gui(page: Page, url: str, *, timeout: float = 60.0) -> None:
    """Load ``url``, wait for the status text and for the GUI panel's layout to settle."""
    page.goto(url)
    wait_for_text(page, r"Iteration:\s*\d+", timeout=timeout)
    wait_for_layout(page)


def wait_for_layout(page: Page, *, timeout: float = 10.0) -> None:
    """Wait until the GUI panel stops moving (folders animate open after load)."""
    last: Any = None
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        box = page.evaluate(
            """() => [...document.querySelectorAll('label')].map(l => {
                const r = l.getBoundingClientRect(); return [r.x, r.y, r.width];
            })"""
        )
        if box == last and box:
            return
        last = box
        page.wait_for_timeout(150)


# -- controls -------------------------------------------------------------------------


TABS = ("Plan", "Inspect", "Build", "Replay", "Execute")
"""The workbench's tabs below the Planner folder (:data:`hcsp_app.workbench.TABS`)."""


def open_tab(page: Page, name: str) -> None:
    """Click the tab ``name`` (its folders are in the page only while it is open)."""
    page.get_by_role("tab", name=name, exact=True).click()
    page.wait_for_function(
        "(n) => [...document.querySelectorAll('[role=tab]')].some("
        "t => t.textContent.trim() === n && t.getAttribute('aria-selected') === 'true')",
        arg=name, timeout=5000)


def ensure_tab(page: Page, name: str) -> None:
    """Open the tab ``name`` unless it is open."""
    if page.get_by_role("tab", name=name, exact=True).get_attribute("aria-selected") != "true":
        open_tab(page, name)


def reveal(page: Page, find: Callable[[], Locator]) -> Locator:
    """``find()``'s control, opening the tab that holds it when it is not shown (a tab
    once opened stays in the page, hidden, while another is open), as a user looks
    through the tabs."""
    def shown(found: Locator) -> bool:
        return bool(found.count()) and found.first.is_visible()

    found = find()
    if shown(found):
        return found
    for name in TABS:
        open_tab(page, name)
        found = find()
        if shown(found):
            return found
    return found


def button(page: Page, label: str) -> Locator:
    """The button whose text is exactly ``label`` (in whichever tab holds it)."""
    return reveal(page, lambda: page.get_by_role("button", name=label, exact=True))


def click_button(page: Page, label: str) -> None:
    """Click the button labelled exactly ``label``."""
    button(page, label).click()


def labelled(page: Page, label: str) -> Locator:
    """The control that the GUI label ``label`` (exact text) names (in whichever tab
    holds it)."""
    lab = reveal(page, lambda: page.locator("label").filter(
        has_text=re.compile(rf"^\s*{re.escape(label)}\s*$")))
    assert lab.count() == 1, f"{lab.count()} GUI labels read {label!r}"
    target = lab.get_attribute("for")
    assert target, f"label {label!r} names no control"
    return page.locator(f'[id="{target}"]')


def set_number(page: Page, label: str, value: float | str) -> None:
    """Type ``value`` into the number input ``label`` (replacing its text) and press Enter.

    The value reaches the server as typed; the input is not blurred, so Mantine's own
    clamping to the input's min/max (on blur) does not hide a bad value from the server.
    """
    box = labelled(page, label)
    box.fill(str(value))
    box.press("Enter")


def set_checkbox(page: Page, label: str, checked: bool) -> None:
    """Tick (or untick) the checkbox ``label`` with a click, as a user does."""
    box = labelled(page, label)
    box.scroll_into_view_if_needed()
    box.set_checked(checked)


def input_value(page: Page, label: str) -> str:
    """The text currently in the input ``label``."""
    return labelled(page, label).input_value()


def choose_option(page: Page, label: str, option: str, *, wait: bool = True) -> None:
    """Open the dropdown ``label`` and pick the option whose text is exactly ``option``.

    With ``wait``, wait until the dropdown reads ``option`` (a server that rejects the
    choice may put it back at once: pass ``wait=False`` to test that).
    """
    box = labelled(page, label)
    box.click()
    page.get_by_role("option", name=option, exact=True).click()
    if not wait:
        return
    page.wait_for_function(
        "([id, v]) => document.getElementById(id).value === v",
        arg=[box.get_attribute("id"), option],
        timeout=5000,
    )


def dropdown_options(page: Page, label: str) -> list[str]:
    """The options the dropdown ``label`` offers (opens it, reads them, closes it)."""
    box = labelled(page, label)
    box.click()
    options = page.get_by_role("option")
    options.first.wait_for(timeout=5000)
    texts = [t.strip() for t in options.all_inner_texts()]
    box.press("Escape")
    return texts


@dataclass(frozen=True)
class SliderState:
    min: float
    max: float
    value: float


def slider(page: Page, label: str) -> SliderState:
    """The slider ``label``'s range and value (from its thumb's aria attributes)."""
    thumb = labelled(page, label).locator("[role=slider]")
    return SliderState(
        float(thumb.get_attribute("aria-valuemin") or "nan"),
        float(thumb.get_attribute("aria-valuemax") or "nan"),
        float(thumb.get_attribute("aria-valuenow") or "nan"),
    )


def drag_slider(page: Page, label: str, fraction: float, *, steps: int = 8) -> float:
    """Drag the slider ``label``'s thumb with the mouse to ``fraction`` (0..1) of its track.

    Returns the value the slider shows afterwards.
    """
    root = labelled(page, label)
    root.scroll_into_view_if_needed()
    track = root.locator(".mantine-Slider-track").bounding_box()
    assert track is not None, f"slider {label!r} is not visible"
    thumb = root.locator("[role=slider]").bounding_box()
    assert thumb is not None
    y = track["y"] + track["height"] / 2
    page.mouse.move(thumb["x"] + thumb["width"] / 2, y)
    page.mouse.down()
    # past either end the thumb sticks at min or max, as when a person drags it there
    overshoot = 0.0 if 0.0 < fraction < 1.0 else (20.0 if fraction >= 1.0 else -20.0)
    x = track["x"] + track["width"] * min(max(fraction, 0.0), 1.0) + overshoot
    page.mouse.move(x, y, steps=steps)
    page.mouse.up()
    return slider(page, label).value


def set_slider(page: Page, label: str, value: float) -> float:
    """Drag the slider ``label`` near ``value``, then nudge it there with the arrow keys."""
    state = slider(page, label)
    span = state.max - state.min
    drag_slider(page, label, 0.0 if span <= 0 else (value - state.min) / span)
    thumb = labelled(page, label).locator("[role=slider]")
    for _ in range(1000):
        now = slider(page, label).value
        if now == value:
            break
        thumb.press("ArrowRight" if now < value else "ArrowLeft")
    return slider(page, label).value


# -- screenshots ----------------------------------------------------------------------


def screenshot(page: Page, name: str, *, timeout_s: float | None = None) -> np.ndarray:
    """Save a screenshot as ``screenshots/<name>.png`` and return it as an RGB array
    (``timeout_s``: how long the page may take to render it; None: the default)."""
    from PIL import Image

    SCREENSHOTS.mkdir(parents=True, exist_ok=True)
    path = SCREENSHOTS / f"{name}.png"
    page.screenshot(path=str(path), timeout=None if timeout_s is None else timeout_s * 1000)
    with Image.open(io.BytesIO(path.read_bytes())) as image:
        return np.asarray(image.convert("RGB"))


def gui_panel_box(page: Page) -> dict[str, float]:
    """The bounding box of viser's GUI panel (the one holding the buttons)."""
    box = page.evaluate(
        """() => {
            const b = document.querySelector('button.mantine-Button-root');
            let el = b;
            while (el && el.parentElement && el.parentElement !== document.body) {
                const r = el.parentElement.getBoundingClientRect();
                if (r.width > window.innerWidth * 0.6) break;
                el = el.parentElement;
            }
            const r = el.getBoundingClientRect();
            return {x: r.x, y: r.y, width: r.width, height: r.height};
        }"""
    )
    return {k: float(v) for k, v in box.items()}


def scroll_gui_to_top(page: Page) -> None:
    """Scroll viser's GUI panel back to its top (controls move it to show a slider)."""
    page.evaluate(
        """() => document.querySelectorAll('*').forEach(el => {
            const style = getComputedStyle(el);
            if (el.scrollHeight > el.clientHeight + 1 && /(auto|scroll)/.test(style.overflowY)) {
                el.scrollTop = 0;
            }
        })"""
    )


def view_mask(page: Page, shape: tuple[int, ...]) -> np.ndarray:
    """A boolean mask of the 3-D view: the whole page less the GUI panel and toasts."""
    mask = np.ones(shape[:2], dtype=bool)
    rects = [gui_panel_box(page)]
    rects += page.evaluate(
        """() => [...document.querySelectorAll('.mantine-Notification-root')].map(n => {
            const r = n.getBoundingClientRect();
            return {x: r.x, y: r.y, width: r.width, height: r.height};
        })"""
    )
    for r in rects:
        x0, y0 = max(int(r["x"]) - 4, 0), max(int(r["y"]) - 4, 0)
        x1, y1 = int(r["x"] + r["width"]) + 4, int(r["y"] + r["height"]) + 4
        mask[y0:y1, x0:x1] = False
    return mask


def changed_fraction(a: np.ndarray, b: np.ndarray, mask: np.ndarray, *, tol: int = 24) -> float:
    """Fraction of the masked pixels whose colour differs by more than ``tol`` (0..255)."""
    assert a.shape == b.shape, (a.shape, b.shape)
    diff = np.abs(a.astype(np.int16) - b.astype(np.int16)).max(axis=2) > tol
    return float(diff[mask].mean())
