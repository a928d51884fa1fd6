"""Scene loading in-process: the shipped scenes, naming, round trips, errors."""

from __future__ import annotations

import copy
from pathlib import Path

import numpy as np
import pytest
import yaml

from hcsp.actions.general import RepetitionAction, SequenceAction
from hcsp.domains.gates import DEFAULT_C, GateMove, GateWorld, generate_gate_world
from hcsp.scene import (
    Scene,
    SceneError,
    dump_scene,
    load_scene,
    read_scene_data,
    scene_from_dict,
)

SCENES = Path(__file__).resolve().parents[2] / "scenes"


def gates_dict(walls: int = 3) -> dict:
    return {
        "name": f"g{walls}",
        "domain": {"type": "gates", "params": {"walls": walls, "world_seed": 0}},
        "hierarchy": {
            "type": "repetition",
            "params": {"until": "passed_all_walls", "max_repeats": walls},
            "child": {"type": "gate_move"},
        },
    }


@pytest.mark.parametrize("walls", [3, 8])
def test_shipped_scene_matches_the_brief(walls: int) -> None:
    scene = load_scene(SCENES / f"gates_{walls}.yaml")
    assert isinstance(scene, Scene)
    assert scene.name == f"gates_{walls}"
    assert scene.domain == "gates"
    assert isinstance(scene.world, GateWorld)
    assert scene.world.n_walls == walls
    assert scene.world.c == DEFAULT_C == 0.12
    # the world is the one generate_gate_world draws from world_seed 0
    expected = generate_gate_world(walls, np.random.default_rng(0), c=0.12)
    for got, want in zip(scene.world.openings, expected.openings, strict=True):
        np.testing.assert_array_equal(got, want)
    assert isinstance(scene.root, RepetitionAction)
    assert scene.root.max_repeats == walls
    assert scene.root.until.name == "passed_all_walls"
    (child,) = scene.root.children()
    assert isinstance(child, GateMove) and child.world is scene.world
    assert scene.start_state.scalar("wall") == 0
    d = scene.defaults
    assert (d.strategy, d.seed, d.budget, d.time_limit) == ("mcts", 0, 10000, None)
    assert scene.source.endswith(f"gates_{walls}.yaml")


def test_shipped_scene_solves_with_its_defaults() -> None:
    scene = load_scene(SCENES / "gates_3.yaml")
    planner = scene.planner()
    result = planner.run(budget=scene.defaults.budget, until_solved=True)
    assert result.solved
    goal = planner.tree[result.solution[-1]]
    assert goal.is_goal and goal.state.scalar("wall") == 3


def test_defaults_filled_in_and_auto_names() -> None:
    data = {
        "name": "s",
        "domain": {"type": "gates", "params": {"walls": 2}},
        "hierarchy": {
            "type": "sequence",
            "children": [
                {"type": "gate_move"},
                {"type": "checkpoint", "child": {"type": "gate_move", "name": "last"}},
            ],
        },
    }
    scene = scene_from_dict(data, source="mem")
    assert isinstance(scene.root, SequenceAction)
    assert [a.name for a in scene.root.walk()] == [
        "sequence",
        "gate_move@children[0]",
        "checkpoint@children[1]",
        "last",
    ]
    params = scene.normalized["domain"]["params"]
    assert params == {
        "walls": 2,
        "world_seed": 0,
        "c": 0.12,
        "gates_per_wall": 3,
        "gate_fraction": 0.2,
    }
    assert scene.normalized["defaults"] == {
        "strategy": "mcts",
        "seed": 0,
        "budget": 10000,
        "time_limit": None,
        "parallel": None,
    }
    assert scene.data == data and scene.data is not data


def test_repetition_default_max_repeats() -> None:
    data = gates_dict()
    del data["hierarchy"]["params"]["max_repeats"]
    assert scene_from_dict(data).root.max_repeats == 1000


def test_raw_data_is_a_copy() -> None:
    data = gates_dict()
    scene = scene_from_dict(data)
    data["hierarchy"]["params"]["max_repeats"] = 99
    assert scene.data["hierarchy"]["params"]["max_repeats"] == 3


def test_dump_scene_round_trips_and_keeps_key_order() -> None:
    data = read_scene_data(SCENES / "gates_8.yaml")
    text = dump_scene(data)
    assert yaml.safe_load(text) == data
    top_keys = [line.split(":")[0] for line in text.splitlines() if line[:1].isalpha()]
    assert top_keys == list(data)
    assert top_keys == ["name", "description", "domain", "hierarchy", "defaults"]


def test_normalized_scene_loads_to_the_same_tree() -> None:
    scene = load_scene(SCENES / "gates_3.yaml")
    again = scene_from_dict(yaml.safe_load(dump_scene(scene.normalized)))
    a = scene.planner(strategy="random", seed=5)
    b = again.planner(strategy="random", seed=5)
    a.run(budget=100, until_solved=False)
    b.run(budget=100, until_solved=False)
    assert a.tree.signature() == b.tree.signature()


def test_flags_override_defaults_in_planner() -> None:
    data = gates_dict()
    data["defaults"] = {"strategy": "random", "seed": 4}
    scene = scene_from_dict(data)
    p = scene.planner()
    assert type(p.policy).__name__ == "RandomPolicy" and p.seed == 4
    p = scene.planner(strategy="backtracking", seed=9)
    assert type(p.policy).__name__ == "BacktrackingPolicy" and p.seed == 9
    with pytest.raises(ValueError, match="unknown strategy"):
        scene.planner(strategy="nope")


def test_scene_error_is_one_line_with_source_and_path() -> None:
    err = SceneError("scenes/x.yaml", "hierarchy.children[1].type", "unknown\n  thing")
    assert str(err) == "scenes/x.yaml: hierarchy.children[1].type: unknown thing"
    assert str(SceneError("f.yaml", "", "file not found")) == "f.yaml: file not found"
    assert isinstance(err, ValueError)


def _mutated(edit) -> dict:
    data = copy.deepcopy(gates_dict())
    edit(data)
    return data


def _set(path: str, value):
    def edit(data: dict) -> None:
        *parents, last = path.split(".")
        cur = data
        for key in parents:
            cur = cur[key]
        cur[last] = value

    return edit


def _delete(path: str):
    def edit(data: dict) -> None:
        *parents, last = path.split(".")
        cur = data
        for key in parents:
            cur = cur[key]
        del cur[last]

    return edit


BAD = [
    (_set("hierarchy.child.type", "foo"), "hierarchy.child.type",
     "unknown action type 'foo' (known: automata, checkpoint, gate_move, guard, parallel, pddl, "
     "repetition, "
     "sequence)"),
    (_set("domain.type", "mars"), "domain.type",
     "unknown domain 'mars' (known: gates, manipulation)"),
    (_set("hierarchy.params.until", "never"), "hierarchy.params.until",
     "unknown predicate 'never' (known: passed_all_walls"),
    (_set("defaults", {"strategy": "greedy"}), "defaults.strategy", "unknown strategy 'greedy'"),
    (_set("domain.params.walls", -1), "domain.params.walls", "must be >= 1, got -1"),
    (_set("domain.params.walls", 2.5), "domain.params.walls", "expected an integer"),
    (_set("domain.params.walls", True), "domain.params.walls", "expected an integer"),
    (_set("domain.params.c", "abc"), "domain.params.c", "expected a number, got string 'abc'"),
    (_set("domain.params.c", 0), "domain.params.c", "must be > 0"),
    (_set("domain.params.gate_fraction", 1.5), "domain.params.gate_fraction", "must be <= 1"),
    (_set("hierarchy.params.max_repeats", 0), "hierarchy.params.max_repeats", "must be >= 1"),
    (_set("defaults", {"budget": 0}), "defaults.budget", "must be >= 1"),
    (_set("defaults", {"time_limit": -2}), "defaults.time_limit", "must be > 0"),
    (_set("extra", 1), "extra", "unknown key 'extra'"),
    (_set("domain.params.wallz", 1), "domain.params.wallz", "unknown key 'wallz'"),
    (_set("hierarchy.child.colour", "red"), "hierarchy.child.colour", "unknown key 'colour'"),
    (_set("hierarchy.until", "passed_all_walls"), "hierarchy.until", "belongs under 'params'"),
    (_delete("name"), "name", "missing required key"),
    (_delete("hierarchy.child"), "hierarchy.child", "missing required key"),
    (_delete("hierarchy.params.until"), "hierarchy.params.until", "missing required parameter"),
    (_delete("domain.params.walls"), "domain.params.walls", "missing required parameter"),
    (_set("hierarchy.child.name", "repetition"), "hierarchy.child.name",
     "duplicate action name 'repetition' (also used at hierarchy)"),
    (_set("hierarchy", "gate_move"), "hierarchy", "an action must be a mapping"),
    (_set("hierarchy.child", [{"type": "gate_move"}]), "hierarchy.child",
     "expected an action mapping"),
    (_set("hierarchy", {"type": "sequence", "children": []}), "hierarchy.children",
     "must be >= 1, got 0"),
]


@pytest.mark.parametrize(("edit", "key_path", "message"), BAD)
def test_bad_scene_reports_key_path(edit, key_path: str, message: str) -> None:
    with pytest.raises(SceneError) as info:
        scene_from_dict(_mutated(edit), source="x.yaml")
    err = info.value
    assert err.source == "x.yaml"
    assert err.key_path == key_path
    assert message in err.message
    assert "\n" not in str(err)
    assert str(err).startswith(f"x.yaml: {key_path}: ")


def test_duplicate_names_in_children() -> None:
    data = {
        "name": "s",
        "domain": {"type": "gates", "params": {"walls": 2}},
        "hierarchy": {
            "type": "parallel",
            "children": [{"type": "gate_move", "name": "m"}, {"type": "gate_move", "name": "m"}],
        },
    }
    with pytest.raises(SceneError) as info:
        scene_from_dict(data, source="d.yaml")
    assert info.value.key_path == "hierarchy.children[1].name"
    assert "duplicate action name 'm' (also used at hierarchy.children[0])" in str(info.value)


def test_top_level_must_be_a_mapping() -> None:
    for data, expected in [([1, 2], "got a list"), ("text", "got str"), (None, "empty scene")]:
        with pytest.raises(SceneError, match=expected) as info:
            scene_from_dict(data, source="t.yaml")
        assert info.value.key_path == ""


def test_files_missing_invalid_and_duplicate_keys(tmp_path: Path) -> None:
    with pytest.raises(SceneError, match="file not found"):
        load_scene(tmp_path / "nope.yaml")
    bad = tmp_path / "bad.yaml"
    bad.write_text("name: x\ndomain:\n  type: gates\n   params: [\n")
    with pytest.raises(SceneError) as info:
        load_scene(bad)
    assert info.value.key_path == "line 4" and "not valid YAML" in info.value.message
    dup = tmp_path / "dup.yaml"
    dup.write_text("name: x\nname: y\n")
    with pytest.raises(SceneError) as info:
        load_scene(dup)
    assert info.value.key_path == "line 2" and "duplicate key 'name'" in info.value.message
    binary = tmp_path / "bin.yaml"
    binary.write_bytes(b"\x89PNG\r\n\x1a\n\x00\xff\xfe")
    with pytest.raises(SceneError, match="not a text"):
        load_scene(binary)


def test_yaml_tags_are_not_executed(tmp_path: Path) -> None:
    evil = tmp_path / "evil.yaml"
    evil.write_text("name: !!python/object/apply:os.system ['echo hi']\n")
    with pytest.raises(SceneError) as info:
        load_scene(evil)
    assert info.value.key_path == "line 1"


def test_a_world_built_for_a_scene_that_fails_is_closed(monkeypatch) -> None:
    import dataclasses

    from hcsp.scene import DOMAINS

    kind = DOMAINS.get("manipulation")
    built: list = []

    def build(params, **kwargs):  # kwargs: the scene's source (DomainType.wants_source)
        out = kind.build(params, **kwargs)
        built.append(out)
        return out

    monkeypatch.setitem(DOMAINS._entries, "manipulation", dataclasses.replace(kind, build=build))
    data = yaml.safe_load((SCENES / "pick_and_place.yaml").read_text())
    bad = copy.deepcopy(data)
    bad["hierarchy"]["children"][1]["children"][2]["params"]["object"] = "no_such_body"
    with pytest.raises(SceneError, match="no_such_body"):
        scene_from_dict(bad, source="bad.yaml")  # fails after its world was built
    assert len(built) == 1 and not built[0].world.collision._finalizer.alive
    scene = scene_from_dict(data, source="ok.yaml")  # a good one keeps its world open
    assert built[1].world.collision._finalizer.alive
    scene.world.close()


def test_a_scene_names_its_parallel_schedule_and_a_wrong_one_is_one_line(tmp_path) -> None:
    from hcsp.scene import SceneError, load_scene

    base = {"name": "g", "domain": {"type": "gates", "params": {"walls": 1}},
            "hierarchy": {"type": "gate_move"}}
    path = tmp_path / "g.yaml"
    path.write_text(yaml.safe_dump({**base, "defaults": {"parallel": "tree-ordered"}}))
    assert load_scene(path).defaults.parallel == "tree-ordered"
    path.write_text(yaml.safe_dump({**base, "defaults": {"parallel": "pipeline"}}))
    with pytest.raises(SceneError) as err:
        load_scene(path)
    message = str(err.value)
    assert "defaults.parallel" in message and "tree-ordered" in message
    assert "\n" not in message
