"""§3.1.1 Sequence: subactions in a fixed order; C_g^i ⊆ C_s^{i+1}."""

from __future__ import annotations

import pytest

from hcsp.actions.general import RepetitionAction, SequenceAction
from hcsp.core.search import Planner
from hcsp.policies import make_policy
from tests.toy import (
    AlwaysFail,
    FixedPolicy,
    Increment,
    UniformSet,
    at_least,
    deepest_expandable,
    start,
    x_of,
)


def abc() -> SequenceAction:
    # a adds 1, b adds 10, c adds 100: the x values tell which ran, and in what order
    return SequenceAction(
        "seq", [Increment("a", by=1), Increment("b", by=10), Increment("c", by=100)]
    )


def test_children_run_in_order():
    planner = Planner(abc(), start(), FixedPolicy(deepest_expandable), seed=0)
    assert [o.primitive.name for o in planner.tree.root.options] == ["a"]
    res = planner.run(budget=10)
    assert res.solved and res.iterations == 3
    tree = planner.tree
    path = tree.solution()
    assert [tree[i].action_path for i in path[1:]] == [("seq", "a"), ("seq", "b"), ("seq", "c")]
    assert [x_of(tree[i].state) for i in path] == [0, 1, 11, 111]
    assert [tree[i].is_goal for i in path] == [False, False, False, True]


@pytest.mark.parametrize("policy", ["random", "normalized", "backtracking", "mcts"])
def test_goal_path_follows_the_order_under_any_policy(policy):
    planner = Planner(abc(), start(), make_policy(policy), seed=5)
    assert planner.run(budget=200).solved
    tree = planner.tree
    for node in tree.nodes[1:]:
        # every node's last action is the one that follows its parent's
        expected = {0: "a", 1: "b", 11: "c"}[x_of(tree[node.parent].state)]
        assert node.action_path == ("seq", expected)
    goal = tree[tree.goal_ids[0]]
    assert goal.depth == 3 and x_of(goal.state) == 111


@pytest.mark.parametrize("policy", ["random", "normalized", "backtracking", "mcts"])
def test_failure_in_step_two_does_not_advance(policy):
    hierarchy = SequenceAction(
        "seq", [Increment("a"), AlwaysFail("b", "b is blocked"), Increment("c")]
    )
    planner = Planner(hierarchy, start(), make_policy(policy), seed=1)
    res = planner.run(budget=60)
    tree = planner.tree
    assert not res.solved and res.stopped_by == "budget"
    assert tree.max_depth() == 1  # no state past step 1 was ever reached
    b_tries = [n for n in tree if n.action_path == ("seq", "b")]
    assert b_tries and all(n.failed and n.reason == "b is blocked" for n in b_tries)
    assert all(tree[n.parent].action_path == ("seq", "a") for n in b_tries)
    assert not any(n.action_path == ("seq", "c") for n in tree)


def test_next_step_starts_where_the_previous_ended():
    # C_g^1 ⊆ C_s^2: the second repetition counts on from the first one's goal.
    hierarchy = SequenceAction(
        "seq",
        [
            RepetitionAction("ones", Increment("one", by=1), at_least(2)),
            RepetitionAction("tens", Increment("ten", by=10), at_least(30)),
        ],
    )
    planner = Planner(hierarchy, start(), FixedPolicy(deepest_expandable), seed=0)
    planner.run(budget=20)
    tree = planner.tree
    path = tree.solution()
    assert [x_of(tree[i].state) for i in path] == [0, 1, 2, 12, 22, 32]
    assert [tree[i].action_path[-1] for i in path[1:]] == ["one", "one", "ten", "ten", "ten"]
    assert tree[path[2]].options[0].primitive.name == "ten"


def test_nested_sequences_report_the_full_action_path():
    hierarchy = SequenceAction(
        "outer", [SequenceAction("inner", [Increment("a"), Increment("b")]), Increment("c")]
    )
    planner = Planner(hierarchy, start(), FixedPolicy(deepest_expandable), seed=0)
    planner.run(budget=10)
    tree = planner.tree
    paths = [tree[i].action_path for i in tree.solution()[1:]]
    assert paths == [("outer", "inner", "a"), ("outer", "inner", "b"), ("outer", "c")]


def test_a_step_that_sometimes_fails_leaves_red_children_and_still_advances():
    # b succeeds only when the sampled x lands above 0.5 (about half the time)
    hierarchy = SequenceAction(
        "seq",
        [
            Increment("a"),
            UniformSet("b", lo=0.0, hi=1.0, ok=lambda s, t, rng: t.scalar("x") > 0.5),
            Increment("c"),
        ],
    )
    planner = Planner(hierarchy, start(), make_policy("random"), seed=3)
    assert planner.run(budget=500).solved
    tree = planner.tree
    for node in tree:
        if node.action_path == ("seq", "b"):
            assert node.failed == (x_of(node.state) <= 0.5)
        if node.action_path == ("seq", "c"):
            assert x_of(tree[node.parent].state) > 0.5


def test_empty_sequence_is_refused():
    with pytest.raises(ValueError):
        SequenceAction("empty", [])
