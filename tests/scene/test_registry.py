"""Registries and parameter schemas: registering types, schemas as plain data."""

from __future__ import annotations

import json
import re
from collections.abc import Iterator, Mapping
from typing import Any

import pytest

from hcsp.actions.general import Predicate, SequenceAction
from hcsp.core.action import Action
from hcsp.scene import (
    ACTIONS,
    DOMAINS,
    PREDICATES,
    BuildContext,
    ParamSpec,
    SceneError,
    register_action,
    register_predicate,
    scene_from_dict,
    schemas,
)


def test_builtin_catalogue() -> None:
    general = [a.name for a in ACTIONS if a.domain is None]
    assert general == ["automata", "checkpoint", "guard", "parallel", "pddl", "repetition",
                       "sequence"]
    assert [a.name for a in ACTIONS if a.domain == "gates"] == ["gate_move"]
    assert [a.name for a in ACTIONS if a.domain == "manipulation"] == [
        "cartesian_move", "drop_into", "grasp", "hand", "plan_configuration", "pose",
        "release", "sampled_pose_set", "slide", "tsr",
    ]
    assert DOMAINS.names() == ["gates", "manipulation"]
    assert "passed_all_walls" in PREDICATES and "plate_at_edge" in PREDICATES
    rep = ACTIONS.get("repetition")
    assert [(p.name, p.kind, p.required) for p in rep.params] == [
        ("child", "action", True),
        ("until", "predicate", True),
        ("max_repeats", "int", False),
    ]
    assert ACTIONS.get("gate_move").domain == "gates" and ACTIONS.get("gate_move").primitive
    gates = {p.name: p for p in DOMAINS.get("gates").params}
    assert gates["c"].default == 0.12 and gates["gates_per_wall"].default == 3
    assert gates["gate_fraction"].default == 0.2 and gates["walls"].required


def test_schemas_are_json_plain_data() -> None:
    data = schemas()
    again = json.loads(json.dumps(data))
    assert again == data
    names = [a["name"] for a in data["actions"]]
    assert names == ACTIONS.names()
    seq = next(a for a in data["actions"] if a["name"] == "sequence")
    assert seq["params"][0]["kind"] == "actions" and seq["params"][0]["minimum"] == 1
    assert all(a["doc"] for a in data["actions"])


def test_unknown_lookup_lists_known() -> None:
    with pytest.raises(KeyError,
                       match=r"unknown action type 'x' \(known: automata, [a-z_, ]*checkpoint"):
        ACTIONS.get("x")


@pytest.mark.parametrize(
    ("spec", "value", "result"),
    [
        (ParamSpec("n", "int"), 3, 3),
        (ParamSpec("x", "float"), 2, 2.0),
        (ParamSpec("b", "bool"), False, False),
        (ParamSpec("s", "choice", choices=("a", "b")), "b", "b"),
        (ParamSpec("t", "float", nullable=True), None, None),
    ],
)
def test_param_check_accepts(spec: ParamSpec, value: Any, result: Any) -> None:
    out = spec.check(value)
    assert out == result and type(out) is type(result)


@pytest.mark.parametrize(
    ("spec", "value", "message"),
    [
        (ParamSpec("n", "int"), "3", "expected an integer, got string '3'"),
        (ParamSpec("n", "int", minimum=1), 0, "must be >= 1, got 0"),
        (ParamSpec("n", "int", maximum=5), 6, "must be <= 5, got 6"),
        (ParamSpec("x", "float", minimum=0, exclusive_minimum=True), 0.0, "must be > 0"),
        (ParamSpec("x", "float"), float("nan"), "finite"),
        (ParamSpec("x", "float"), None, "got null"),
        (ParamSpec("b", "bool"), 1, "expected true or false"),
        (ParamSpec("s", "choice", choices=("a", "b")), "c", "unknown s 'c' (known: a, b)"),
        (ParamSpec("p", "predicate"), 3, "expected a predicate name"),
        (ParamSpec("v", "vector", minimum=0, exclusive_minimum=True), [1, 0],
         "entry 1: must be > 0"),
        (ParamSpec("v", "vector", maximum=1), [0.5, 2], "entry 1: must be <= 1, got 2.0"),
        (ParamSpec("v", "vector", length=3), 2.0, "expected a list of numbers, got number 2.0"),
        (ParamSpec("v", "vector", length=3, scalar=True), "x", "a number or a list of numbers"),
        (ParamSpec("v", "vector", length=3, scalar=True, minimum=0, exclusive_minimum=True),
         -1, "must be > 0, got -1.0"),
        (ParamSpec("v", "vector", length=3, scalar=True), [1, 2], "expected 3 numbers, got 2"),
    ],
)
def test_param_check_rejects(spec: ParamSpec, value: Any, message: str) -> None:
    with pytest.raises(ValueError, match=re.escape(message)):
        spec.check(value)


def test_a_scalar_vector_keeps_a_number_or_a_list() -> None:
    spec = ParamSpec("scale", "vector", length=3, scalar=True, minimum=0, exclusive_minimum=True)
    assert spec.check(2) == 2.0 and type(spec.check(2)) is float
    assert spec.check([1, 2, 3]) == [1.0, 2.0, 3.0]
    assert spec.to_dict()["scalar"] is True
    # ``vectors`` keep bounding the number of vectors, not their entries
    assert ParamSpec("vs", "vectors", minimum=1).check([[-1.0]]) == [[-1.0]]


def test_bad_param_specs_are_refused() -> None:
    with pytest.raises(ValueError):
        ParamSpec("x", "decimal")  # type: ignore[arg-type]
    with pytest.raises(ValueError):
        ParamSpec("x", "choice")
    with pytest.raises(ValueError):
        ParamSpec("name", "action")


class _Twice(SequenceAction):
    type_name = "twice"


@pytest.fixture
def extra_types() -> Iterator[None]:
    @register_action(
        "twice",
        params=(
            ParamSpec("child", "action", required=True),
            ParamSpec("label", "str", default="x"),
        ),
    )
    def _build(ctx: BuildContext, name: str, params: Mapping[str, Any]) -> Action:
        """Run the child twice."""
        assert ctx.domain == "gates" and ctx.world.n_walls == 2
        return _Twice(name, [params["child"], params["child"]])

    @register_predicate("never", domain="gates")
    def _never(ctx: BuildContext) -> Predicate:
        return Predicate("never", lambda s: False)

    yield
    ACTIONS.remove("twice")
    PREDICATES.remove("never")


def test_registering_a_new_action_type(extra_types: None) -> None:
    assert ACTIONS.get("twice").doc == "Run the child twice."
    with pytest.raises(ValueError, match="already registered"):
        register_action("twice")(lambda ctx, name, params: None)  # type: ignore[arg-type,return-value]
    data = {
        "name": "s",
        "domain": {"type": "gates", "params": {"walls": 2}},
        "hierarchy": {"type": "twice", "params": {"label": "y"}, "child": {"type": "gate_move"}},
    }
    scene = scene_from_dict(data)
    assert isinstance(scene.root, _Twice) and scene.root.name == "twice"
    result = scene.planner(strategy="random").run(budget=2000)
    assert result.solved


def test_domain_bound_types_are_checked(extra_types: None, monkeypatch) -> None:
    from hcsp.core.registry import ActionType

    monkeypatch.setitem(
        ACTIONS._entries,
        "pick",
        ActionType("pick", lambda ctx, n, p: None, domain="kitchen"),  # type: ignore[arg-type]
    )
    data = {
        "name": "s",
        "domain": {"type": "gates", "params": {"walls": 2}},
        "hierarchy": {"type": "pick"},
    }
    with pytest.raises(SceneError, match="belongs to domain 'kitchen', not 'gates'"):
        scene_from_dict(data)


def test_builder_failures_become_scene_errors() -> None:
    def boom(ctx: BuildContext, name: str, params: Mapping[str, Any]) -> Action:
        raise RuntimeError("no robot here")

    register_action("boom")(boom)
    try:
        data = {
            "name": "s",
            "domain": {"type": "gates", "params": {"walls": 2}},
            "hierarchy": {"type": "sequence", "children": [{"type": "boom"}]},
        }
        with pytest.raises(SceneError) as info:
            scene_from_dict(data, source="b.yaml")
        assert info.value.key_path == "hierarchy.children[0]"
        assert "no robot here" in info.value.message
    finally:
        ACTIONS.remove("boom")
