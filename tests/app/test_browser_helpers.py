"""The browser helpers against a plain viser server (no planner): they find controls by
label, type, pick, drag, read and time what they claim to, so a workbench test failing
means the workbench, not the harness."""

from __future__ import annotations

import threading
import time
from collections.abc import Iterator
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import pytest
import viser

from tests.app import browser as b

pytestmark = pytest.mark.browser

if TYPE_CHECKING:
    from playwright.sync_api import Page


@dataclass
class Toy:
    """A viser server with one control of each kind the workbench uses."""

    server: viser.ViserServer
    received: dict[str, list[object]] = field(default_factory=dict)
    stop: threading.Event = field(default_factory=threading.Event)

    @property
    def url(self) -> str:
        return f"http://127.0.0.1:{self.server.get_port()}"


@pytest.fixture(scope="module")
def toy() -> Iterator[Toy]:
    server = viser.ViserServer(host="127.0.0.1", port=0, verbose=False)
    t = Toy(server)
    gui = server.gui
    step = gui.add_button("Step")
    gui.add_button("Step twice")  # a label that starts like another must not be confused
    n = gui.add_number("Step iterations", initial_value=1, min=1, step=1)
    choice = gui.add_dropdown("Strategy", options=("mcts", "normalized", "random"))
    scrub = gui.add_slider("Scrub", min=0, max=40, step=1, initial_value=0)
    text = gui.add_markdown("Iteration: 0  \nNodes: 1  \nSolved: no  \nUpdates: 0")
    box = server.scene.add_box("/box", dimensions=(0.5, 0.5, 0.5), color=(200, 30, 30))
    state = {"iteration": 0, "updates": 0, "ticking": False}

    def show() -> None:
        state["updates"] += 1
        text.content = (
            f"Iteration: {state['iteration']}  \nNodes: {state['iteration'] + 1}  \n"
            f"Solved: no  \nUpdates: {state['updates']}"
        )

    @step.on_click
    def _(_: object) -> None:
        state["iteration"] += int(n.value)
        show()

    @n.on_update
    def _(_: object) -> None:
        t.received.setdefault("Step iterations", []).append(n.value)
        if n.value < 1:
            for client in server.get_clients().values():
                client.add_notification("Bad input", f"Step iterations {n.value} < 1")

    @choice.on_update
    def _(_: object) -> None:
        t.received.setdefault("Strategy", []).append(choice.value)

    @scrub.on_update
    def _(_: object) -> None:
        t.received.setdefault("Scrub", []).append(scrub.value)
        box.position = (scrub.value / 10.0, 0.0, 0.0)

    def tick() -> None:  # 20 pushes per second while "ticking"
        while not t.stop.wait(0.05):
            if state["ticking"]:
                show()

    thread = threading.Thread(target=tick, daemon=True)
    thread.start()
    t.received["state"] = [state]
    yield t
    t.stop.set()
    thread.join()
    server.stop()


def _state(toy: Toy) -> dict[str, int]:
    return toy.received["state"][0]  # type: ignore[return-value]


def test_buttons_numbers_and_text(page: Page, toy: Toy) -> None:
    b.open_gui(page, toy.url)
    start = b.iteration(page)
    b.click_button(page, "Step")
    assert int(b.wait_for_text(page, rf"Iteration: ({start + 1})\b").group(1)) == start + 1
    b.set_number(page, "Step iterations", 5)
    b.wait_for_status(page, lambda s: True)
    deadline = time.monotonic() + 5
    while 5 not in toy.received.get("Step iterations", []) and time.monotonic() < deadline:
        page.wait_for_timeout(20)
    b.click_button(page, "Step")
    got = b.wait_for_status(page, lambda s: s.get("Iteration") == start + 6)
    assert got["Nodes"] == start + 7 and got["Solved"] == "no"
    # a bad value reaches the server as typed, and its notification is read back
    b.set_number(page, "Step iterations", -3)
    note = b.wait_for_notification(page, r"Step iterations -3 < 1")
    assert note.title == "Bad input"
    b.dismiss_notifications(page)
    assert not b.notifications(page)
    b.set_number(page, "Step iterations", 1)


def test_dropdown(page: Page, toy: Toy) -> None:
    b.open_gui(page, toy.url)
    assert b.dropdown_options(page, "Strategy") == ["mcts", "normalized", "random"]
    b.choose_option(page, "Strategy", "random")
    assert b.input_value(page, "Strategy") == "random"
    deadline = time.monotonic() + 5
    while "random" not in toy.received.get("Strategy", []) and time.monotonic() < deadline:
        page.wait_for_timeout(20)
    assert toy.received["Strategy"][-1] == "random"


def test_slider_drag_moves_the_scene(page: Page, toy: Toy) -> None:
    b.open_gui(page, toy.url)
    b.dismiss_notifications(page)
    assert b.set_slider(page, "Scrub", 0) == 0
    page.wait_for_timeout(500)
    before = b.screenshot(page, "helpers_slider_0")
    mid = b.drag_slider(page, "Scrub", 0.5)
    assert 15 <= mid <= 25, mid  # the mouse lands half way along a 0..40 track
    assert b.set_slider(page, "Scrub", 40) == 40
    deadline = time.monotonic() + 5
    while toy.received.get("Scrub", [None])[-1] != 40 and time.monotonic() < deadline:
        page.wait_for_timeout(20)
    assert toy.received["Scrub"][-1] == 40
    page.wait_for_timeout(500)
    after = b.screenshot(page, "helpers_slider_40")
    mask = b.view_mask(page, before.shape)
    assert b.changed_fraction(before, after, mask) > 0.005  # the box moved 4 m
    same = b.screenshot(page, "helpers_slider_40_again")
    assert b.changed_fraction(after, same, mask) < 0.001


def test_in_page_timing(page: Page, toy: Toy) -> None:
    b.open_gui(page, toy.url)
    b.set_number(page, "Step iterations", 1)
    page.wait_for_timeout(300)
    start = b.iteration(page)
    lat = b.click_latency(page, "Step", r"Iteration: (\d+)", str(start + 1))
    assert lat.before == str(start) and lat.after == str(start + 1)
    assert 0 < lat.ms < 2000
    with pytest.raises(AssertionError, match="not '-1'"):
        b.click_latency(page, "Step", r"Iteration: (\d+)", "-1", timeout=0.5)

    _state(toy)["ticking"] = True
    try:
        samples = b.sample_changes(page, r"Updates: (\d+)", 1.5)
    finally:
        _state(toy)["ticking"] = False
    # the server pushes 20 per second; the page should see most of them
    assert 10 <= samples.rate <= 25, samples
    assert len(set(samples.values)) == len(samples.values)
