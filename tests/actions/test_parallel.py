"""§3.1.2 Parallel: alternative subactions, only one of which must be performed."""

from __future__ import annotations

import pytest

from hcsp.actions.general import ParallelAction, SequenceAction
from hcsp.core.search import Planner
from hcsp.policies import make_policy
from tests.toy import AlwaysFail, FixedPolicy, Increment, start, x_of


def bad_or_good() -> ParallelAction:
    return ParallelAction("choose", [AlwaysFail("bad", "never works"), Increment("good")])


@pytest.mark.parametrize("policy", ["random", "normalized", "backtracking", "mcts"])
def test_a_failing_branch_does_not_prevent_a_solution(policy):
    planner = Planner(bad_or_good(), start(), make_policy(policy), seed=0)
    res = planner.run(budget=100)
    assert res.solved
    tree = planner.tree
    goal = tree[tree.goal_ids[0]]
    assert goal.action_path == ("choose", "good") and goal.depth == 1
    assert all(n.action_path == ("choose", "bad") for n in tree if n.failed)


def test_root_offers_every_branch():
    planner = Planner(bad_or_good(), start(), FixedPolicy(), seed=0)
    opts = planner.tree.root.options
    assert [o.primitive.name for o in opts] == ["bad", "good"]
    assert [o.path for o in opts] == [("choose", "bad"), ("choose", "good")]


def test_children_of_the_entry_node_spread_over_both_branches():
    planner = Planner(bad_or_good(), start(), FixedPolicy(), seed=4)
    planner.run(budget=200, until_solved=False)  # always grow the root
    kids = [planner.tree[i] for i in planner.tree.root.children]
    assert len(kids) == 200
    good = sum(k.action_path[-1] == "good" for k in kids)
    # each expansion picks a branch uniformly: good ~ Binomial(200, 1/2),
    # sd = sqrt(200/4) ≈ 7.1; 100 ± 30 is more than 4 sd either side
    assert 70 <= good <= 130
    assert all(k.failed == (k.action_path[-1] == "bad") for k in kids)


def test_only_the_chosen_branch_continues():
    hierarchy = ParallelAction(
        "p",
        [
            SequenceAction("left", [Increment("l1", by=1), Increment("l2", by=1)]),
            SequenceAction("right", [Increment("r1", by=10), Increment("r2", by=10)]),
        ],
    )
    planner = Planner(hierarchy, start(), make_policy("random"), seed=2)
    planner.run(budget=60, until_solved=False)
    tree = planner.tree
    assert {o.primitive.name for o in tree.root.options} == {"l1", "r1"}
    depth1 = [tree[i] for i in tree.root.children]
    assert {n.action_path[-1] for n in depth1} == {"l1", "r1"}
    for n in depth1:
        # after l1 only l2 is offered (never the other branch), after r1 only r2
        follow = {"l1": ["l2"], "r1": ["r2"]}[n.action_path[-1]]
        assert [o.primitive.name for o in n.options] == follow
    for g in tree.goal_ids:
        assert x_of(tree[g].state) in (2.0, 20.0)  # never a mix of branches


def test_parallel_inside_a_sequence_joins_again():
    hierarchy = SequenceAction(
        "s", [ParallelAction("p", [Increment("a", by=1), Increment("b", by=2)]), Increment("c")]
    )
    planner = Planner(hierarchy, start(), FixedPolicy(), seed=0)
    planner.run(budget=20, until_solved=False)
    for i in planner.tree.root.children:
        node = planner.tree[i]
        assert node.action_path in (("s", "p", "a"), ("s", "p", "b"))
        assert [o.primitive.name for o in node.options] == ["c"]


def test_empty_parallel_is_refused():
    with pytest.raises(ValueError):
        ParallelAction("empty", [])
