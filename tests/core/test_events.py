"""Typed events: the planner's only output, in causal order with matching ids."""

from __future__ import annotations

import pytest

from hcsp.actions.general import CheckpointAction, RepetitionAction, SequenceAction
from hcsp.core.events import (
    NodeAdded,
    NodeSelected,
    NodesLocked,
    SearchExhausted,
    SearchStarted,
    SolutionFound,
    StepFinished,
)
from hcsp.core.search import Planner
from hcsp.policies import make_policy
from tests.toy import (
    AlwaysFail,
    FixedPolicy,
    Increment,
    Recorder,
    at_least,
    deepest_expandable,
    start,
)


def counter_to(n: int) -> RepetitionAction:
    return RepetitionAction("count", Increment("inc"), at_least(n))


def test_event_sequence_of_a_three_step_solve():
    rec = Recorder()
    planner = Planner(counter_to(3), start(), FixedPolicy(deepest_expandable), observers=[rec])
    assert rec.events == []  # nothing before the first step
    planner.run()
    assert rec.kinds() == [
        "SearchStarted",
        "NodeSelected", "NodeAdded", "StepFinished",
        "NodeSelected", "NodeAdded", "StepFinished",
        "NodeSelected", "NodeAdded", "SolutionFound", "StepFinished",
    ]
    (started,) = rec.of(SearchStarted)
    assert started.tree is planner.tree
    selected, added, finished = rec.of(NodeSelected), rec.of(NodeAdded), rec.of(StepFinished)
    assert [e.iteration for e in selected] == [1, 2, 3]
    assert [e.iteration for e in added] == [1, 2, 3]
    assert [e.iteration for e in finished] == [1, 2, 3]
    # greedy: each step grows the node the previous step added
    assert [e.selection.node_id for e in selected] == [0, 1, 2]
    assert [e.node.id for e in added] == [1, 2, 3]
    assert all(e.node is planner.tree[e.node.id] for e in added)
    assert [e.node.parent for e in added] == [0, 1, 2]
    (sol,) = rec.of(SolutionFound)
    assert (sol.iteration, sol.goal_id, sol.path) == (3, 3, (0, 1, 2, 3))
    assert all(e.elapsed_s >= 0.0 for e in finished)
    assert sum(e.elapsed_s for e in finished) == pytest.approx(planner.planning_time_s)


def test_search_started_once_and_solution_announced_once():
    rec = Recorder()
    planner = Planner(counter_to(1), start(), FixedPolicy(), observers=[rec])
    planner.run(budget=5, until_solved=False)  # every child of the root is a goal
    assert len(planner.tree.goal_ids) == 5
    assert len(rec.of(SearchStarted)) == 1
    (sol,) = rec.of(SolutionFound)
    assert sol.goal_id == 1 and sol.iteration == 1


def test_failed_edge_event_carries_the_outcome():
    rec = Recorder()
    planner = Planner(
        SequenceAction("t", [AlwaysFail("wall", "hit")]), start(), FixedPolicy(), observers=[rec]
    )
    planner.step()
    (added,) = rec.of(NodeAdded)
    assert added.node.failed and added.node.reason == "hit" and added.node.id == 1


def test_subscribe_and_several_observers_see_the_same_events():
    a, b = Recorder(), Recorder()
    planner = Planner(counter_to(2), start(), FixedPolicy(deepest_expandable), observers=[a])
    planner.subscribe(b)
    planner.run()
    assert a.events == b.events and len(a.events) > 0


def test_exhausted_event():
    from tests.toy import DeadEnd

    rec = Recorder()
    planner = Planner(DeadEnd("d"), start(), FixedPolicy(), observers=[rec])
    planner.step()
    (ex,) = rec.of(SearchExhausted)
    assert ex.iteration == 1
    assert rec.kinds()[-1] == "StepFinished"


@pytest.mark.parametrize("policy", ["random", "normalized", "backtracking", "mcts"])
def test_nodes_locked_follows_the_node_that_completed_the_checkpoint(policy):
    rec = Recorder()
    hierarchy = SequenceAction(
        "task", [CheckpointAction("cp", Increment("a")), counter_to(10)]
    )
    planner = Planner(hierarchy, start(), make_policy(policy), seed=0, observers=[rec])
    planner.step()
    kinds = rec.kinds()
    assert kinds == ["SearchStarted", "NodeSelected", "NodeAdded", "NodesLocked", "StepFinished"]
    (locked,) = rec.of(NodesLocked)
    (added,) = rec.of(NodeAdded)
    # an observer learns of the node before it is told a checkpoint completed there
    assert locked.at_node == added.node.id == 1
    assert locked.checkpoint == "cp" and locked.iteration == 1
    assert locked.node_ids == (0,)
