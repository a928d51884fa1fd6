"""The step-able planner (Alg. 1): one iteration per step, run loops, failures."""

from __future__ import annotations

import time

import numpy as np
import pytest

from hcsp.actions.general import Predicate, RepetitionAction, SequenceAction
from hcsp.core.action import (
    ActionError,
    ExpansionContext,
    MetaAction,
    PlanResult,
    PrimitiveAction,
    Sample,
)
from hcsp.core.search import Planner, expand_option, expansion_rng
from hcsp.core.tree import EdgeStatus
from hcsp.policies import make_policy
from hcsp.policies.simple import NormalizedPolicy, RandomPolicy
from tests.toy import (
    AlwaysFail,
    DeadEnd,
    FixedPolicy,
    Increment,
    NoSample,
    Raises,
    Recorder,
    UniformSet,
    at_least,
    deepest_expandable,
    start,
    x_of,
)

NEVER = Predicate("never", lambda s: False)


def counter_to(n: int, **kw) -> RepetitionAction:
    """Increment x by 1 until x >= n."""
    return RepetitionAction("count", Increment("inc", **kw), at_least(n))


# -- one step -------------------------------------------------------------------------


@pytest.mark.parametrize("policy", ["random", "normalized", "backtracking", "mcts"])
def test_step_does_exactly_one_iteration(policy):
    planner = Planner(counter_to(50), start(), make_policy(policy), seed=3)
    assert len(planner.tree) == 1 and planner.iteration == 0
    for i in range(1, 21):
        res = planner.step()
        assert planner.iteration == i == res.iteration
        assert len(planner.tree) == i + 1  # exactly one new node
        node = planner.tree[res.node_id]
        assert res.node_id == i and node.iteration == i
        assert node.parent == res.selection.node_id
        assert res.status is node.status is EdgeStatus.SUCCEEDED
        assert not res.exhausted and not res.solved


def test_step_counts_selection_on_the_parent():
    planner = Planner(counter_to(50), start(), FixedPolicy(), seed=0)
    for _ in range(4):
        planner.step()
    assert planner.tree.root.times_selected == 4
    assert planner.tree.root.children == [1, 2, 3, 4]
    assert all(planner.tree[i].times_selected == 0 for i in range(1, 5))


def test_new_node_records_state_action_path_and_trajectory():
    planner = Planner(counter_to(5), start(2.0), FixedPolicy(), seed=0)
    planner.step()
    node = planner.tree[1]
    assert x_of(node.state) == 3.0
    assert node.action_path == ("count", "inc")
    assert node.trajectory.waypoints.ravel().tolist() == [2.0, 3.0]
    assert node.depth == 1 and node.reason == "" and node.planning_time_s >= 0.0
    assert len(node.options) == 1 and node.options[0].primitive.name == "inc"


# -- run loops --------------------------------------------------------------------------


def test_run_until_solved_counts_to_three():
    planner = Planner(counter_to(3), start(), RandomPolicy(), seed=1)
    res = planner.run(budget=1000)
    assert res.solved and res.stopped_by == "solved"
    path = list(res.solution)
    assert path == planner.tree.solution()
    assert [x_of(planner.tree[i].state) for i in path] == [0.0, 1.0, 2.0, 3.0]
    assert res.iterations == planner.iteration >= 3
    assert res.planning_time_s == pytest.approx(planner.planning_time_s)


def test_run_budget_is_relative_and_can_ignore_solutions():
    planner = Planner(counter_to(2), start(), NormalizedPolicy(), seed=2)
    res = planner.run(budget=7, until_solved=False)
    assert res.stopped_by == "budget" and res.iterations == 7 and len(planner.tree) == 8
    res = planner.run(budget=5, until_solved=False)
    assert res.iterations == 12 and len(planner.tree) == 13
    res = planner.run(budget=0, until_solved=False)
    assert res.iterations == 12


def test_run_stops_at_budget_when_unsolved():
    planner = Planner(counter_to(10**6), start(), RandomPolicy(), seed=0)
    res = planner.run(budget=25)
    assert not res.solved and res.stopped_by == "budget" and res.iterations == 25
    assert res.solution == ()


def test_run_time_limit():
    planner = Planner(counter_to(10**9), start(), RandomPolicy(), seed=0)
    t0 = time.perf_counter()
    res = planner.run(time_limit=0.05, until_solved=False)
    elapsed = time.perf_counter() - t0
    assert res.stopped_by == "time_limit"
    assert elapsed >= 0.05
    assert elapsed < 5.0  # generous: the loop checks the clock every iteration
    assert res.iterations > 0


def test_run_without_any_stop_condition_is_refused():
    planner = Planner(counter_to(3), start(), RandomPolicy(), seed=0)
    with pytest.raises(ValueError):
        planner.run(until_solved=False)


def test_goal_at_the_root_needs_no_iteration():
    planner = Planner(counter_to(3), start(5.0), RandomPolicy(), seed=0)
    assert planner.tree.solved and planner.tree.root.is_goal
    res = planner.run(budget=10)
    assert res.solved and res.stopped_by == "solved" and res.iterations == 0
    assert res.solution == (0,)


# -- exhaustion ---------------------------------------------------------------------------


def test_dead_end_root_exhausts_at_once():
    planner = Planner(DeadEnd("nothing"), start(), RandomPolicy(), seed=0)
    assert planner.tree.root.dead_end
    rec = Recorder()
    planner.subscribe(rec)
    res = planner.step()
    assert res.exhausted and res.selection is None and res.node_id is None
    assert len(planner.tree) == 1
    assert rec.kinds() == ["SearchStarted", "SearchExhausted", "StepFinished"]
    run = planner.run(budget=10)
    assert run.stopped_by == "exhausted" and not run.solved


@pytest.mark.parametrize("policy", ["random", "normalized", "backtracking", "mcts"])
def test_exhausted_after_the_only_path_dead_ends(policy):
    # After the first step the hierarchy offers nothing (a dead end), and the
    # checkpoint around that step locks the root: no node can grow any more.
    from hcsp.actions.general import CheckpointAction

    hierarchy = SequenceAction(
        "task", [CheckpointAction("lock_first", Increment("first")), DeadEnd("stuck")]
    )
    planner = Planner(hierarchy, start(), make_policy(policy), seed=0)
    res = planner.run(budget=50)
    assert res.stopped_by == "exhausted" and not res.solved
    tree = planner.tree
    assert len(tree) == 2 and tree.root.locked and tree[1].dead_end
    assert res.iterations == 2  # one expansion, then one step that found nothing


# -- failures -----------------------------------------------------------------------------


def test_failed_edge_keeps_the_sample_and_reason():
    hierarchy = SequenceAction("task", [AlwaysFail("wall", reason="hits wall 1")])
    planner = Planner(hierarchy, start(), RandomPolicy(), seed=0)
    res = planner.run(budget=3)
    tree = planner.tree
    assert res.stopped_by == "budget" and tree.failed_count == 3
    for node in tree.nodes[1:]:
        assert node.failed and node.reason == "hits wall 1"
        assert x_of(node.state) == -1.0  # the sample that could not be reached
        assert node.trajectory is None and node.children == []
        assert node.action_path == ("task", "wall")
    assert tree.edges_by_status()[EdgeStatus.FAILED] == 3


def test_no_sample_fails_with_the_parent_state():
    planner = Planner(SequenceAction("t", [NoSample("ik")]), start(4.0), RandomPolicy(), seed=0)
    planner.step()
    node = planner.tree[1]
    assert node.failed and node.reason == "no IK solution"
    assert node.state == planner.tree.root.state


@pytest.mark.parametrize(
    ("where", "prefix"), [("plan", "planning raised"), ("sample", "sampling raised")]
)
def test_exception_becomes_a_failed_edge_and_search_goes_on(where, prefix):
    from hcsp.actions.general import ParallelAction

    boom = Raises("boom", where=where, exc=ValueError("IK server down"))
    hierarchy = ParallelAction("either", [boom, Increment("inc")])
    planner = Planner(hierarchy, start(), FixedPolicy(), seed=0)
    for _ in range(30):
        planner.step()  # never raises
    tree = planner.tree
    failed = [n for n in tree if n.failed]
    ok = [n for n in tree.nodes[1:] if not n.failed]
    assert failed and ok  # both branches were tried
    for n in failed:
        assert n.action_path == ("either", "boom")
        assert n.reason == f"{prefix} ValueError: IK server down"
    assert all(n.action_path == ("either", "inc") for n in ok)


def test_expand_option_reports_exceptions():
    from hcsp.core.action import Option

    opt = Option(Raises("r", where="plan", exc=KeyError("k")), (), ("r",))
    sample, result = expand_option(opt, start(), expansion_rng(0, 1), ExpansionContext(1, 1))
    assert sample.target is not None and not result.ok
    assert result.reason == "planning raised KeyError: 'k'"


def test_plan_may_snap_the_target():
    class Snap(PrimitiveAction):
        def sample(self, source, rng, ctx):
            return Sample(source.with_parts(x=[source.scalar("x") + 0.4]))

        def plan(self, source, target, rng, ctx):
            return PlanResult(True, None, reached=target.with_parts(x=[round(target.scalar("x"))]))

    hierarchy = RepetitionAction("rep", Snap("snap"), at_least(1.0))
    planner = Planner(hierarchy, start(0.8), FixedPolicy(), seed=0)
    planner.step()
    node = planner.tree[1]
    assert x_of(node.state) == 1.0  # 0.8 + 0.4 = 1.2 snapped to 1
    assert node.is_goal  # and the goal is tested on the reached state


def test_hierarchy_loop_without_primitive_is_an_action_error():
    class Empty(MetaAction):
        def begin(self, state, ctx):
            return 0

        def advance(self, data, state, ctx):
            from hcsp.core.action import Done

            return [Done()]

    looping = RepetitionAction("loop", Empty("empty"), NEVER, max_repeats=10**6)
    with pytest.raises(ActionError):
        Planner(looping, start(), RandomPolicy(), seed=0)
    # the same loop reached after a primitive fails that edge instead of raising
    planner = Planner(SequenceAction("t", [Increment("inc"), looping]), start(), RandomPolicy())
    planner.step()
    node = planner.tree[1]
    assert node.failed and "loop" in node.reason
    # a bounded loop without primitives is just a dead end
    bounded = SequenceAction(
        "t", [Increment("inc"), RepetitionAction("l", Empty("e"), NEVER, max_repeats=3)]
    )
    planner = Planner(bounded, start(), RandomPolicy())
    planner.step()
    assert planner.tree[1].dead_end


# -- determinism and plain-data expansions --------------------------------------------------


def _tree_after(seed: int, policy: str, steps: int = 40):
    hierarchy = RepetitionAction("rep", UniformSet("u", lo=0.0, hi=1.0), NEVER, max_repeats=50)
    planner = Planner(hierarchy, start(), make_policy(policy), seed=seed)
    planner.run(budget=steps, until_solved=False)
    return planner.tree


@pytest.mark.parametrize("policy", ["random", "normalized", "backtracking", "mcts"])
def test_same_seed_same_tree(policy):
    a, b = _tree_after(7, policy), _tree_after(7, policy)
    assert a.signature() == b.signature()
    c = _tree_after(8, policy)
    assert a.signature() != c.signature()


def test_expansion_is_a_function_of_seed_and_iteration():
    # Re-running one expansion from plain data (source state, option, seed,
    # iteration) gives the node the planner made.
    tree = _tree_after(11, "normalized", steps=30)
    for node in tree.nodes[1:]:
        parent = tree[node.parent]
        (option,) = parent.options
        ctx = ExpansionContext(node.id, node.iteration)
        sample, result = expand_option(option, parent.state, expansion_rng(11, node.iteration), ctx)
        assert result.ok and sample.target == node.state


def test_expansion_rng_streams_differ():
    a = expansion_rng(0, 1).random(4)
    assert np.array_equal(a, expansion_rng(0, 1).random(4))
    assert not np.array_equal(a, expansion_rng(0, 2).random(4))
    assert not np.array_equal(a, expansion_rng(1, 1).random(4))


def test_planner_never_prints(capsys):
    hierarchy = SequenceAction(
        "t", [Raises("r", where="sample"), AlwaysFail("f")]
    )
    for policy in ["random", "normalized", "backtracking", "mcts"]:
        Planner(counter_to(4), start(), make_policy(policy), seed=0).run(budget=100)
        Planner(hierarchy, start(), make_policy(policy), seed=0).run(budget=20)
    Planner(DeadEnd("d"), start(), RandomPolicy()).run(budget=3)
    out = capsys.readouterr()
    assert out.out == "" and out.err == ""


def test_greedy_policy_walks_straight_to_the_goal():
    planner = Planner(counter_to(6), start(), FixedPolicy(deepest_expandable), seed=0)
    res = planner.run(budget=100)
    assert res.iterations == 6 and len(planner.tree) == 7
    assert list(res.solution) == list(range(7))
