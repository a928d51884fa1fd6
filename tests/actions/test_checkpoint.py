"""§3.1.4 Checkpoint: once the child reaches its goal set, that portion of the plan is locked."""

from __future__ import annotations

import pytest

from hcsp.actions.general import CheckpointAction, RepetitionAction, SequenceAction
from hcsp.core.events import NodeAdded, NodeSelected, NodesLocked
from hcsp.core.search import Planner
from hcsp.policies import make_policy
from tests.toy import FixedPolicy, Increment, Recorder, UniformSet, at_least, start, x_of

POLICIES = ["random", "normalized", "backtracking", "mcts"]


def picky_then_count() -> SequenceAction:
    """Checkpoint(a1; a2) then count to 5.

    a1 always works; a2 samples x ~ U[0, 1] and works only above 0.8, so the
    checkpoint's region grows a bushy tree (with red children) before it completes.
    """
    inside = SequenceAction(
        "inside",
        [
            UniformSet("a1", lo=0.0, hi=1.0),
            UniformSet("a2", lo=0.0, hi=1.0, ok=lambda s, t, rng: t.scalar("x") > 0.8),
        ],
    )
    return SequenceAction(
        "task",
        [
            CheckpointAction("cp", inside),
            RepetitionAction("count", Increment("inc"), at_least(5.0)),
        ],
    )


class Watcher:
    """Checks, while the search runs, that nothing outside the kept subtree is touched."""

    def __init__(self, planner: Planner) -> None:
        self.planner = planner
        self.lock: NodesLocked | None = None
        self.locked_expected: set[int] = set()
        self.selected_after: list[int] = []
        self.added_after: list[int] = []

    def __call__(self, event) -> None:
        tree = self.planner.tree
        if isinstance(event, NodesLocked):
            assert self.lock is None, "the checkpoint completes only once"
            self.lock = event
            # the region: the entry node's subtree (the root) minus the completing node's
            keep = set(tree.subtree(event.at_node))
            self.locked_expected = set(tree.subtree(0)) - keep
        elif self.lock is not None and isinstance(event, NodeSelected):
            self.selected_after.append(event.selection.node_id)
        elif self.lock is not None and isinstance(event, NodeAdded):
            self.added_after.append(event.node.id)


@pytest.mark.parametrize("policy", POLICIES)
def test_checkpoint_locks_the_finished_portion(policy):
    planner = Planner(picky_then_count(), start(), make_policy(policy), seed=2)
    watch = Watcher(planner)
    planner.subscribe(watch)
    res = planner.run(budget=3000)
    assert res.solved
    tree = planner.tree
    lock = watch.lock
    assert lock is not None and lock.checkpoint == "cp"
    n = lock.at_node
    node = tree[n]
    assert node.action_path == ("task", "cp", "inside", "a2") and x_of(node.state) > 0.8
    assert len(lock.node_ids) > 1  # the region held more than the root
    assert set(lock.node_ids) == watch.locked_expected
    kept = set(tree.subtree(n))
    for i in lock.node_ids:
        assert tree[i].locked and not tree[i].expandable
    # nothing outside n's subtree is ever selected or grown again ...
    assert watch.selected_after and set(watch.selected_after) <= kept
    assert all(tree[i].parent in kept for i in watch.added_after)
    # ... and nothing inside it is locked
    assert not any(tree[i].locked for i in kept)
    # the solution runs through n
    assert n in tree.solution()


@pytest.mark.parametrize("policy", POLICIES)
def test_locked_nodes_are_never_selected_even_under_pressure(policy):
    # After the lock the only growable region is a chain that can stall: the
    # policy must keep choosing inside it, never fall back to locked nodes.
    hierarchy = SequenceAction(
        "task",
        [
            CheckpointAction("cp", UniformSet("pick", lo=0.0, hi=1.0)),
            RepetitionAction(
                "count",
                Increment("inc", ok=lambda s, t, rng: rng.random() < 0.2),
                at_least(1e9),
                max_repeats=10**6,
            ),
        ],
    )
    rec = Recorder()
    planner = Planner(hierarchy, start(), make_policy(policy), seed=0, observers=[rec])
    planner.run(budget=200, until_solved=False)
    (lock,) = rec.of(NodesLocked)
    assert lock.at_node == 1 and lock.node_ids == (0,)
    kept = set(planner.tree.subtree(1))
    selected = [e.selection.node_id for e in rec.of(NodeSelected) if e.iteration > 1]
    assert len(selected) == 199 and set(selected) <= kept
    assert planner.tree.root.children == [1]


def test_checkpoint_later_in_a_sequence_locks_only_its_own_region():
    # Sequence(a, Checkpoint(b), c): the checkpoint is entered at each node a
    # produces; completing it below one entry locks that entry's subtree only.
    hierarchy = SequenceAction(
        "task",
        [
            UniformSet("a", lo=0.0, hi=1.0),
            CheckpointAction("cp", UniformSet("b", lo=0.0, hi=1.0)),
            RepetitionAction("count", Increment("c"), at_least(1e9), max_repeats=10**6),
        ],
    )
    rec = Recorder()
    # grow the root three times (nodes 1-3 enter the checkpoint), then node 1
    # (node 4 completes the checkpoint entered at 1), then node 2 (node 5)
    order = iter([0, 0, 0, 1, 2])
    planner = Planner(hierarchy, start(), FixedPolicy(lambda tree: next(order)), observers=[rec])
    for _ in range(5):
        planner.step()
    tree = planner.tree
    locks = rec.of(NodesLocked)
    assert [(e.at_node, e.node_ids) for e in locks] == [(4, (1,)), (5, (2,))]
    assert tree[1].locked and tree[2].locked
    assert not tree.root.locked and not tree[3].locked
    assert tree.root.expandable and tree[3].expandable  # other entries can still grow
    assert [o.primitive.name for o in tree[4].options] == ["c"]
    assert tree[4].expandable and tree[5].expandable


def test_two_checkpoints_lock_in_turn():
    hierarchy = SequenceAction(
        "task",
        [
            CheckpointAction("first", Increment("a")),
            CheckpointAction("second", Increment("b")),
            RepetitionAction("count", Increment("c"), at_least(1e9), max_repeats=10**6),
        ],
    )
    rec = Recorder()
    planner = Planner(hierarchy, start(), make_policy("random"), seed=0, observers=[rec])
    planner.run(budget=30, until_solved=False)
    locks = rec.of(NodesLocked)
    assert [(e.checkpoint, e.at_node, e.node_ids) for e in locks] == [
        ("first", 1, (0,)),
        ("second", 2, (1,)),
    ]
    tree = planner.tree
    assert tree.root.children == [1] and tree[1].children == [2]
    assert all(tree[i].parent not in (0, 1) for i in range(3, len(tree)))


def test_policies_forget_locked_nodes():
    # the weighted policies drop locked nodes from their candidates
    for name in ["random", "normalized"]:
        policy = make_policy(name)
        planner = Planner(picky_then_count(), start(), policy, seed=1)
        rec = Recorder()
        planner.subscribe(rec)
        planner.run(budget=3000)
        (lock,) = rec.of(NodesLocked)
        for i in lock.node_ids:
            assert policy.node_stats(i) == {}
