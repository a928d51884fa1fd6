"""§6.1 traversal policies: hand-computed costs, the stated limits, §6.1.2 by simulation."""

from __future__ import annotations

import math

import numpy as np
import pytest

from hcsp.core.state import State
from hcsp.core.trajectory import Trajectory
from hcsp.core.tree import EdgeStatus, TrajectoryTree
from hcsp.execution import Conservative, Executor, Greedy, MinExpectedTraversals
from hcsp.execution.traversal import (
    TreeShape,
    average_branching,
    choose_target,
    expected_to_goal,
    next_hop,
    tree_distance,
)


def _tree(parents: list[int], *, failed: set[int] = frozenset(), goal: set[int] = frozenset(),
          duration: float = 1.0) -> TrajectoryTree:
    """A tree of unit-duration edges: node i+1's parent is parents[i]."""
    tree = TrajectoryTree(State({"x": [0.0]}), options=(), is_goal=False)
    for i, p in enumerate(parents, start=1):
        bad = i in failed
        tree.add_child(p, state=State({"x": [float(i)]}),
                       status=EdgeStatus.FAILED if bad else EdgeStatus.SUCCEEDED,
                       trajectory=None if bad else Trajectory("x", [[0.0], [1.0]],
                                                              duration_s=duration),
                       is_goal=i in goal)
    return tree


def test_expected_cost_by_hand() -> None:
    # q = 1/2, L = 4, d = 2: j=0: 1/2 (2 + 4) = 3; j=1: 1/4 (1 + 3) = 1; q^2 (4 - 2) = 1/2
    assert expected_to_goal(2, 2.0, levels=4) == pytest.approx(4.5)
    assert expected_to_goal(0, 2.0, levels=4) == 4.0
    # b = 1: only the node itself matters; b = inf: only the root
    assert expected_to_goal(3, 1.0, levels=5) == 2.0
    assert expected_to_goal(3, math.inf, levels=5) == 8.0
    with pytest.raises(ValueError, match="b must be >= 1"):
        expected_to_goal(1, 0.5, levels=3)


@pytest.mark.parametrize("b", [1.0, 1.1, 1.3, 2.0, 5.0])
def test_a_step_deeper_changes_the_cost_by_one_minus_twice_q_to_the_depth(b: float) -> None:
    q = 1.0 / b
    for d in range(6):
        diff = expected_to_goal(d + 1, b, levels=8) - expected_to_goal(d, b, levels=8)
        assert diff == pytest.approx(1.0 - 2.0 * q ** (d + 1))


def test_distances_and_hops() -> None:
    #      0
    #     / \
    #    1   2
    #    |   |
    #    3   4
    shape = TreeShape.of(_tree([0, 0, 1, 2]))
    assert tree_distance(shape, 3, 4) == 4 and tree_distance(shape, 3, 1) == 1
    assert next_hop(shape, 3, 4) == 1 and next_hop(shape, 0, 4) == 2 and next_hop(shape, 2, 2) == 2
    assert average_branching(shape) == pytest.approx((2 + 1 + 1) / 3)


def test_the_limits_b1_greedy_and_large_b_conservative() -> None:
    # a chain 0-1-2-3 and a side branch 0-4
    shape = TreeShape.of(_tree([0, 1, 2, 0]))
    assert choose_target(shape, 0, b=1.0) == 3 == Greedy().target(shape, 0)
    for b in (2.0, 10.0, math.inf):
        assert choose_target(shape, 0, b=b) == 0 == Conservative().target(shape, 0)
    # b a little above 1 goes down part of the way: q^(d+1) > 1/2 for d + 1 <= 2 at b = 1.3
    long_chain = TreeShape.of(_tree([0, 1, 2, 3, 4, 5, 6]))
    assert choose_target(long_chain, 0, b=1.3) == 2
    # the printed |c - s| with weight 1 never leaves the node before a solution exists
    assert choose_target(long_chain, 0, b=1.0, lam=1.0) in (0, 7)
    assert choose_target(long_chain, 0, b=1.1, lam=1.0) == 0


def test_failed_edges_are_never_targets_or_walked() -> None:
    tree = _tree([0, 1, 2, 3], failed={4})  # node 4 is a failed sample below node 3
    shape = TreeShape.of(tree)
    assert choose_target(shape, 0, b=1.0) == 3
    ex = Executor(tree, Greedy())
    ex.advance(100.0)
    assert ex.at == 3 and [(m.a, m.b) for m in ex.moves] == [(0, 1), (1, 2), (2, 3)]


def _chains(k: int, n: int, rng: np.random.Generator):
    """Grow k + 1 chains of length n from the root in a random interleaving; yield after
    each node (the planner's iterations); return the tree."""
    tree = TrajectoryTree(State({"x": [0.0]}), options=(), is_goal=False)
    ends = [0] * (k + 1)
    order = rng.permutation(np.repeat(np.arange(k + 1), n))
    for branch in order:
        node = tree.add_child(ends[branch], state=State({"x": [float(len(tree))]}),
                              status=EdgeStatus.SUCCEEDED,
                              trajectory=Trajectory("x", [[0.0], [1.0]], duration_s=1.0))
        ends[branch] = node.id
        yield tree, ends


@pytest.mark.parametrize("k, n", [(1, 3), (2, 4), (3, 2)])
def test_greedy_expected_traversals_match_section_6_1_2(k: int, n: int) -> None:
    """k competing paths of length n when the solution (n + 1 edges) appears: greedy needs
    k/(k+1)(2n+1) + 1/(k+1) traversals in expectation."""
    rng = np.random.default_rng(12)
    counts = []
    for _ in range(3000):
        executor = None
        for tree, chain_ends in _chains(k, n, rng):
            if executor is None:
                executor = Executor(tree, Greedy())
            executor.advance(10.0)  # planning slow enough for the robot to keep up
            ends = chain_ends
        solution = ends[int(rng.integers(k + 1))]
        tree.add_child(solution, state=State({"x": [-1.0]}), status=EdgeStatus.SUCCEEDED,
                       trajectory=Trajectory("x", [[0.0], [1.0]], duration_s=1.0), is_goal=True)
        t0 = executor.clock
        executor.finish()
        counts.append(executor.traversals_since(t0))
    expected = k / (k + 1) * (2 * n + 1) + 1 / (k + 1)
    se = np.std(counts) / math.sqrt(len(counts))
    assert abs(np.mean(counts) - expected) < 4 * se + 1e-9, (np.mean(counts), expected)
    assert set(counts) <= {1, 2 * n + 1}


@pytest.mark.parametrize("policy", [Conservative(), Greedy(), MinExpectedTraversals(1.1),
                                    MinExpectedTraversals(None)])
def test_the_executed_path_is_a_walk_on_succeeded_edges(policy) -> None:
    rng = np.random.default_rng(3)
    tree = TrajectoryTree(State({"x": [0.0]}), options=(), is_goal=False)
    ex = Executor(tree, policy)
    for i in range(120):
        parent = int(rng.integers(len(tree)))
        while tree[parent].failed:
            parent = int(rng.integers(len(tree)))
        ok = rng.random() < 0.7
        tree.add_child(parent, state=State({"x": [float(i)]}),
                       status=EdgeStatus.SUCCEEDED if ok else EdgeStatus.FAILED,
                       trajectory=Trajectory("x", [[0.0], [1.0]], duration_s=float(
                           rng.uniform(0.2, 2.0))) if ok else None)
        ex.advance(float(rng.uniform(0.0, 1.5)))
    goal = max((n for n in tree if not n.failed), key=lambda n: n.depth)
    goal.is_goal = True
    tree.goal_ids.append(goal.id)
    ex.finish()
    position = 0
    for m in ex.moves:
        assert m.a == position
        assert tree[m.b].parent == m.a or tree[m.a].parent == m.b  # neighbours
        assert not tree[m.a].failed and not tree[m.b].failed
        position = m.b
    assert position == goal.id
    times = [m.t for m in ex.moves]
    assert times == sorted(times)
    if isinstance(policy, MinExpectedTraversals) and policy.b is None:
        assert policy.b_used and min(policy.b_used) >= 1.0


def test_interleaved_gate_runs_share_one_clock() -> None:
    """On gates_3 (unit-duration moves): conservative executes the whole solution after
    planning; greedy is never worse than walking back to the root and down again."""
    from pathlib import Path

    from hcsp.execution.interleave import run_interleaved
    from hcsp.scene import load_scene

    scene = load_scene(Path(__file__).resolve().parents[2] / "scenes" / "gates_3.yaml")
    runs = {p.name: run_interleaved(scene, p, seed=5, iteration_time_s=0.5)
            for p in (Conservative(), Greedy(), MinExpectedTraversals(None))}
    for run in runs.values():
        assert run.solved
        assert run.iterations == runs["conservative"].iterations  # planning ignores the robot
        assert run.planning_s == pytest.approx(0.5 * run.iterations)
    solution_edges = 3  # one move per wall, 1 s each
    assert runs["conservative"].execution_after_s == pytest.approx(solution_edges)
    assert not [m for m in runs["conservative"].moves if m.t < runs["conservative"].planning_s]
    greedy = runs["greedy"]
    assert greedy.execution_after_s <= 2 * solution_edges + 1e-9
