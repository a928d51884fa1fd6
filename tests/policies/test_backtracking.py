"""Backtracking (§2.2 item 2): extend forward; on failure back up, further each time."""

from __future__ import annotations

import pytest

from hcsp.actions.general import Predicate, RepetitionAction
from hcsp.core.events import NodeSelected
from hcsp.core.search import Planner
from hcsp.policies.backtracking import BacktrackingPolicy, backtrack_target
from tests.toy import Increment, Recorder, at_least, start, x_of

NEVER = Predicate("never", lambda s: False)


def test_backtrack_target_by_hand():
    path = [0, 3, 7, 9]  # root .. the state whose extension failed
    assert backtrack_target(path, 1) == 9  # first failure: try the same state again
    assert backtrack_target(path, 2) == 7  # one edge up
    assert backtrack_target(path, 3) == 3  # two edges up
    assert backtrack_target(path, 4) == 0  # three edges up: the root
    assert backtrack_target(path, 10) == 0  # never above the root
    assert backtrack_target(path, 0) == 9
    assert backtrack_target([0], 5) == 0


def run(hierarchy, steps: int, *, until_solved: bool = False):
    rec = Recorder()
    policy = BacktrackingPolicy()
    planner = Planner(hierarchy, start(), policy, seed=0, observers=[rec])
    planner.run(budget=steps, until_solved=until_solved)
    depths = [planner.tree[e.selection.node_id].depth for e in rec.of(NodeSelected)]
    return planner, policy, depths


def test_extends_forward_on_success():
    hierarchy = RepetitionAction("rep", Increment("inc"), at_least(10))
    planner, _, depths = run(hierarchy, 50, until_solved=True)
    tree = planner.tree
    assert tree.solved and planner.iteration == 10
    assert depths == list(range(10))
    assert tree.solution() == list(range(11))  # a single chain, no detours


def test_climbs_back_further_after_each_failure():
    # extending from x == 3 always fails: the planner is stuck at depth 3
    stuck = Increment("inc", ok=lambda s, t, rng: s.scalar("x") != 3)
    _, _, depths = run(RepetitionAction("rep", stuck, NEVER, max_repeats=100), 18)
    # Traced by hand (f = failures so far; after the f-th failure restart f − 1 edges
    # above the failing state, which always has depth 3):
    #   0 1 2 | 3 fail f1 -> retry 3 | 3 fail f2 -> depth 2 | 2 -> new x=3 | 3 fail f3 -> depth 1
    #   1 2 3 fail f4 -> depth 0 | 0 1 2 3 fail f5 -> root (clamped) | 0 1 2 3
    assert depths == [0, 1, 2, 3, 3, 2, 3, 1, 2, 3, 0, 1, 2, 3, 0, 1, 2, 3]


def test_failures_reset_when_a_new_depth_is_reached():
    tries = {"from3": 0}

    def rule(source, target, rng):
        x = source.scalar("x")
        if x == 3:  # stuck at depth 3 for three attempts, then through
            tries["from3"] += 1
            return tries["from3"] > 3
        return x != 6  # stuck for good at depth 6

    planner, policy, depths = run(
        RepetitionAction("rep", Increment("inc", ok=rule), NEVER, max_repeats=100), 17
    )
    # 0 1 2 | 3 f1 | 3 f2 -> 2 | 2 | 3 f3 -> 1 | 1 2 | 3 succeeds: depth 4 is new, f := 0
    # 4 5 | 6 f1 -> retry 6 (not 3 edges up, as f = 4 would give) | 6 f2 -> 5 | 5 | 6 f3 -> 4
    assert depths == [0, 1, 2, 3, 3, 2, 3, 1, 2, 3, 4, 5, 6, 6, 5, 6, 4]
    assert policy.failures == 3 and policy.best_depth == 6
    assert x_of(planner.tree[policy.current].state) == 5  # the 17th step extended depth 4


def test_dead_end_counts_as_a_failure():
    # x = 3 is a dead end (the repetition allows three steps and never succeeds)
    _, _, depths = run(RepetitionAction("rep", Increment("inc"), NEVER, max_repeats=3), 7)
    # 0 1 2 -> dead end f1: retry 2 -> dead end f2: depth 1 -> new x=2 -> dead end f3:
    # two edges above it -> root
    assert depths == [0, 1, 2, 2, 1, 2, 0]


def test_node_stats_mark_the_current_state():
    planner, policy, _ = run(RepetitionAction("rep", Increment("inc"), at_least(100)), 5)
    cur = policy.current
    assert policy.node_stats(cur) == {"current": 1.0, "failures": 0.0}
    assert all(policy.node_stats(i)["current"] == 0.0 for i in range(len(planner.tree)) if i != cur)
    sel = policy.select(planner.tree, 6)
    assert sel.node_id == cur and sel.rule == "backtrack"
    (cand,) = sel.candidates
    assert cand.chosen and cand.node_id == cur and cand.weights["depth"] == 5.0


@pytest.mark.parametrize("max_repeats", [1, 2])
def test_after_a_checkpoint_backtracking_never_climbs_above_it(max_repeats):
    from hcsp.actions.general import CheckpointAction, SequenceAction

    hierarchy = SequenceAction(
        "t",
        [CheckpointAction("cp", Increment("a")),
         RepetitionAction("rep", Increment("inc"), NEVER, max_repeats=max_repeats)],
    )
    planner = Planner(hierarchy, start(), BacktrackingPolicy(), seed=0)
    res = planner.run(budget=100)
    # after the checkpoint only node 1's chain can grow; it dead-ends, but node 1
    # (and its non-dead-end descendants) stay expandable -- so never exhausted
    assert res.stopped_by == "budget"
    assert all(planner.tree[i].parent != 0 for i in range(2, len(planner.tree)))
