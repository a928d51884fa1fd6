"""Replaying the executor over a finished planning run equals riding along it."""

from __future__ import annotations

from pathlib import Path

import pytest

from hcsp.core.state import State
from hcsp.core.trajectory import Trajectory
from hcsp.core.tree import EdgeStatus, TrajectoryTree
from hcsp.execution import Conservative, Greedy, MinExpectedTraversals
from hcsp.execution.interleave import run_interleaved
from hcsp.execution.trace import PlanningTrace, record_trace, replay
from hcsp.scene import load_scene

GATES = Path(__file__).resolve().parents[2] / "scenes" / "gates_3.yaml"


def _tree(created: list[int]) -> TrajectoryTree:
    """A chain whose node i + 1 was created at iteration created[i] (unit-time edges)."""
    tree = TrajectoryTree(State({"x": [0.0]}), options=(), is_goal=False)
    for i, it in enumerate(created):
        tree.add_child(i, state=State({"x": [float(i + 1)]}), status=EdgeStatus.SUCCEEDED,
                       trajectory=Trajectory("x", [[0.0], [1.0]], duration_s=1.0),
                       iteration=it, is_goal=i == len(created) - 1)
    return tree


def test_the_robot_knows_the_nodes_created_before_each_iteration() -> None:
    # iteration 2 added nothing (an exhausted step, say); iteration 4 the goal
    trace = PlanningTrace(_tree([1, 3, 4]), (1.0, 1.0, 1.0, 1.0), True, "solved")
    assert trace.known_before().tolist() == [1, 2, 2, 3]
    run = replay(trace, Greedy())
    # iteration i's node is walked to in iteration i + 1: node 1 during 2 (t 1..2),
    # node 2 during 4 (t 3..4); planning ends at t = 4; node 3 is walked after
    assert [(m.b, m.t) for m in run.moves] == [(1, 2.0), (2, 4.0), (3, 5.0)]
    assert run.planning_s == 4.0 and run.execution_after_s == 1.0
    assert replay(trace, Greedy(), iteration_time_s=10.0).planning_s == 40.0
    assert replay(trace, Conservative()).execution_after_s == 3.0


def test_an_unsolved_trace_has_no_execution_after_planning() -> None:
    tree = _tree([1, 2])
    tree.goal_ids.clear()
    run = replay(PlanningTrace(tree, (0.5, 0.5), False, "budget"), Greedy())
    assert not run.solved and run.execution_after_s is None and run.traversals_after == 0


@pytest.mark.parametrize("make", [Conservative, Greedy, lambda: MinExpectedTraversals(None),
                                  lambda: MinExpectedTraversals(1.2)])
@pytest.mark.parametrize("seed", [5, 11])
def test_replay_equals_run_interleaved_on_gates(make, seed: int) -> None:
    scene = load_scene(GATES)
    trace = record_trace(scene, seed=seed)
    for dt in (0.3, 1.7):
        live = run_interleaved(scene, make(), seed=seed, iteration_time_s=dt)
        assert replay(trace, make(), iteration_time_s=dt) == live
    assert trace.solved and trace.planning_s == pytest.approx(sum(trace.iteration_s))
    # measured durations: the replay's clock is the trace's own planning time
    assert replay(trace, make()).planning_s == pytest.approx(trace.planning_s)
