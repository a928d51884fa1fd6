"""The workbench as a newcomer meets it (issue 27), in headless chromium at 1400 × 900.

* Every tab's main control is in view right after opening the tab, without scrolling,
  and the Planner folder (status, Run, Pause, Step) stays in view on every tab.
* The Failures folder of a pick-and-place run lists each action that failed, with the
  counts and reason patterns the tree's failed nodes give (counted from the tree), and
  its button selects those nodes.
"""

from __future__ import annotations

from collections import Counter
from typing import TYPE_CHECKING

import pytest

from hcsp.core.failure_summary import reason_pattern
from hcsp_app.failure_panel import row_label
from hcsp_app.workbench import TABS
from tests.app import browser as b
from tests.app.test_browser_workbench import SCENES, open_bench, wait_until

if TYPE_CHECKING:
    from playwright.sync_api import Locator, Page

pytestmark = pytest.mark.slow

WINDOW = {"width": 1400, "height": 900}
PICK = SCENES / "pick_and_place.yaml"
PICK_SEED = 6  # solves in 22 iterations after failures of two actions


def in_view(page: Page, control: Locator) -> bool:
    """Is ``control`` drawn wholly inside the window as the page stands (nothing scrolled
    to it)?"""
    box = control.bounding_box()
    return (box is not None and box["width"] > 0 and box["height"] > 0 and box["x"] >= 0
            and box["y"] >= 0 and box["x"] + box["width"] <= WINDOW["width"]
            and box["y"] + box["height"] <= WINDOW["height"])


def main_control(page: Page, tab: str) -> Locator:
    """What a newcomer opens each tab for."""
    if tab == "Plan":
        return page.get_by_role("button", name="Reset", exact=True)
    if tab == "Inspect":
        return page.locator("label").filter(has_text="Select node")
    if tab == "Build":
        return page.get_by_role("button").filter(has_text=" · ").first  # the root action
    if tab == "Replay":
        return page.get_by_role("button", name="Open recording", exact=True)
    return page.locator("label").filter(has_text="Execute while planning")


def test_each_tab_shows_its_main_control_without_scrolling(page: Page, workbench) -> None:
    page.set_viewport_size(WINDOW)  # type: ignore[arg-type]
    bench = workbench(PICK, seed=PICK_SEED)
    open_bench(page, bench.url)
    assert [t for t, _ in TABS] == list(b.TABS)
    for tab in b.TABS:
        b.open_tab(page, tab)
        control = main_control(page, tab)
        control.wait_for(state="visible", timeout=10_000)
        b.wait_for_layout(page)
        assert in_view(page, control), f"{tab}: its main control is out of view"
        for always in ("Run", "Pause", "Step"):
            assert in_view(page, page.get_by_role("button", name=always, exact=True)), \
                f"{tab}: {always} is out of view"
        assert "Iteration:" in b.page_text(page)
        b.screenshot(page, f"tab_{tab.lower()}")


def test_failure_summary_matches_the_tree_and_selects_its_nodes(page: Page,
                                                                 workbench) -> None:
    page.set_viewport_size(WINDOW)  # type: ignore[arg-type]
    bench = workbench(PICK, seed=PICK_SEED)
    open_bench(page, bench.url)
    b.click_button(page, "Run")
    b.wait_for_status(page, lambda s: s.get("Solved") == "yes", what="a solution",
                      timeout=120)
    with bench.session.lock:
        tree = bench.session.planner.tree
        failed = [n for n in tree.nodes if n.failed]
        attempts = Counter(n.action_path for n in tree.nodes if n.parent is not None)
    by_action = Counter(n.action_path for n in failed)
    assert len(by_action) >= 2, by_action

    b.open_tab(page, "Inspect")
    for path, count in by_action.items():  # one button per failing action, from the tree
        label = f"{'/'.join(path[-2:])}: {count}/{attempts[path]} failed"
        b.button(page, label).wait_for(timeout=20_000)
    text = b.page_text(page)
    for path, count in by_action.items():
        assert f"{'/'.join(path)} — {count} of {attempts[path]} failed" in text
        # its top three reason patterns, counted from the tree's failed nodes
        patterns = Counter(reason_pattern(n.reason) for n in failed if n.action_path == path)
        first = {reason_pattern(n.reason): n.id for n in reversed(failed)
                 if n.action_path == path}
        top = sorted(patterns, key=lambda p: (-patterns[p], first[p]))[:3]
        for pattern in top:
            assert f"{patterns[pattern]}× {pattern}" in text, (pattern, text)

    path, count = by_action.most_common(1)[0]
    row = next(a for a in bench.failures.summary.actions if a.action_path == path)
    b.click_button(page, row_label(row))
    ids = tuple(n.id for n in failed if n.action_path == path)
    wait_until(lambda: bench.highlighted == ids, what="the row's nodes highlighted")
    assert bench.selected == ids[0]
    b.wait_for_text(page, rf"Node {ids[0]}\b")
    b.screenshot(page, "failure_summary_selected")


# -- the builder: an edit is committed on Enter, not per key -----------------------------


def _count_plans(bench) -> list[object]:
    """Every hierarchy the builder hands to the planner from now on (its ``_plan``)."""
    plans: list[object] = []
    real = bench.builder._plan

    def counted(scene):
        plans.append(scene)
        return real(scene)

    bench.builder._plan = counted
    return plans


def _name_box(page: Page) -> Locator:
    b.ensure_tab(page, "Build")
    box = page.get_by_label("Name", exact=True)  # tied to its label (issue 27)
    box.wait_for(timeout=10_000)
    return box


def test_typing_a_name_plans_once_on_enter(page: Page, workbench) -> None:
    bench = workbench(SCENES / "gates_3.yaml", seed=0)
    open_bench(page, bench.url)
    box = _name_box(page)
    plans = _count_plans(bench)
    box.fill("")
    box.press_sequentially("traverse_2", delay=40)  # ten keys, one message each
    page.wait_for_timeout(600)
    assert plans == [] and bench.builder.draft.hierarchy.root.name == "traverse"
    box.press("Enter")
    wait_until(lambda: len(plans) == 1, what="the name planned once")
    page.wait_for_timeout(600)
    assert len(plans) == 1
    assert bench.builder.draft.hierarchy.root.name == "traverse_2"
    assert bench.session.scene.normalized["hierarchy"]["name"] == "traverse_2"


def test_typing_during_a_run_asks_only_on_enter(page: Page, workbench, tmp_path) -> None:
    from hcsp_app.bench_workbench import never_solving_scene

    bench = workbench(never_solving_scene(tmp_path), seed=0)
    open_bench(page, bench.url)
    box = _name_box(page)
    b.click_button(page, "Run")
    wait_until(lambda: bench.session.running, what="the run")
    box.fill("")
    box.press_sequentially("traverse_2", delay=40)
    page.wait_for_timeout(600)
    assert "A run is in progress" not in b.page_text(page)
    assert bench.session.running
    box.press("Enter")
    b.wait_for_text(page, "A run is in progress")
    b.click_button(page, "Undo edit")
    assert bench.session.running
