"""§3.1.3 Repetition: non-goal configurations are fed back until the goal holds."""

from __future__ import annotations

import pytest

from hcsp.actions.general import Predicate, RepetitionAction, SequenceAction
from hcsp.core.search import Planner
from hcsp.policies import make_policy
from tests.toy import FixedPolicy, Increment, at_least, deepest_expandable, start, x_of


@pytest.mark.parametrize("policy", ["random", "normalized", "backtracking", "mcts"])
def test_increment_until_three_takes_three_edges(policy):
    planner = Planner(
        RepetitionAction("rep", Increment("inc"), at_least(3)), start(), make_policy(policy)
    )
    res = planner.run(budget=300)
    assert res.solved
    tree = planner.tree
    path = tree.solution()
    assert len(path) - 1 == 3
    assert [x_of(tree[i].state) for i in path] == [0, 1, 2, 3]
    assert all(tree[i].action_path == ("rep", "inc") for i in path[1:])
    # no goal other than at x == 3, and nothing grows below a goal
    assert all(x_of(tree[g].state) == 3 for g in tree.goal_ids)
    assert all(not tree[g].children for g in tree.goal_ids)


def test_non_goal_configurations_are_fed_back_to_the_child():
    rep = RepetitionAction("rep", Increment("inc"), at_least(3))
    planner = Planner(rep, start(), FixedPolicy(deepest_expandable))
    planner.run(budget=10)
    tree = planner.tree
    for i in tree.solution()[:-1]:  # x = 0, 1, 2: not in the goal set
        assert not tree[i].is_goal
        assert [o.primitive.name for o in tree[i].options] == ["inc"]


def test_goal_true_at_entry_means_zero_repetitions():
    inc = Increment("inc")
    planner = Planner(RepetitionAction("rep", inc, at_least(3)), start(7.0), make_policy("random"))
    assert planner.tree.root.is_goal and planner.tree.solution() == [0]
    assert planner.run(budget=10).iterations == 0
    assert inc.samples == 0


def test_max_repeats_bound_is_a_dead_end():
    rep = RepetitionAction("rep", Increment("inc"), at_least(5), max_repeats=3)
    planner = Planner(rep, start(), make_policy("normalized"), seed=0)
    res = planner.run(budget=150)
    tree = planner.tree
    assert not res.solved
    assert tree.max_depth() == 3
    deepest = [n for n in tree if n.depth == 3]
    assert deepest and all(n.dead_end and x_of(n.state) == 3 for n in deepest)
    assert all(not n.dead_end for n in tree if n.depth < 3)


def test_max_repeats_is_validated():
    with pytest.raises(ValueError):
        RepetitionAction("rep", Increment("inc"), at_least(1), max_repeats=0)


def test_goal_is_tested_when_the_child_completes_not_inside_it():
    # The child is a two-step sequence; x >= 1 already holds after its first step,
    # but the repetition only sees configurations the child produces: x = 2.
    child = SequenceAction("twice", [Increment("i1"), Increment("i2")])
    planner = Planner(
        RepetitionAction("rep", child, at_least(1)), start(), FixedPolicy(deepest_expandable)
    )
    planner.run(budget=10)
    tree = planner.tree
    path = tree.solution()
    assert [x_of(tree[i].state) for i in path] == [0, 1, 2]
    assert [tree[i].action_path for i in path[1:]] == [("rep", "twice", "i1"),
                                                        ("rep", "twice", "i2")]


def test_leaving_the_repetition_continues_the_sequence():
    hierarchy = SequenceAction(
        "s", [RepetitionAction("rep", Increment("inc"), at_least(2)), Increment("final", by=100)]
    )
    planner = Planner(hierarchy, start(), FixedPolicy(deepest_expandable))
    planner.run(budget=10)
    tree = planner.tree
    path = tree.solution()
    assert [x_of(tree[i].state) for i in path] == [0, 1, 2, 102]
    assert [o.primitive.name for o in tree[path[1]].options] == ["inc"]
    assert [o.primitive.name for o in tree[path[2]].options] == ["final"]


def test_stochastic_child_still_needs_exactly_three_successes():
    # the child fails about half its edges (seeded expansion generator)
    flaky = Increment("inc", ok=lambda s, t, rng: rng.random() < 0.5)
    planner = Planner(RepetitionAction("rep", flaky, at_least(3)), start(), make_policy("mcts"),
                      seed=9)
    assert planner.run(budget=500).solved
    tree = planner.tree
    assert tree.failed_count > 0
    path = tree.solution()
    assert len(path) == 4 and not any(tree[i].failed for i in path)


def test_predicate_is_named_and_boolean():
    p = Predicate("big", lambda s: s.scalar("x") > 1)
    assert p.name == "big"
    assert p(start(2.0)) is True and p(start(0.0)) is False
