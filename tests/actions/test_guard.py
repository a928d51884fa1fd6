"""Guard: a child offered only from states where a predicate holds."""

from __future__ import annotations

from hcsp.actions.general import GuardAction, ParallelAction, Predicate, SequenceAction
from hcsp.core.action import ExpansionContext, resolve_root
from hcsp.core.search import Planner
from hcsp.policies import make_policy
from tests.toy import Increment, at_least, start, x_of

CTX = ExpansionContext(node_id=0, iteration=0)


def test_a_branch_is_offered_only_where_its_guard_holds() -> None:
    root = ParallelAction("either", [
        GuardAction("if_big", Increment("big", by=10), at_least(1)),
        Increment("small"),
    ])
    assert [o.path for o in resolve_root(root, start(0.0), CTX).options] == [("either", "small")]
    assert [o.path for o in resolve_root(root, start(2.0), CTX).options] == [
        ("either", "if_big", "big"), ("either", "small")]


def test_the_guard_is_tested_where_it_is_entered_and_a_false_one_is_a_dead_end() -> None:
    # after one step x = 1, so the guarded jump to 11 is open; from 0 it is not
    root = SequenceAction("task", [
        Increment("step"), GuardAction("if_past_one", Increment("jump", by=10), at_least(1))])
    planner = Planner(root, start(0.0), make_policy("random"), seed=0)
    assert planner.run(budget=5).solved
    assert x_of(planner.tree[planner.tree.solution()[-1]].state) == 11.0
    never = GuardAction("never", Increment("jump"), Predicate("never", lambda s: False))
    assert resolve_root(never, start(0.0), CTX).options == ()


def _guarded(when: str):
    """Table rearrangement's world (C on A, B beside A) under a Parallel of one guarded
    hand move and an unguarded one; the paths offered from the start."""
    import copy
    from pathlib import Path

    import yaml

    from hcsp.scene.loader import scene_from_dict

    path = Path(__file__).resolve().parents[2] / "scenes" / "table_rearrangement.yaml"
    data = copy.deepcopy(yaml.safe_load(path.read_text()))
    data["hierarchy"] = {"type": "parallel", "name": "either", "children": [
        {"type": "guard", "name": "if_ok", "params": {"when": when},
         "child": {"type": "hand", "name": "guarded", "params": {"opening": 0.04}}},
        {"type": "hand", "name": "plain", "params": {"opening": 0.03}}]}
    scene = scene_from_dict(data, source=str(path))
    try:
        return [o.path[-1] for o in resolve_root(scene.root, scene.start_state, CTX).options]
    finally:
        scene.world.close()


def test_conditions_join_terms_with_and_binding_tighter_than_or() -> None:
    # at the start: On(C, A) and NextTo(A, B) hold, On(A, C) and On(B, C) do not
    assert _guarded("On(C, A) and NextTo(A, B)") == ["guarded", "plain"]
    assert _guarded("On(C, A) and On(A, C)") == ["plain"]
    assert _guarded("On(A, C) or On(C, A)") == ["guarded", "plain"]
    assert _guarded("On(A, C) or On(B, C) and On(C, A)") == ["plain"]  # and before or
    assert _guarded("On(B, C) and On(C, A) or NextTo(A, B)") == ["guarded", "plain"]
    assert _guarded("not On(A, C) and Same(A, A)") == ["guarded", "plain"]


def test_a_bad_term_of_a_condition_is_named_at_its_key_path() -> None:
    import pytest

    from hcsp.core.errors import SceneError

    with pytest.raises(SceneError, match=r"hierarchy\.children\[0\]\.params\.when: unknown "
                                         r"body 'Z' in 'On\(Z, A\)'"):
        _guarded("On(C, A) or On(Z, A)")
