"""The baselines of §2.2 item 2: random (uniform) and normalized (∝ 1/(1+selected))."""

from __future__ import annotations

import copy

import numpy as np
import pytest

from hcsp.actions.general import CheckpointAction, RepetitionAction, SequenceAction
from hcsp.core.action import Option
from hcsp.core.search import Planner
from hcsp.core.state import State
from hcsp.core.tree import EdgeStatus, TrajectoryTree
from hcsp.policies.simple import NormalizedPolicy, RandomPolicy, normalized_weights
from tests.toy import Increment, UniformSet, at_least, start

OPT = (Option(Increment("inc"), (), ("inc",)),)


def test_normalized_weights_by_hand():
    # 1/(1+0), 1/(1+1), 1/(1+3) = 1, 1/2, 1/4 ; sum 7/4 -> 4/7, 2/7, 1/7
    w = normalized_weights(np.array([0, 1, 3]))
    assert w == pytest.approx([4 / 7, 2 / 7, 1 / 7], abs=1e-15)
    assert normalized_weights(np.array([5.0])) == pytest.approx([1.0])
    assert normalized_weights(np.zeros(4)) == pytest.approx([0.25] * 4)


def grow_unevenly(policy) -> TrajectoryTree:
    """Root plus three expandable children added at different times, so their
    selection counts differ; plus a failed child, a goal and a dead end, which a
    policy must never choose."""
    tree = TrajectoryTree(State({"x": [0.0]}), options=OPT, is_goal=False)
    policy.reset(tree, np.random.default_rng(0))
    for batch in range(3):
        node = tree.add_child(0, state=State({"x": [batch + 1.0]}),
                              status=EdgeStatus.SUCCEEDED, options=OPT)
        policy.observe(tree, node.id)
        for t in range(6 - 2 * batch):
            policy.select(tree, t + 1)
    for fields in (
        dict(status=EdgeStatus.FAILED, reason="x"),
        dict(status=EdgeStatus.SUCCEEDED, is_goal=True),
        dict(status=EdgeStatus.SUCCEEDED),  # dead end: no options
    ):
        node = tree.add_child(0, state=State({"x": [-1.0]}), **fields)
        policy.observe(tree, node.id)
    return tree


def empirical(policy, tree, draws: int) -> dict[int, float]:
    """Frequencies of one selection from the same state, over ``draws`` copies
    of the policy, each with its own generator."""
    counts: dict[int, int] = {}
    for i in range(draws):
        p = copy.deepcopy(policy)
        p.rng = np.random.default_rng([1234, i])
        sel = p.select(tree, 100)
        counts[sel.node_id] = counts.get(sel.node_id, 0) + 1
    return {k: v / draws for k, v in counts.items()}


# With 20,000 draws a frequency's standard deviation is sqrt(p(1 − p)/20000) ≤ 0.0036;
# a tolerance of 0.015 is more than 4 standard deviations, so this fails by chance
# with probability < 1e-4 per node (and never, with the fixed seeds).
DRAWS, TOL = 20_000, 0.015


def test_normalized_selects_in_inverse_proportion_to_times_selected():
    policy = NormalizedPolicy()
    tree = grow_unevenly(policy)
    expandable = [n.id for n in tree if n.expandable]
    assert expandable == [0, 1, 2, 3]
    times = {i: policy.node_stats(i)["times_selected"] for i in expandable}
    assert sum(times.values()) == 6 + 4 + 2
    assert len(set(times.values())) > 1  # uneven, or the test would show nothing
    # by hand: w_i = 1/(1 + times_i), p_i = w_i / Σ w
    w = {i: 1.0 / (1.0 + t) for i, t in times.items()}
    expected = {i: w[i] / sum(w.values()) for i in expandable}
    for i in expandable:
        assert policy.node_stats(i)["probability"] == pytest.approx(expected[i], abs=1e-12)
    freq = empirical(policy, tree, DRAWS)
    assert set(freq) <= set(expandable)  # failed, goal, dead end: never
    for i in expandable:
        assert freq.get(i, 0.0) == pytest.approx(expected[i], abs=TOL)


def test_random_selects_uniformly_whatever_the_history():
    policy = RandomPolicy()
    tree = grow_unevenly(policy)
    expandable = [n.id for n in tree if n.expandable]
    freq = empirical(policy, tree, DRAWS)
    assert set(freq) <= set(expandable)
    for i in expandable:
        assert policy.node_stats(i)["probability"] == pytest.approx(0.25)
        assert freq.get(i, 0.0) == pytest.approx(0.25, abs=TOL)


@pytest.mark.parametrize("cls", [RandomPolicy, NormalizedPolicy])
def test_selection_explains_itself(cls):
    policy = cls()
    tree = grow_unevenly(policy)
    for t in range(20):
        sel = policy.select(tree, t + 1)
        assert sel.rule == cls.rule
        chosen = [c for c in sel.candidates if c.chosen]
        assert len(chosen) == 1 and chosen[0].node_id == sel.node_id
        assert all(tree[c.node_id].expandable for c in sel.candidates)
        probs = [c.weights["probability"] for c in sel.candidates]
        assert sum(probs) == pytest.approx(1.0)  # all 4 expandable nodes fit in the top 8


@pytest.mark.parametrize("cls", [RandomPolicy, NormalizedPolicy])
def test_policy_counts_agree_with_the_tree_through_locks(cls):
    """The policy's times_selected is the tree's, also after a checkpoint removes nodes."""
    hierarchy = SequenceAction(
        "t",
        [
            CheckpointAction(
                "cp",
                RepetitionAction(
                    "r",
                    UniformSet("u", ok=lambda s, t, rng: t.scalar("x") > 0.7),
                    at_least(0.95),
                ),
            ),
            RepetitionAction("count", Increment("inc"), at_least(1e9), max_repeats=10**6),
        ],
    )
    policy = cls()
    planner = Planner(hierarchy, start(), policy, seed=4)
    planner.run(budget=300, until_solved=False)
    tree = planner.tree
    assert any(n.locked for n in tree)
    for node in tree:
        stats = policy.node_stats(node.id)
        if node.expandable:
            assert stats["times_selected"] == node.times_selected
        else:
            assert stats == {}
    probs = [policy.node_stats(n.id)["probability"] for n in tree if n.expandable]
    assert sum(probs) == pytest.approx(1.0)


def test_nothing_expandable_selects_none():
    for cls in (RandomPolicy, NormalizedPolicy):
        policy = cls()
        tree = TrajectoryTree(State({"x": [0.0]}), options=(), is_goal=False)
        policy.reset(tree, np.random.default_rng(0))
        assert policy.select(tree, 1) is None


@pytest.mark.parametrize("cls", [RandomPolicy, NormalizedPolicy])
def test_more_nodes_than_the_initial_capacity(cls):
    # 1500 expandable nodes > the 1024 slots the policy starts with
    hierarchy = RepetitionAction(
        "r", UniformSet("u"), at_least(2.0), max_repeats=10**6
    )
    policy = cls()
    planner = Planner(hierarchy, start(), policy, seed=0)
    planner.run(budget=1500, until_solved=False)
    tree = planner.tree
    assert sum(n.expandable for n in tree) == 1501
    assert all(policy.node_stats(n.id)["times_selected"] == n.times_selected for n in tree)
    assert sum(policy.node_stats(n.id)["probability"] for n in tree) == pytest.approx(1.0)
