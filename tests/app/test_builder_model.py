"""The builder's pure parts: the draft model, its edits, generated fields, validation, files.

No viser and no browser: the draft is edited through its API the way the panel
does, validated by the scene loader in the scene's own world, saved and planned.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import pytest
import yaml
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from hcsp.scene import load_scene, read_scene_data
from hcsp_app.builder.fields import UNSET, FieldContext, apply_field, fields_for, starter_params
from hcsp_app.builder.files import FilePolicy, PathError, rebase_file_refs, save_scene_data
from hcsp_app.builder.model import ActionNode, EditError, Hierarchy, SceneDraft
from hcsp_app.builder.validate import Validator

REPO = Path(__file__).resolve().parents[2]
SCENES = REPO / "scenes"
PICK = SCENES / "pick_and_place.yaml"


@pytest.fixture(scope="module")
def pick_scene():
    scene = load_scene(PICK)
    yield scene
    scene.world.close()


@pytest.mark.parametrize("path", sorted(SCENES.glob("*.yaml")), ids=lambda p: p.name)
def test_every_scene_round_trips_through_a_draft_and_a_saved_file(path: Path,
                                                                  tmp_path: Path) -> None:
    data = read_scene_data(path)
    draft = SceneDraft.from_data(data)
    assert draft.to_data() == data
    out = tmp_path / path.name
    text = save_scene_data(draft.to_data(), out)
    assert read_scene_data(out) == data
    assert "!!" not in text and "!<" not in text  # no Python or custom YAML tags
    assert yaml.safe_load(text) == data
    # a second round trip changes nothing, byte for byte
    again = tmp_path / "again.yaml"
    save_scene_data(SceneDraft.from_data(read_scene_data(out)).to_data(), again)
    assert again.read_text() == out.read_text()


# -- building pick and place through the edit API ---------------------------------------

def build_like(h: Hierarchy, parent: int | None, data: dict[str, Any]) -> None:
    """Recreate the action mapping ``data`` under ``parent`` with add/rename/set_param only."""
    node = h.add(parent, data["type"])
    if "name" in data:
        h.rename(node.uid, data["name"])
    for key in list(node.params):  # the starter values the panel would show
        h.clear_param(node.uid, key)
    for key, value in data.get("params", {}).items():
        h.set_param(node.uid, key, value)
    for kid in data.get("children", []):
        build_like(h, node.uid, kid)
    if "child" in data:
        build_like(h, node.uid, data["child"])


def test_pick_and_place_rebuilt_from_an_empty_hierarchy_plans_the_same_tree(
        pick_scene, tmp_path: Path) -> None:
    written = read_scene_data(PICK)
    draft = SceneDraft.from_data(written).empty_copy()
    validator = Validator(str(PICK), pick_scene)
    empty = validator.check(draft)
    assert not empty.ok and "empty" in empty.message
    build_like(draft.hierarchy, None, written["hierarchy"])
    assert draft.to_data() == written
    verdict = validator.check(draft)
    assert verdict.ok, verdict.message
    saved = tmp_path / "rebuilt.yaml"
    save_scene_data(draft.to_data(), saved)

    rebuilt = load_scene(saved)  # what `hcsp plan` reads: a fresh world
    try:
        trees = []
        for scene in (pick_scene, rebuilt, verdict.scene):
            planner = scene.planner(seed=0)
            planner.run(budget=200, until_solved=True)
            assert planner.tree.solved
            trees.append(planner.tree.signature())
        assert trees[0] == trees[1] == trees[2]
    finally:
        rebuilt.world.close()


# -- validation marks the offending action ------------------------------------------------

def _by_name(draft: SceneDraft, name: str) -> ActionNode:
    return next(r.node for r in draft.hierarchy.rows() if r.display_name == name)


def test_invalid_edits_name_the_action_and_the_problem(pick_scene) -> None:
    validator = Validator(str(PICK), pick_scene)
    draft = SceneDraft.from_data(read_scene_data(PICK))
    h = draft.hierarchy
    hand = _by_name(draft, "close_hand")
    h.set_param(hand.uid, "opening", 0.5)
    bad = validator.check(draft)
    assert not bad.ok and bad.node_uid == hand.uid
    assert bad.message == ("hierarchy.children[1].children[1].params.opening: 0.5 is outside "
                           "the gripper's range [0, 0.04] (panda_finger_joint1 of "
                           "'mobile_panda'; open 0.04, closed 0)")
    h.set_param(hand.uid, "opening", 0.034)
    assert validator.check(draft).ok

    grasp = _by_name(draft, "grasp_glass")
    h.set_param(grasp.uid, "object", "table_1")
    bad = validator.check(draft)
    assert bad.node_uid == grasp.uid and "unknown movable object 'table_1'" in bad.message
    h.set_param(grasp.uid, "object", "glass")

    place = _by_name(draft, "place")
    for kid in list(place.children()):
        h.remove(kid.uid)
    bad = validator.check(draft)
    assert bad.node_uid == place.uid
    assert bad.message == ("hierarchy.children[4].children: needs at least 1 sub-action: "
                           "select it, choose an action type and press Add child")

    h.rename(place.uid, "tuck_arm")
    assert "duplicate action name 'tuck_arm'" in validator.check(draft).message


def test_edits_add_move_wrap_delete() -> None:
    h = Hierarchy()
    root = h.add(None, "sequence")
    with pytest.raises(EditError, match="already has a root"):
        h.add(None, "sequence")
    a, b = h.add(root.uid, "gate_move"), h.add(root.uid, "gate_move")
    with pytest.raises(EditError, match="takes no sub-actions"):
        h.add(a.uid, "gate_move")
    h.move(b.uid, -1)
    assert root.sub["children"] == [b, a]
    h.move(b.uid, -1)  # at the start already: stays
    assert root.sub["children"] == [b, a]
    box = h.wrap(a.uid, "checkpoint")
    assert root.sub["children"] == [b, box] and box.sub["child"] == [a]
    with pytest.raises(EditError, match="already has its child"):
        h.add(box.uid, "gate_move")
    with pytest.raises(EditError, match="takes no sub-actions"):
        h.wrap(b.uid, "gate_move")
    assert [r.path for r in h.rows()] == [
        "hierarchy", "hierarchy.children[0]", "hierarchy.children[1]",
        "hierarchy.children[1].child"]
    assert h.node_at("hierarchy.children[1].child.params.x") is a
    assert h.node_at("hierarchy.children[1]") is box
    h.remove(box.uid)
    assert root.children() == [b]
    wrapped = h.wrap(root.uid, "repetition")
    assert h.root is wrapped


# random edit sequences: the draft always writes data it reads back equal
EDITS = st.lists(
    st.tuples(st.sampled_from(["add", "remove", "up", "down", "wrap", "rename"]),
              st.integers(0, 50), st.sampled_from(["sequence", "parallel", "checkpoint",
                                                   "gate_move", "repetition"])),
    max_size=30,
)


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(EDITS)
def test_any_edit_sequence_keeps_the_draft_plain_and_consistent(edits) -> None:
    data = read_scene_data(SCENES / "gates_3.yaml")
    draft = SceneDraft.from_data(data)
    h = draft.hierarchy
    for op, pick, tname in edits:
        rows = h.rows()
        target = rows[pick % len(rows)].node.uid if rows else None
        try:
            if op == "add":
                h.add(target, tname)
            elif op == "remove" and target is not None:
                h.remove(target)
            elif op in ("up", "down") and target is not None:
                h.move(target, -1 if op == "up" else 1)
            elif op == "wrap" and target is not None:
                h.wrap(target, tname)
            elif op == "rename" and target is not None:
                h.rename(target, f"n{pick}")
        except EditError:
            pass
        out = draft.to_data()
        assert SceneDraft.from_data(out).to_data() == out
        assert yaml.safe_load(yaml.safe_dump(out)) == out
        uids = [r.node.uid for r in h.rows()]
        assert len(uids) == len(set(uids))
        for r in h.rows():
            assert h.node_at(r.path) is r.node


# -- generated fields ------------------------------------------------------------------

def test_fields_come_from_the_schemas_and_the_world(pick_scene) -> None:
    ctx = FieldContext.of(pick_scene)
    draft = SceneDraft.from_data(read_scene_data(PICK))
    drive = _by_name(draft, "drive_to_glass")
    fields = {f.label: f for f in fields_for(drive, ctx)}
    assert fields["sampler"].widget == "choice" and "side_grasp" in fields["sampler"].options
    assert fields["args.target"].options == ("table_1", "table_2", "glass")
    assert fields["args.distance_min"].widget == "float" and fields["args.distance_min"].given
    assert not fields["args.heading_noise"].given and fields["args.heading_noise"].value == 0.4
    assert fields["planner"].options[0] == UNSET and "rrtconnect" in fields["planner"].options
    assert fields["time_limit"].widget == "number_text"
    # choosing another sampler restarts args with its required ones, keeping shared keys
    params = apply_field(drive, fields["sampler"], "side_grasp", ctx)
    assert params["sampler"] == "side_grasp" and params["args"] == {"object": "glass"}
    grasp = {f.label: f for f in fields_for(_by_name(draft, "grasp_glass"), ctx)}
    assert grasp["object"].options == ("glass",)
    tuck = {f.label: f for f in fields_for(_by_name(draft, "tuck_arm"), ctx)}
    assert tuck["configs"].widget == "yaml"
    assert apply_field(_by_name(draft, "tuck_arm"), tuck["configs"], "[[0, 1, 2]]", ctx)[
        "configs"] == [[0, 1, 2]]
    with pytest.raises(EditError, match="not valid YAML"):
        apply_field(_by_name(draft, "tuck_arm"), tuck["configs"], "[[0, 1", ctx)
    start = starter_params("sampled_pose_set", ctx)  # the first sampler, its required args
    first = next(iter(ctx.samplers))
    assert start == {"sampler": first, "args": {
        s.name: ctx.choices(s.ref)[0] if s.ref else "" for s in ctx.samplers[first]
        if s.required}}
    assert all(v in pick_scene.world.bodies for v in start["args"].values())
    assert starter_params("hand", ctx) == {"opening": 0.0}


def test_file_policy_keeps_files_in_the_project(tmp_path: Path) -> None:
    policy = FilePolicy(tmp_path)
    assert policy.resolve("scenes/a.yaml") == (tmp_path / "scenes" / "a.yaml").resolve()
    for bad, why in (("../a.yaml", "outside the project"), ("/etc/x.yaml", "outside"),
                     ("a.txt", "ends in .yaml"), ("  ", "type a scene file")):
        with pytest.raises(PathError, match=why):
            policy.resolve(bad)
    (tmp_path / "link").symlink_to("/tmp")
    with pytest.raises(PathError, match="outside"):
        policy.resolve("link/x.yaml")
    assert FilePolicy(tmp_path, anywhere=True).resolve("/tmp/x.yaml") == Path("/tmp/x.yaml")
    with pytest.raises(PathError, match="no such folder"):
        save_scene_data({"name": "x"}, tmp_path / "nope" / "x.yaml")


def test_rebasing_file_refs_touches_only_relative_file_names(tmp_path: Path) -> None:
    def pddl(domain: str, problem: str) -> ActionNode:
        return ActionNode.from_data({"type": "pddl", "name": "r", "params": {
            "domain": domain, "problem": problem, "operators": {}}})

    inline = "(define (domain d))"
    absolute = str(tmp_path / "p.pddl")
    h = Hierarchy(ActionNode.from_data({"type": "sequence", "children": []}))
    h.root.sub["children"] = [pddl(inline, absolute), pddl("x/d.pddl", "; comment\n(define)")]
    a, b = tmp_path / "a", tmp_path / "b" / "c"
    assert rebase_file_refs(h, a, b) == ["../../a/x/d.pddl"]
    first, second = h.root.sub["children"]
    assert first.params["domain"] == inline and first.params["problem"] == absolute
    assert second.params["domain"] == "../../a/x/d.pddl"
    assert second.params["problem"].startswith("; comment")
    assert rebase_file_refs(h, b, b) == []  # the same folder: nothing to do
    assert rebase_file_refs(h, b, a) == ["x/d.pddl"]  # and back


def test_errors_say_what_to_do_and_keep_the_key_path() -> None:
    from hcsp_app.builder.validate import advice

    assert advice("hierarchy.child", "missing required key of action type 'repetition'") == (
        "a repetition needs a child: select it, choose an action type and press Add child")
    assert advice("hierarchy.children[0].children",
                  "missing required key of action type 'sequence'").startswith(
        "a sequence needs sub-actions: ")
    assert advice("hierarchy.params.until",
                  "missing required parameter of action type 'repetition'").startswith(
        "a repetition needs 'until': fill it in under Selected action")
    other = "unknown key 'bogus' (allowed: name, params, type)"
    assert advice("hierarchy.bogus", other) == other
