"""The workbench in a real browser with the real planner (issue #4, item 9 and acceptance).

Each test starts an in-process :class:`hcsp_app.workbench.Workbench` on a free port and
drives it through headless chromium the way a user does: by the GUI's labels. The
numbers the acceptance asks for (Step latency, updates per second with a 10,000-node
tree) are measured inside the page and written to ``screenshots/measurements.json``
beside the screenshots (and printed: ``pytest -s``).
"""

from __future__ import annotations

import json
import os
import re
import shutil
import statistics
import time
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
import pytest

from hcsp_app.bench_workbench import never_solving_scene
from hcsp_app.page_probe import settle
from tests.app import browser as b
from tests.app.conftest import SCENES, WorkbenchFactory

pytestmark = pytest.mark.browser

if TYPE_CHECKING:
    from playwright.sync_api import Page

REPO = Path(__file__).resolve().parents[2]
FIGURE = REPO / "docs" / "figures" / "workbench.png"
# Gate scene and seed for Step tests: MCTS needs 58 iterations to solve gates_3 with
# seed 7, so a test's few dozen steps never hit "solved" (which would stop Step).
GATES = SCENES / "gates_3.yaml"
GATES_SEED = 7


def record(name: str, value: Any) -> None:
    """Keep a measurement (``screenshots/measurements.json``) and print it."""
    b.SCREENSHOTS.mkdir(parents=True, exist_ok=True)
    path = b.SCREENSHOTS / "measurements.json"
    data = json.loads(path.read_text()) if path.exists() else {}
    data[name] = value
    path.write_text(json.dumps(data, indent=2, sort_keys=True) + "\n")
    print(f"\n[measured] {name}: {value}")


def open_bench(page: Page, url: str) -> None:
    b.open_gui(page, url)
    b.dismiss_notifications(page)  # chromium's "Software WebGL rendering detected"


def wait_until(check: Any, *, timeout: float = 10.0, what: str = "condition") -> None:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if check():
            return
        time.sleep(0.02)
    raise AssertionError(f"timed out after {timeout} s waiting for {what}")


def aim_camera(bench: Any, client_id: int, *, with_tree: bool = False, fill: float = 0.65) -> None:
    """Point the tab's camera at the 3-D world (bodies and robot), clear of the GUI panel.

    With ``with_tree``, frame the drawn trajectory tree beside the world too. Screenshots
    compared to see the robot move then do not depend on the workbench's default framing.
    """
    lo, hi = (np.asarray(v, dtype=float) for v in bench.render.scene_view.bounds())
    if with_tree:
        nodes = np.array([bench.node_position(i) for i in range(bench.tree_view.size)])
        lo, hi = np.minimum(lo, nodes.min(axis=0)), np.maximum(hi, nodes.max(axis=0))
    centre = (lo + hi) / 2
    radius = float(np.linalg.norm(hi - lo)) / 2
    camera = bench.server.get_clients()[client_id].camera
    tan = float(np.tan(camera.fov / 2))
    direction = np.array([1.0, -1.3, 1.2]) / np.linalg.norm([1.0, -1.3, 1.2])
    # the box's bounding sphere spans ``fill`` of the canvas height; shift it left of the
    # GUI panel
    distance = radius / (fill * tan)
    right = np.cross(-direction, [0.0, 0.0, 1.0])
    right /= np.linalg.norm(right)
    look_at = centre + right * 0.35 * distance * tan * 1.6
    camera.position = look_at + distance * direction  # position first: it moves look_at
    camera.look_at = look_at


def set_step_iterations(page: Page, bench: Any, n: int) -> None:
    b.set_number(page, "Step iterations", n)
    wait_until(lambda: bench.controls.step_iterations.value == n, what=f"Step iterations = {n}")


# -- acceptance 1: the newcomer path ---------------------------------------------------


def test_newcomer_runs_the_default_scene_to_a_solution_and_scrubs_it(
    page: Page, workbench: WorkbenchFactory
) -> None:
    bench = workbench(SCENES / "pick_and_place.yaml", seed=0)
    open_bench(page, bench.url)
    first = b.status(page)
    assert first["Iteration"] == 0 and first["Solved"] == "no", first
    assert b.slider(page, "Scrub").max <= 1  # nothing to scrub yet

    t0 = time.monotonic()
    b.click_button(page, "Run")
    solved = b.wait_for_status(
        page, lambda s: s.get("Solved") == "yes", timeout=120, what="Solved: yes"
    )
    record(
        "pick_and_place seed 0: Run -> 'Solved: yes' in the page (s)",
        round(time.monotonic() - t0, 2),
    )
    assert bench.session.solved and solved["Iteration"] == bench.session.iteration
    solution = bench.session.planner.tree.solution()
    assert len(solution) >= 2

    # the Scrub slider now spans the solution's frames
    info = b.wait_for_text(page, r"Solution: (\d+) nodes, (\d+) frames", timeout=15)
    nodes, frames = int(info.group(1)), int(info.group(2))
    assert nodes == len(solution) and frames >= nodes
    wait_until(lambda: b.slider(page, "Scrub").max == frames - 1, what="the Scrub range")
    settle(page, r"(Updates: \d+)")

    (client_id,) = bench.server.get_clients()
    aim_camera(bench, client_id)
    # start: nudge off 0 and back so the page asks for frame 0 itself
    assert b.set_slider(page, "Scrub", 1) == 1
    assert b.set_slider(page, "Scrub", 0) == 0
    b.wait_for_text(page, rf"Frame 1 of {frames}\b")
    page.wait_for_timeout(600)
    start = b.screenshot(page, "newcomer_1_scrub_start")
    start_again = b.screenshot(page, "newcomer_1_scrub_start_again")
    mask = b.view_mask(page, start.shape)
    noise = b.changed_fraction(start, start_again, mask)

    mid_value = b.drag_slider(page, "Scrub", 0.5)
    assert 0.3 * frames < mid_value < 0.7 * frames, mid_value
    b.wait_for_text(page, rf"Frame {int(mid_value) + 1} of {frames}\b")
    wait_until(lambda: bench.scrubber.slider.value == mid_value, what="the server's Scrub")
    page.wait_for_timeout(600)
    mid = b.screenshot(page, "newcomer_2_scrub_middle")
    if os.environ.get("HCSP_WRITE_FIGURE") == "1":  # the README's screenshot
        aim_camera(bench, client_id, with_tree=True, fill=1.0)
        b.scroll_gui_to_top(page)
        page.wait_for_timeout(800)
        FIGURE.parent.mkdir(parents=True, exist_ok=True)
        page.screenshot(path=str(FIGURE))
        aim_camera(bench, client_id)
        page.wait_for_timeout(800)
        assert b.changed_fraction(mid, b.screenshot(page, "newcomer_2_again"), mask) < 1e-4

    end_value = b.drag_slider(page, "Scrub", 1.0)
    assert end_value == frames - 1
    end_text = b.wait_for_text(page, rf"Frame {frames} of {frames} .* node (\d+)")
    assert int(end_text.group(1)) == solution[-1]
    page.wait_for_timeout(600)
    end = b.screenshot(page, "newcomer_3_scrub_end")

    moved_mid = b.changed_fraction(start, mid, mask)
    moved_end = b.changed_fraction(mid, end, mask)
    record(
        "scrub: changed fraction of the 3-D view (start->mid, mid->end, still)",
        [round(moved_mid, 5), round(moved_end, 5), round(noise, 6)],
    )
    assert noise < 1e-4, "the 3-D view changes while nothing moves"
    # the robot (about 1% of the view) drives across the room: a change far above noise
    assert moved_mid > 2e-3 and moved_end > 2e-3, (moved_mid, moved_end)
    assert not page.errors, page.errors  # type: ignore[attr-defined]


# -- acceptance 3: Step latency ------------------------------------------------------


def test_step_advances_by_step_iterations_within_200_ms(
    page: Page, workbench: WorkbenchFactory
) -> None:
    bench = workbench(GATES, seed=GATES_SEED)
    open_bench(page, bench.url)
    set_step_iterations(page, bench, 1)
    settle(page, r"(Updates: \d+)")
    n0 = b.iteration(page)
    assert n0 == 0

    latencies = []
    for k in range(1, 11):
        lat = b.click_latency(page, "Step", r"Iteration: (\d+)", str(n0 + k))
        assert lat.before == str(n0 + k - 1), lat
        latencies.append(lat.ms)
        settle(page, r"(Updates: \d+)", quiet_ms=150)
    assert settle(page, r"Iteration: (\d+)") == str(n0 + 10)
    assert bench.session.iteration == n0 + 10 and not bench.session.solved

    set_step_iterations(page, bench, 5)
    lat = b.click_latency(page, "Step", r"Iteration: (\d+)", str(n0 + 15))
    latencies.append(lat.ms)
    assert settle(page, r"Iteration: (\d+)", quiet_ms=600) == str(n0 + 15)
    assert bench.session.iteration == n0 + 15

    median, worst = statistics.median(latencies), max(latencies)
    record(
        "gates_3 Step click -> new 'Iteration:' in the page (ms): median, max, all",
        [round(median, 1), round(worst, 1), [round(x, 1) for x in latencies]],
    )
    assert median <= 200, latencies


# -- acceptance 2: updates per second with a 10,000-node tree --------------------------


def test_page_keeps_receiving_10_updates_per_second_with_10000_nodes(
    page: Page, workbench: WorkbenchFactory, tmp_path: Path
) -> None:
    bench = workbench(never_solving_scene(tmp_path), seed=0)  # gates_8, openings closed
    open_bench(page, bench.url)
    b.click_button(page, "Run")
    try:
        before = b.wait_for_status(
            page, lambda s: int(s.get("Nodes", 0)) >= 10_000, timeout=120, what="Nodes >= 10000"
        )
        samples = b.sample_changes(page, r"Updates: (\d+)", 3.0)
        after = b.status(page)
        server_nodes = len(bench.session.planner.tree)
        gaps = np.diff(samples.times_ms) if len(samples.times_ms) > 1 else np.array([np.inf])
        record(
            "updates per second in the page while planning: rate, 'Nodes:' shown at start "
            "and end, nodes in the server's tree at the end, worst gap (ms), sampling time (s)",
            [
                round(samples.rate, 1),
                int(before["Nodes"]),
                int(after["Nodes"]),
                server_nodes,
                round(float(gaps.max()), 1),
                round(samples.elapsed_s, 2),
            ],
        )
        assert int(after["Iteration"]) > int(before["Iteration"]), "planning stopped meanwhile"
        assert samples.rate >= 10, samples
        b.screenshot(page, "updates_10000_nodes")
        assert len(set(samples.values)) == len(samples.values)  # distinct, growing counter
        # and the page still takes a click: Pause, timed from the request to "State: paused"
        t0 = time.monotonic()
        lat = b.click_latency(page, "Pause", r"State: (\w+)", "paused", timeout=20.0)
        record(
            "Pause click -> 'State: paused' after that sampling: in-page ms, wall s, nodes",
            [round(lat.ms, 1), round(time.monotonic() - t0, 2), len(bench.session.planner.tree)],
        )
        assert not bench.session.running
    finally:
        bench.session.pause()
    assert not bench.session.solved


# -- switching Strategy and Scene --------------------------------------------------------


def test_switching_strategy_and_scene_resets_and_plans(
    page: Page, workbench: WorkbenchFactory
) -> None:
    bench = workbench(SCENES / "gates_8.yaml", seed=0)
    open_bench(page, bench.url)
    assert b.dropdown_options(page, "Scene") == sorted(p.name for p in SCENES.glob("*.yaml"))
    assert b.dropdown_options(page, "Strategy") == ["mcts", "normalized", "random", "backtracking"]
    set_step_iterations(page, bench, 5)
    b.click_button(page, "Step")
    b.wait_for_status(page, lambda s: s.get("Iteration") == 5, what="Iteration 5")

    b.choose_option(page, "Strategy", "normalized")
    b.wait_for_status(
        page, lambda s: s.get("Iteration") == 0 and s.get("Nodes") == 1, what="a fresh tree"
    )
    assert bench.session.settings.strategy == "normalized"
    assert bench.session.planner.policy.name.startswith("normalized")
    b.click_button(page, "Step")
    b.wait_for_status(page, lambda s: s.get("Iteration") == 5, what="Iteration 5 (normalized)")
    assert settle(page, r"Iteration: (\d+)") == "5"
    settle(page, r"(Updates: \d+)")
    page.wait_for_timeout(500)
    eight = b.screenshot(page, "switch_1_gates_8")

    b.choose_option(page, "Scene", "gates_3.yaml")
    b.wait_for_status(
        page,
        lambda s: s.get("Iteration") == 0 and s.get("Nodes") == 1,
        what="the new scene's fresh tree",
    )
    assert bench.session.settings.scene_path.name == "gates_3.yaml"
    assert bench.session.settings.strategy == "normalized"  # the strategy chosen stays
    b.click_button(page, "Step")
    b.wait_for_status(page, lambda s: s.get("Iteration") == 5, what="Iteration 5 on gates_3")
    settle(page, r"(Updates: \d+)")
    page.wait_for_timeout(500)
    three = b.screenshot(page, "switch_2_gates_3")
    # 8 walls became 3: the 3-D view is redrawn
    changed = b.changed_fraction(eight, three, b.view_mask(page, eight.shape))
    record("scene switch gates_8 -> gates_3: changed fraction of the 3-D view", round(changed, 4))
    assert changed > 0.01
    assert not page.errors, page.errors  # type: ignore[attr-defined]


# -- clicking a tree node ----------------------------------------------------------------


def clickable_node(bench: Any, client_id: int, page: Page, avoid: int) -> tuple[int, float, float]:
    """A drawn node on the canvas, clear of the GUI panel and of other nodes (12 px)."""
    w, h = b.VIEWPORT["width"], b.VIEWPORT["height"]
    panel = b.gui_panel_box(page)
    n = len(bench.session.planner.tree)
    spots = {i: bench.node_screen_position(client_id, i, w, h) for i in range(n)}
    for i in range(n - 1, 0, -1):
        spot = spots[i]
        if i == avoid or spot is None:
            continue
        x, y = spot
        if not (10 < x < w - 10 and 10 < y < h - 10):
            continue
        if panel["x"] - 10 < x < panel["x"] + panel["width"] + 10:
            continue
        others = [s for j, s in spots.items() if j != i and s is not None]
        if all(np.hypot(x - ox, y - oy) > 12 for ox, oy in others):
            return i, x, y
    raise AssertionError(f"no tree node clear to click among {n}: {spots}")


def test_clicking_a_tree_node_shows_it_in_the_inspector(
    page: Page, workbench: WorkbenchFactory
) -> None:
    bench = workbench(GATES, seed=GATES_SEED)
    open_bench(page, bench.url)
    set_step_iterations(page, bench, 12)
    b.click_button(page, "Step")
    b.wait_for_status(page, lambda s: s.get("Iteration") == 12, what="Iteration 12")
    settle(page, r"(Updates: \d+)")
    b.open_tab(page, "Inspect")
    shown = int(b.wait_for_text(page, r"Node (\d+)").group(1))
    assert shown == len(bench.session.planner.tree) - 1  # the newest node, before a click

    clients = bench.server.get_clients()
    assert len(clients) == 1, clients
    client_id = next(iter(clients))
    wait_until(
        lambda: bench.node_screen_position(client_id, 0, 1280, 800) is not None,
        what="the client's camera",
    )
    node, x, y = clickable_node(bench, client_id, page, avoid=shown)
    page.mouse.click(x, y)
    b.wait_for_text(page, rf"Node {node}\b", timeout=10)
    assert bench.selected == node
    assert re.search(rf"### Node {node}\b", bench.inspector_text())
    b.screenshot(page, "tree_click_inspector")


# -- bad input ---------------------------------------------------------------------------


@pytest.mark.parametrize("budget", [-5, 0])
def test_bad_budget_notifies_and_the_server_keeps_running(
    page: Page, workbench: WorkbenchFactory, budget: int
) -> None:
    bench = workbench(GATES, seed=GATES_SEED)
    open_bench(page, bench.url)
    good = bench.session.settings.budget
    b.click_button(page, "Step")
    b.wait_for_status(page, lambda s: s.get("Iteration") == 1, what="Iteration 1")

    b.set_number(page, "Budget", budget)
    note = b.wait_for_notification(page, r"(?i)budget")
    assert str(budget) in note.message, note
    page.wait_for_timeout(400)  # the toast slides in
    b.screenshot(page, f"bad_budget_{budget}")
    assert bench.session.settings.budget == good
    wait_until(
        lambda: b.input_value(page, "Budget").replace(",", "") == str(good),
        what="the Budget input back to the session's budget",
    )
    b.click_button(page, "Step")  # the tree was kept, the planner still steps
    b.wait_for_status(page, lambda s: s.get("Iteration") == 2, what="Iteration 2")
    assert bench.session.iteration == 2


def test_a_broken_scene_file_notifies_and_the_previous_scene_keeps_working(
    page: Page, workbench: WorkbenchFactory, tmp_path: Path
) -> None:
    good = tmp_path / "gates_good.yaml"
    shutil.copyfile(GATES, good)
    broken = tmp_path / "gates_broken.yaml"
    text = GATES.read_text()
    assert "type: gate_move" in text
    broken.write_text(text.replace("type: gate_move", "type: gate_jump"))
    bench = workbench(good, seed=GATES_SEED, scenes_dir=tmp_path)
    open_bench(page, bench.url)
    assert b.dropdown_options(page, "Scene") == ["gates_broken.yaml", "gates_good.yaml"]
    set_step_iterations(page, bench, 3)
    b.click_button(page, "Step")
    b.wait_for_status(page, lambda s: s.get("Iteration") == 3, what="Iteration 3")

    b.choose_option(page, "Scene", "gates_broken.yaml", wait=False)
    note = b.wait_for_notification(page, r"gates_broken\.yaml")
    assert "hierarchy.child.type" in note.message and "gate_jump" in note.message, note
    page.wait_for_timeout(400)  # the toast slides in
    b.screenshot(page, "bad_scene_notification")
    wait_until(
        lambda: b.input_value(page, "Scene") == "gates_good.yaml",
        what="the Scene dropdown back on the scene that works",
    )
    assert bench.session.settings.scene_path == good
    assert b.status(page)["Iteration"] == 3  # the tree was kept
    b.click_button(page, "Step")
    b.wait_for_status(page, lambda s: s.get("Iteration") == 6, what="Iteration 6")
    assert bench.session.iteration == 6


# -- several tabs ------------------------------------------------------------------------


def test_two_tabs_see_one_run_and_a_tab_closing_mid_run_harms_nothing(
    page: Page, workbench: WorkbenchFactory
) -> None:
    # a run long enough that the tab closes mid-run however slow the close: table clearing
    # with seed 1 solves at iteration 767, ~10 s after iteration 3 on 2 cores (every
    # pick-and-place seed solves within about 1 s, too soon for a close under load)
    bench = workbench(SCENES / "table_clearing.yaml", seed=1)
    other = page.context.new_page()
    try:
        open_bench(page, bench.url)
        open_bench(other, bench.url)
        b.click_button(other, "Step")
        for tab in (page, other):
            b.wait_for_status(tab, lambda s: s.get("Iteration") == 1, what="Iteration 1")
        b.click_button(other, "Run")
        wait_until(lambda: bench.session.iteration >= 3, what="the run under way")
        other.close()  # mid-run
        assert not bench.session.solved, "solved before the tab could close mid-run"
        solved = b.wait_for_status(
            page, lambda s: s.get("Solved") == "yes", timeout=120, what="Solved: yes"
        )
        assert solved["Iteration"] == bench.session.iteration and bench.session.solved
        assert bench.render.alive and len(bench.server.get_clients()) == 1
    finally:
        if not other.is_closed():
            other.close()
