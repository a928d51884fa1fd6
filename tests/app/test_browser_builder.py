"""The builder and the replay in a real browser (issue 8): build, save, reload, run, replay.

Each test starts an in-process workbench and drives it through headless chromium by
the GUI's labels only; the server's state is read to wait for an edit to land and to
check the outcome, never to make an edit.
"""

from __future__ import annotations

import re
import subprocess
import sys
import time
from pathlib import Path
from typing import TYPE_CHECKING, Any

import pytest

from hcsp.record import load_run
from hcsp.scene import load_scene
from tests.app import browser as b
from tests.app.conftest import REPO, SCENES, WorkbenchFactory

pytestmark = pytest.mark.browser

if TYPE_CHECKING:
    from playwright.sync_api import Page

PICK = SCENES / "pick_and_place.yaml"


def wait_until(check: Any, *, timeout: float = 15.0, what: str = "condition") -> None:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if check():
            return
        time.sleep(0.02)
    raise AssertionError(f"timed out after {timeout} s waiting for {what}")


def open_bench(page: Page, url: str) -> None:
    b.open_gui(page, url)
    try:  # chromium's "Software WebGL rendering detected" (left of the GUI panel)
        b.dismiss_notifications(page, timeout=5.0)
    except AssertionError:
        pass  # slow to animate away on a loaded machine; it covers none of the controls


# -- builder steps, each through the page only ---------------------------------------------


# viser's text inputs: the <label for=...> names the GUI element, not the <input>, which
# sits in the same row; these helpers find it from the label.
_ROW_INPUT_JS = """(text) => {
    const ls = [...document.querySelectorAll('label')].filter(l => l.textContent.trim() === text);
    if (ls.length !== 1) return null;
    let el = ls[0];
    while (el && !el.querySelector('input, textarea')) el = el.parentElement;
    return el ? el.querySelector('input, textarea') : null;
}"""


def text_box(page: Page, label: str):
    """The text input in the GUI row labelled ``label`` (in the Build tab)."""
    b.ensure_tab(page, "Build")
    box = page.locator(f"xpath=//label[normalize-space(.)='{label}']"
                       "/ancestor::div[.//input][1]//input")
    assert box.count() == 1, f"{box.count()} text inputs labelled {label!r}"
    return box


def type_text(page: Page, label: str, text: str) -> None:
    box = text_box(page, label)
    box.fill(text)
    box.press("Enter")


def control_id(page: Page, label: str) -> str | None:
    """The GUI element id the label ``label`` names (None: no single such label)."""
    b.ensure_tab(page, "Build")
    return page.evaluate(
        """(text) => { const l = [...document.querySelectorAll('label')]
            .filter(l => l.textContent.trim() === text); return l.length === 1 ?
            l[0].getAttribute('for') : null; }""", label)


def wait_new_form(page: Page, old: str | None, *, label: str = "Name") -> None:
    """Wait until the Selected action form was rebuilt (its ``label`` element is new)."""
    page.wait_for_function(
        f"""([text, old]) => {{ const l = [...document.querySelectorAll('label')]
            .filter(l => l.textContent.trim() === text);
            return l.length === 1 && l[0].getAttribute('for') !== old &&
            ({_ROW_INPUT_JS})(text) !== null; }}""",
        arg=[label, old], timeout=15_000, polling=50)


def tree_button(page: Page, name: str):
    b.ensure_tab(page, "Build")
    return page.get_by_role("button", name=re.compile(rf"^(✖ )?{re.escape(name)} · \w+$"))


def select(page: Page, name: str) -> None:
    """Click action ``name`` in the Hierarchy tree; wait for its form.

    While a run redraws the panel every frame the button may never be "stable"
    for playwright's pointer click (or a late notification toast covers it):
    then the click event is dispatched on the button itself, which is what
    its handler receives either way.
    """
    from playwright.sync_api import TimeoutError as PlaywrightTimeout

    try:
        tree_button(page, name).click(timeout=5_000)
    except PlaywrightTimeout:
        shot = Path(__file__).with_name("screenshots") / f"select_{name}_unstable.png"
        shot.parent.mkdir(exist_ok=True)
        page.screenshot(path=str(shot))  # for whoever debugs it
        tree_button(page, name).dispatch_event("click")
    page.wait_for_function(f"(name) => {{ const el = ({_ROW_INPUT_JS})('Name');"
                           " return el !== null && el.value === name; }",
                           arg=name, timeout=15_000, polling=50)


def add(page: Page, type_name: str, name: str) -> None:
    """Add a ``type_name`` under the selected action (or as the root) and name it."""
    old = control_id(page, "Name")
    b.choose_option(page, "Action type", type_name)
    empty = page.get_by_role("button", name="Add root", exact=True).count() > 0  # empty: its root
    b.click_button(page, "Add root" if empty else "Add child")
    wait_new_form(page, old)
    rename(page, name, type_name)


def rename(page: Page, name: str, type_name: str) -> None:
    type_text(page, "Name", name)
    tree_button(page, name).wait_for(timeout=15_000)
    assert tree_button(page, name).inner_text().endswith(f"· {type_name}")


def choose(page: Page, label: str, option: str, *, rebuilds: bool = False) -> None:
    if rebuilds and b.input_value(page, label) == option:
        return  # already chosen: nothing changes
    old = control_id(page, "Name")
    b.choose_option(page, label, option, wait=not rebuilds)  # a rebuilt form has a new box
    if rebuilds:
        wait_new_form(page, old)


def number(page: Page, bench: Any, label: str, value: float) -> None:
    b.set_number(page, label, value)
    key = label.split(".")
    wait_until(lambda: _param(bench, key) == value, what=f"{label} = {value} on the server")


def _param(bench: Any, key: list[str]) -> Any:
    builder = bench.builder
    node = builder.draft.hierarchy.find(builder.selected)
    value: Any = node.params
    for k in key:
        value = value.get(k) if isinstance(value, dict) else None
    return value


def with_sampler_defaults(action: dict[str, Any]) -> dict[str, Any]:
    """A normalized action mapping with its pose samplers' default args filled in too."""
    from hcsp.domains.manipulation.samplers import SAMPLERS

    out = dict(action)
    params = out.get("params", {})
    if out["type"] == "sampled_pose_set":
        defaults = {p.name: p.default for p in SAMPLERS[params["sampler"]].params
                    if not p.required}
        out["params"] = {**params, "args": {**defaults, **params["args"]}}
    if "children" in out:
        out["children"] = [with_sampler_defaults(c) for c in out["children"]]
    return out


def build_pick_and_place(page: Page, bench: Any) -> None:
    """The hierarchy of scenes/pick_and_place.yaml, click by click."""
    add(page, "sequence", "pick_and_place")
    add(page, "sampled_pose_set", "drive_to_glass")
    choose(page, "sampler", "base_near", rebuilds=True)
    choose(page, "args.target", "glass")
    select(page, "pick_and_place")
    add(page, "sequence", "grasp")
    add(page, "sampled_pose_set", "reach_glass")
    choose(page, "sampler", "side_grasp", rebuilds=True)  # args.object: glass
    select(page, "grasp")
    add(page, "hand", "close_hand")
    number(page, bench, "opening", 0.034)
    select(page, "grasp")
    add(page, "grasp", "grasp_glass")  # object: glass, the only movable one
    select(page, "pick_and_place")
    add(page, "plan_configuration", "tuck_arm")  # group: arm
    choose(page, "goal", "carry_side")
    select(page, "pick_and_place")
    add(page, "sampled_pose_set", "drive_to_table")
    choose(page, "sampler", "base_near", rebuilds=True)
    choose(page, "args.target", "table_2")
    number(page, bench, "args.distance_min", 0.45)
    number(page, bench, "args.distance_max", 0.8)
    select(page, "pick_and_place")
    add(page, "sequence", "place")
    add(page, "sampled_pose_set", "place_glass")
    choose(page, "sampler", "place_on_surface", rebuilds=True)
    choose(page, "args.surface", "table_2")
    select(page, "place")
    add(page, "hand", "open_hand")
    number(page, bench, "opening", 0.04)
    select(page, "place")
    add(page, "release", "release_glass")


def test_build_pick_and_place_from_an_empty_hierarchy_save_reload_and_solve(
    page: Page, workbench: WorkbenchFactory, tmp_path: Path
) -> None:
    bench = workbench(PICK, seed=0, project_dir=tmp_path)
    open_bench(page, bench.url)
    t0 = time.monotonic()
    b.click_button(page, "New hierarchy")
    b.wait_for_text(page, r"empty: choose an action type and press Add root")
    build_pick_and_place(page, bench)
    b.wait_for_text(page, r"Hierarchy: valid")
    built_s = time.monotonic() - t0

    written = load_scene(PICK)
    try:
        # the session already plans what was built (same normalized hierarchy)
        assert with_sampler_defaults(bench.session.scene.normalized["hierarchy"]) == \
            with_sampler_defaults(written.normalized["hierarchy"])

        type_text(page, "Scene file", "built.yaml")
        wait_until(lambda: bench.builder.path_input.value == "built.yaml", what="the path")
        b.click_button(page, "Save")
        b.wait_for_notification(page, r"Saved built\.yaml")
        saved = load_scene(tmp_path / "built.yaml")  # what `hcsp plan` reads
        assert {**saved.normalized, "hierarchy": None} == {**written.normalized,
                                                           "hierarchy": None}
        assert with_sampler_defaults(saved.normalized["hierarchy"]) == \
            with_sampler_defaults(written.normalized["hierarchy"])
        saved.world.close()

        # reload it: back from the file, into the builder and the planner
        b.click_button(page, "New hierarchy")
        b.wait_for_text(page, r"empty: choose an action type and press Add root")
        assert bench.builder.unsaved
        b.click_button(page, "Load")  # the emptied hierarchy is not saved: asked first
        b.wait_for_text(page, r"drops the edits made in the Builder")
        b.click_button(page, "Discard edits")
        b.wait_for_notification(page, r"Loaded built\.yaml")
        b.wait_for_text(page, r"Hierarchy: valid")
        tree_button(page, "release_glass").wait_for()
        assert bench.session.settings.scene_path == (tmp_path / "built.yaml").resolve()

        b.click_button(page, "Run")
        solved = b.wait_for_status(page, lambda s: s.get("Solved") == "yes", timeout=120,
                                   what="Solved: yes")
        assert solved["Iteration"] == bench.session.iteration
        # the hand-written scene, same seed: the very same tree
        planner = written.planner(seed=0)
        planner.run(budget=bench.session.iteration, until_solved=True)
        with bench.session.lock:
            assert bench.session.planner.tree.signature() == planner.tree.signature()
    finally:
        written.world.close()
    assert built_s < 120, f"building took {built_s:.0f} s"
    assert not page.errors, page.errors  # type: ignore[attr-defined]


def test_an_invalid_edit_marks_the_action_and_is_not_planned(
    page: Page, workbench: WorkbenchFactory, tmp_path: Path
) -> None:
    bench = workbench(PICK, seed=0, project_dir=tmp_path)
    open_bench(page, bench.url)
    select(page, "close_hand")
    planned = bench.session.scene
    b.set_number(page, "opening", 0.5)
    b.wait_for_text(page, r"✖ close_hand: hierarchy\.children\[1\]\.children\[1\]\.params"
                          r"\.opening: 0\.5 is outside the gripper's range \[0, 0\.04\]")
    tree_button(page, "close_hand").wait_for()
    assert tree_button(page, "close_hand").inner_text().startswith("✖ ")
    assert bench.session.scene is planned  # the session keeps the last valid hierarchy
    # an invalid hierarchy is not saved
    b.click_button(page, "Save")
    wait_until(lambda: any("not saved" in n for n in bench.notices), what="the refusal")
    b.wait_for_notification(page, r"not saved: the hierarchy has errors")
    b.set_number(page, "opening", 0.03)
    b.wait_for_text(page, r"Hierarchy: valid")
    assert not tree_button(page, "close_hand").inner_text().startswith("✖")
    wait_until(lambda: bench.session.scene is not planned, what="the fixed hierarchy planned")
    # a file with an unknown key: one line naming file and key path; nothing changes
    bad = tmp_path / "bad.yaml"
    bad.write_text(PICK.read_text().replace("  name: drive_to_glass\n",
                                            "  name: drive_to_glass\n      colour: red\n", 1))
    before = bench.builder.draft.to_data()
    type_text(page, "Scene file", "bad.yaml")
    wait_until(lambda: bench.builder.path_input.value == "bad.yaml", what="the path")
    assert bench.builder.unsaved  # the opening was edited: Load asks before dropping it
    b.click_button(page, "Load")
    b.wait_for_text(page, r"drops the edits made in the Builder")
    b.click_button(page, "Discard edits")
    note = b.wait_for_notification(page, r"bad\.yaml: hierarchy\.children\[0\]\.colour: "
                                         r"unknown key 'colour'")
    assert "\n" not in note.message
    assert bench.builder.draft.to_data() == before
    assert not page.errors, page.errors  # type: ignore[attr-defined]


def test_an_edit_during_a_run_asks_first(page: Page, workbench: WorkbenchFactory,
                                         tmp_path: Path) -> None:
    # a grasp that never holds: the run goes on (slowly: each iteration plans motions)
    endless = tmp_path / "endless.yaml"
    text = PICK.read_text().replace("max_checks: 20000", "max_checks: 300")  # short steps
    # no budget or time limit that a fast machine could reach while the test edits
    text = text.replace("\n  budget: 2000", "\n  budget: 1000000").replace(
        "\n  time_limit: 60", "\n  time_limit: 3600")
    assert "budget: 1000000" in text and "time_limit: 3600" in text
    endless.write_text(text.replace("params: {object: glass}",
                                    "params: {object: glass, max_distance: 0.0}", 1))
    bench = workbench(endless, seed=0, project_dir=tmp_path)
    open_bench(page, bench.url)
    b.click_button(page, "Run")
    b.wait_for_status(page, lambda s: int(s.get("Iteration", 0)) > 2, what="a run")
    select(page, "tuck_arm")
    rename(page, "tuck", "plan_configuration")
    b.wait_for_text(page, r"A run is in progress")
    assert bench.session.running
    old_form = control_id(page, "Name")
    b.click_button(page, "Undo edit")
    tree_button(page, "tuck_arm").wait_for()
    assert bench.session.running and "tuck_arm" in bench.session.scene.data["hierarchy"][
        "children"][2].values()
    # the undo rebuilds the form: type into the new Name box, once the question is gone
    # (an edit typed into the old box, while a run redraws the panel, can be lost)
    wait_new_form(page, old_form)
    page.wait_for_function(f"() => {{ const el = ({_ROW_INPUT_JS})('Name');"
                           " return el !== null && el.value === 'tuck_arm' &&"
                           " !document.body.innerText.includes('A run is in progress'); }",
                           timeout=30_000, polling=50)
    type_text(page, "Name", "tuck")
    b.wait_for_text(page, r"A run is in progress")
    b.click_button(page, "Apply and reset")
    b.wait_for_status(page, lambda s: s.get("Iteration") == 0 and s.get("Nodes") == 1,
                      what="a fresh tree")
    assert not bench.session.running
    assert bench.session.scene.normalized["hierarchy"]["children"][2]["name"] == "tuck"
    assert not page.errors, page.errors  # type: ignore[attr-defined]


@pytest.fixture(scope="module")
def recording(tmp_path_factory: pytest.TempPathFactory) -> Path:
    path = tmp_path_factory.mktemp("rrd") / "gates.rrd"
    proc = subprocess.run(
        [sys.executable, "-m", "hcsp", "plan", str(SCENES / "gates_3.yaml"), "--seed", "7",
         "--record", str(path)], capture_output=True, text=True, cwd=REPO, timeout=300)
    assert proc.returncode == 0, proc.stderr
    return path


def test_replay_an_uploaded_recording_and_move_its_timeline(
    page: Page, workbench: WorkbenchFactory, recording: Path, tmp_path: Path
) -> None:
    run = load_run(recording)
    bench = workbench(SCENES / "gates_3.yaml", seed=0, project_dir=tmp_path)
    open_bench(page, bench.url)
    with page.expect_file_chooser() as chooser:
        b.click_button(page, "Open recording")
    chooser.value.set_files(str(recording))
    b.wait_for_text(page, rf"Replay: iteration {run.committed} of {run.committed}")
    assert b.slider(page, "Replay iteration").max == run.committed
    b.wait_for_status(page, lambda s: s.get("Nodes") == len(run.tree_at()), what="all nodes")

    value = int(b.drag_slider(page, "Replay iteration", 0.3))
    assert 0 < value < run.committed
    b.wait_for_text(page, rf"Replay: iteration {value} of {run.committed}\b")
    nodes = len(run.tree_at(value))
    b.wait_for_status(page, lambda s: s.get("Nodes") == nodes and s.get("Iteration") == value,
                      what=f"the tree at iteration {value}")
    with bench.session.lock:
        assert bench.session.planner.tree.signature() == run.tree_at(value).signature()
    # the scene at a selected node: the inspector and the world follow it
    b.set_number(page, "Select node", nodes - 1)
    b.wait_for_text(page, rf"Node {nodes - 1}\b")
    # nothing plans during a replay, even when asked to
    b.click_button(page, "Step")
    page.wait_for_timeout(500)
    assert bench.session.iteration == value
    b.set_slider(page, "Replay iteration", 1)
    b.wait_for_text(page, rf"Replay: iteration 1 of {run.committed}\b")

    b.click_button(page, "Close replay")
    b.wait_for_status(page, lambda s: s.get("Iteration") == 0 and s.get("Nodes") == 1,
                      what="back to planning")
    assert not bench.session.replaying
    assert not page.errors, page.errors  # type: ignore[attr-defined]
