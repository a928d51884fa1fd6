"""The PDDL action on the §4.2 scene: real predicates, real Fast Downward, real geometry."""

from __future__ import annotations

import copy
from pathlib import Path

import numpy as np
import pytest
import yaml

from hcsp.core.action import ExpansionContext
from hcsp.core.search import Planner
from hcsp.domains.symbolic.action import PDDLAction
from hcsp.scene import load_scene, scene_from_dict
from tests.toy import FixedPolicy

SCENE = Path(__file__).resolve().parents[3] / "scenes" / "table_rearrangement.yaml"
THESIS_PLAN = ["GraspBlock(C)", "PlaceBlockNextToBlock(C,A,T)", "GraspBlock(B)",
               "PlaceBlockOnBlock(B,C)"]
TOP, BLOCK = 0.626, 0.05
CTX = ExpansionContext(node_id=0, iteration=0)


@pytest.fixture(scope="module")
def scene():
    return load_scene(SCENE)


def _data() -> dict:
    return yaml.safe_load(SCENE.read_text())


def _scene(data: dict):
    # the scene file's own path as the source: the .pddl file names resolve next to it
    return scene_from_dict(data, source=str(SCENE))


def _at(state, **xyz):
    return state.with_parts(**{k: np.array([*v, 0, 0, 0, 1.0]) for k, v in xyz.items()})


def test_the_thesis_start_gives_the_thesis_plan(scene) -> None:
    action = scene.root
    assert isinstance(action, PDDLAction)
    atoms = action.abstraction(scene.start_state)
    # the §4.2 initial state, evaluated from geometry (NextTo holds both ways)
    assert action.show_atoms(atoms) == ("Graspable(A) Graspable(B) Graspable(C) NextTo(A,B) "
                                        "NextTo(B,A) On(A,T) On(B,T) On(C,A)")
    assert action.plan_names(scene.start_state) == THESIS_PLAN
    # as the planner reports it (PDDL is case-insensitive: compare so)
    steps = action.plan_for(atoms).steps
    assert [(op.lower(), tuple(a.lower() for a in args)) for op, args in steps] == [
        ("graspblock", ("c",)), ("placeblocknexttoblock", ("c", "a", "t")),
        ("graspblock", ("b",)), ("placeblockonblock", ("b", "c"))]


def test_other_start_configurations_give_other_sequences(scene) -> None:
    action, s = scene.root, scene.start_state
    a = s["A"]
    # C already beside A on the table, B on A: two steps are left
    beside = _at(s, C=(a[0] - 0.1, a[1], TOP), B=(a[0], a[1], a[2] + BLOCK + 0.001))
    assert action.plan_names(beside) == ["GraspBlock(B)", "PlaceBlockOnBlock(B,C)"]
    # a tower A-C-B: B must come off first and go somewhere on the table
    tower = _at(s, B=(a[0], a[1], a[2] + 2 * (BLOCK + 0.001)))
    assert action.plan_names(tower) == [
        "GraspBlock(B)", "PlaceBlockOnTable(B,T)", "GraspBlock(C)", "PlaceBlockNextToBlock(C,A,T)",
        "GraspBlock(B)", "PlaceBlockOnBlock(B,C)"]
    # already solved: nothing to do
    done = _at(s, C=(a[0] - 0.1, a[1], TOP), B=(a[0] - 0.1, a[1], TOP + BLOCK + 0.001))
    assert action.plan_names(done) == []


def test_the_planner_runs_once_per_distinct_symbolic_state() -> None:
    scene = _scene(_data())  # a fresh action: its own cache and counters
    action, s = scene.root, scene.start_state
    calls = action.planner.calls
    assert action.planner_calls == calls == 1  # loading resolved the root once
    b = s["B"]
    nudged = _at(s, B=(b[0] + 0.01, b[1] - 0.01, b[2]))  # other geometry, same atoms
    for state in (s, nudged, s):
        action.begin(state, CTX)
    assert action.planner.calls == 1
    a = s["A"]
    apart = _at(s, B=(a[0] + 0.3, a[1], b[2]))  # NextTo(A,B) no longer holds
    for state in (apart, apart, nudged):
        action.begin(state, CTX)
    assert action.planner.calls == action.planner_calls == 2


def test_different_entry_states_in_one_tree_get_different_sequences() -> None:
    """Fig. 3.8: the PDDL action entered from two configurations plans two sequences."""
    data = _data()
    ops = data["hierarchy"]["params"]["operators"]

    def manual(op: str, **names) -> dict:  # an operator template spelled out by hand
        text = yaml.safe_dump(ops[op])
        for key, value in names.items():
            text = text.replace("{" + key + "}", value)
        return {**yaml.safe_load(text), "name": f"first_{op}"}

    data["hierarchy"] = {
        "type": "sequence", "name": "task", "children": [
            {"type": "parallel", "name": "either", "children": [
                {"type": "hand", "name": "stay", "params": {"opening": 0.04}},
                {"type": "sequence", "name": "move_c", "children": [
                    manual("GraspBlock", block="C"),
                    manual("PlaceBlockNextToBlock", block1="C", block2="A", table="T")]},
            ]},
            copy.deepcopy(data["hierarchy"]),
        ]}
    scene = _scene(data)

    def choose(tree) -> int | None:  # grow the root a few times, then the oldest deepest
        if len(tree.root.children) < 4:
            return 0
        return max((n.id for n in tree if n.expandable), key=lambda i: (tree[i].depth, -i))

    planner = Planner(scene.root, scene.start_state, FixedPolicy(choose), seed=0)
    planner.run(budget=12, until_solved=False)
    tree = planner.tree
    # where the PDDL action was entered: after `stay`, and after C was moved beside A
    ends = {("task", "either", "stay"): "stay",
            ("task", "either", "move_c", "first_PlaceBlockNextToBlock", "release"): "release"}
    entries = {ends[n.action_path]: n for n in tree.nodes
               if not n.failed and n.action_path in ends}
    assert set(entries) == {"stay", "release"}
    firsts = {k: [o.path for o in n.options] for k, n in entries.items()}
    assert firsts == {"stay": [("task", "rearrange", "GraspBlock(C)", "reach")],
                      "release": [("task", "rearrange", "GraspBlock(B)", "reach")]}
    action = scene.root.children()[1]
    assert [action.plan_names(n.state) for n in entries.values()] == [
        THESIS_PLAN, ["GraspBlock(B)", "PlaceBlockOnBlock(B,C)"]]
    assert action.planner_calls == 2


def test_an_unsolvable_goal_is_a_failed_edge_and_the_search_goes_on() -> None:
    data = _data()
    problem = (SCENE.parent / "table_rearrangement_problem.pddl").read_text()
    data["hierarchy"]["params"]["problem"] = problem.replace(
        "(:goal (and (On A T) (On C T) (NextTo C A) (On B C)))", "(:goal (and (On A B) (On B A)))")
    pddl = data["hierarchy"]
    data["hierarchy"] = {"type": "parallel", "name": "either", "children": [
        pddl, {"type": "hand", "name": "instead", "params": {"opening": 0.03}}]}
    scene = _scene(data)
    planner = scene.planner(strategy="random", seed=0)
    result = planner.run(budget=20, until_solved=False)
    assert result.iterations == 20 and planner.tree.solved
    failed = [n for n in planner.tree.nodes if n.failed]
    assert failed and {n.action_path for n in failed} == {("either", "rearrange", "no_plan")}
    reason = failed[0].reason
    assert reason.startswith("rearrange: no symbolic plan from Graspable(A)")
    assert reason.endswith("Fast Downward found no plan (UNSOLVABLE_PROVEN)")
    assert scene.root.children()[0].planner_calls == 1


def test_a_step_without_a_template_fails_its_edge_with_the_reason() -> None:
    data = _data()
    del data["hierarchy"]["params"]["operators"]["PlaceBlockOnBlock"]
    scene = _scene(data)
    planner = scene.planner(seed=0)
    planner.run(budget=30, until_solved=True)
    assert not planner.tree.solved
    failed = {n.reason for n in planner.tree.nodes
              if n.failed and n.action_path[-1:] == ("unbuilt",)}
    assert failed == {"rearrange: plan step 4 placeblockonblock(B,C) was not built: operator "
                      "'placeblockonblock' has no template under hierarchy.params.operators"}


def test_a_goal_false_on_the_geometry_after_the_plan_is_a_failed_edge() -> None:
    # C is placed too far from A for NextTo (0.2 m > 0.15 m): the plan runs, the goal fails
    data = _data()
    place = data["hierarchy"]["params"]["operators"]["PlaceBlockNextToBlock"]["children"][0]
    place["params"]["args"].update(distance_min=0.2, distance_max=0.22)
    scene = _scene(data)
    planner = scene.planner(seed=0)
    planner.run(budget=40, until_solved=True)
    assert not planner.tree.solved
    checks = [n for n in planner.tree.nodes if n.action_path[-1:] == ("goal_check",)]
    assert checks and all(n.failed for n in checks)
    assert checks[0].reason == "rearrange: after the plan, goal atoms false: NextTo(C,A)"
