"""Execute while planning in a real browser (issue 7, item 6).

A user ticks **Execute while planning**, picks a traversal policy and a speed,
steps the planner and watches the executing robot: its text in the Execution
folder (``Robot: …``, ``Clock: …``), a magenta marker on the tree — checked
in chromium's rendered pixels at the marker's projected spot — and, after the
solution, the robot walking on to the goal in real time. Unticking hides it;
Reset starts it over.
"""

from __future__ import annotations

import re
import time
from typing import TYPE_CHECKING, Any

import numpy as np
import pytest

from hcsp_app.tree_layout import project_to_screen
from tests.app import browser as b
from tests.app.conftest import SCENES, WorkbenchFactory

pytestmark = pytest.mark.browser

if TYPE_CHECKING:
    from playwright.sync_api import Page

GATES = SCENES / "gates_3.yaml"
SEED = 7  # MCTS needs 58 iterations: the steps below never reach the solution
ROBOT_LINE = r"(Robot: [^\n]*)"


def wait_until(check: Any, *, timeout: float = 15.0, what: str = "condition") -> None:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if check():
            return
        time.sleep(0.02)
    raise AssertionError(f"timed out after {timeout} s waiting for {what}")


def robot_text(page: Page) -> dict[str, str]:
    """The Execution folder's fields as the page shows them (in the Execute tab)."""
    b.ensure_tab(page, "Execute")
    text = b.page_text(page)
    out: dict[str, str] = {}
    for name, pattern in (("Robot", r"Robot: ([^·\n]+)"), ("Phase", r"Phase: ([^·\n]+)"),
                          ("Policy", r"Policy: ([^·\n]+)"), ("Clock", r"Clock: ([\d.]+) s"),
                          ("Traversed", r"Traversed: (\d+)")):
        match = re.search(pattern, text)
        if match is not None:
            out[name] = match.group(1).strip()
    return out


def wait_robot(page: Page, check: Any, *, timeout: float = 20.0, what: str) -> dict[str, str]:
    deadline = time.monotonic() + timeout
    last: dict[str, str] = {}
    while time.monotonic() < deadline:
        last = robot_text(page)
        if check(last):
            return last
        page.wait_for_timeout(40)
    raise AssertionError(f"timed out waiting for {what}; the page shows {last}")


def marker_pixels(page: Page, bench: Any, name: str) -> tuple[float, np.ndarray]:
    """How magenta the rendered page is around the marker's projected spot.

    Returns the share of pixels in a 9 x 9 window whose colour is near
    ``ROBOT_RGB`` (shaded: red and blue well above green), and the screenshot.
    """
    (client_id,) = bench.server.get_clients()
    cam = bench.server.get_clients()[client_id].camera
    point = bench.execution.marker_position
    assert point is not None, "no marker to look at"
    spot = project_to_screen(point, position=cam.position, wxyz=cam.wxyz, fov=cam.fov,
                             width=float(b.VIEWPORT["width"]), height=float(b.VIEWPORT["height"]))
    assert spot is not None, "the marker is off the canvas"
    shot = b.screenshot(page, name)
    x, y = (round(v) for v in spot)
    window = shot[max(y - 4, 0):y + 5, max(x - 4, 0):x + 5].astype(int)
    r, g, bl = window[..., 0], window[..., 1], window[..., 2]
    magenta = (r > g + 60) & (bl > g + 60)
    return float(magenta.mean()), shot


def test_execute_while_planning_shows_the_robot_on_the_tree_and_walks_to_the_goal(
    page: Page, workbench: WorkbenchFactory
) -> None:
    bench = workbench(GATES, seed=SEED)
    view = bench.execution
    b.open_gui(page, bench.url)
    b.dismiss_notifications(page)
    assert robot_text(page)["Robot"] == "off"
    assert b.dropdown_options(page, "Traversal policy") == [
        "conservative", "greedy", "dynamic b", "fixed b"]

    # the robot at the root, drawn in the page
    b.choose_option(page, "Traversal policy", "greedy")
    # gate iterations take ~0.5 ms here and their edges 1 s: at 200x a Step of 4 iterations
    # moves the robot ~0.4 s along, so it is mostly part-way along an edge when we look
    b.set_number(page, "Execution speed", 200)
    wait_until(lambda: view.driver.speed == 200, what="the server's speed")
    b.set_checkbox(page, "Execute while planning", True)
    first = wait_robot(page, lambda t: t.get("Robot") == "at node 0", what="Robot: at node 0")
    assert first["Phase"] == "planning" and first["Policy"] == "greedy", first
    assert first["Clock"] == "0.000" and first["Traversed"] == "0", first
    assert view.driver.enabled and view.toggle.value is True
    wait_until(lambda: view.marker_position is not None, what="the tree marker")
    np.testing.assert_allclose(view.marker_position, bench.node_position(0), atol=1e-6)
    page.wait_for_timeout(500)  # let the page render the marker
    share, _ = marker_pixels(page, bench, "execution_1_root")
    assert share > 0.3, f"the marker is not drawn at its spot ({share:.2f} magenta)"

    # planning continues, the robot moves along the tree
    b.set_number(page, "Step iterations", 4)
    wait_until(lambda: bench.controls.step_iterations.value == 4, what="Step iterations")
    clocks, places, markers = [0.0], {"at node 0"}, set()
    for _ in range(6):
        n = bench.session.iteration
        b.click_button(page, "Step")
        shown = wait_robot(page, lambda t, n=n: float(t.get("Clock", 0)) > clocks[-1]
                           and b.status(page).get("Iteration") == n + 4,
                           what="the clock to advance")
        clocks.append(float(shown["Clock"]))
        places.add(shown["Robot"])
        pos = view.driver.position()
        assert pos is not None and pos.phase == "planning"
        wait_until(lambda p=pos: view.status.content == p.markdown(), what="the drawn text")
        assert view.marker_position is not None
        markers.add(tuple(np.round(view.marker_position, 6)))
    print(f"\n[execution] places shown while stepping: {sorted(places)}")
    assert len(places) >= 3, places  # at node 0, on edges, at other nodes
    assert any(p.startswith("on edge") for p in places), places
    assert len(markers) >= 3, markers
    page.wait_for_timeout(500)
    share, _ = marker_pixels(page, bench, "execution_2_planning")
    assert share > 0.3, f"the marker is not drawn where the robot is ({share:.2f} magenta)"

    # the solution: planning stops, the robot walks on to the goal in real time
    b.set_number(page, "Execution speed", 1)
    wait_until(lambda: view.driver.speed == 1, what="speed 1")
    b.click_button(page, "Run")
    b.wait_for_status(page, lambda s: s.get("Solved") == "yes", timeout=60, what="Solved: yes")
    executing = wait_robot(page, lambda t: t.get("Phase") == "executing", what="executing")
    t0 = float(executing["Clock"])
    later = wait_robot(page, lambda t: float(t.get("Clock", 0)) > t0 + 0.5,
                       what="the clock to run in real time")
    assert later["Phase"] in ("executing", "at goal"), later
    goal = bench.session.planner.tree.goal_ids[0]
    done = wait_robot(page, lambda t: t.get("Phase") == "at goal", timeout=30, what="at goal")
    assert done["Robot"] == f"at node {goal}", done
    assert int(done["Traversed"]) > int(executing["Traversed"]), (executing, done)
    wait_until(lambda: view.marker_position is not None and np.allclose(
        view.marker_position, bench.node_position(goal), atol=1e-6), what="the marker at goal")
    page.wait_for_timeout(500)
    share, _ = marker_pixels(page, bench, "execution_3_at_goal")
    assert share > 0.3, f"the marker is not drawn at the goal ({share:.2f} magenta)"

    # untick: the marker goes, the executor is detached
    spot_point = view.marker_position
    b.set_checkbox(page, "Execute while planning", False)
    wait_robot(page, lambda t: t.get("Robot") == "off", what="Robot: off")
    assert not view.driver.enabled and view.marker_position is None
    assert not view._marker.visible and not view.ghost.frame.visible
    page.wait_for_timeout(500)
    view.marker_position = spot_point  # look where it was
    share_off, _ = marker_pixels(page, bench, "execution_4_off")
    view.marker_position = None
    assert share_off < 0.1, f"the marker is still drawn ({share_off:.2f} magenta)"

    # on again, then Reset: a fresh robot at the new root
    b.set_checkbox(page, "Execute while planning", True)
    wait_robot(page, lambda t: t.get("Robot", "").startswith(("at", "on")), what="on again")
    b.click_button(page, "Reset")
    b.wait_for_status(page, lambda s: s.get("Iteration") == 0 and s.get("Nodes") == 1,
                      what="a fresh tree")
    fresh = wait_robot(page, lambda t: t.get("Robot") == "at node 0"
                       and t.get("Clock") == "0.000", what="the robot back at the root")
    assert fresh["Traversed"] == "0" and fresh["Phase"] == "planning", fresh
    assert not page.errors, page.errors  # type: ignore[attr-defined]
