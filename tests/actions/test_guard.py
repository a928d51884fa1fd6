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
