"""The trajectory tree: path_to, subtree, edges_by_status, solution, node flags."""

from __future__ import annotations

from itertools import pairwise

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from hcsp.core.action import Option
from hcsp.core.state import State
from hcsp.core.trajectory import Trajectory
from hcsp.core.tree import EdgeStatus, TrajectoryTree
from tests.toy import Increment

OK, FAIL = EdgeStatus.SUCCEEDED, EdgeStatus.FAILED
OPT = (Option(Increment("inc"), (), ("inc",)),)


def s(x: float) -> State:
    return State({"x": [x]})


def build() -> TrajectoryTree:
    """A hand-made tree (ids in creation order)::

        0 ─┬─ 1 ─┬─ 3 (failed)
           │     └─ 4 ── 6 (goal)
           ├─ 2 (failed)
           └─ 5 (dead end: succeeded, no options)
    """
    t = TrajectoryTree(s(0), options=OPT, is_goal=False)
    t.add_child(0, state=s(1), status=OK, options=OPT, trajectory=Trajectory("x", [0.0, 1.0]))
    t.add_child(0, state=s(-1), status=FAIL, reason="blocked")
    t.add_child(1, state=s(-1), status=FAIL, reason="blocked")
    t.add_child(1, state=s(2), status=OK, options=OPT)
    t.add_child(0, state=s(5), status=OK)
    t.add_child(4, state=s(3), status=OK, is_goal=True)
    return t


def test_ids_depths_and_children():
    t = build()
    assert [n.id for n in t] == list(range(7)) and len(t) == 7
    assert [n.depth for n in t] == [0, 1, 1, 2, 2, 1, 3]
    assert [n.parent for n in t] == [None, 0, 0, 1, 1, 0, 4]
    assert t.root.children == [1, 2, 5]
    assert t[1].children == [3, 4]
    assert t[6].children == []


def test_path_to():
    t = build()
    assert t.path_to(0) == [0]
    assert t.path_to(6) == [0, 1, 4, 6]
    assert t.path_to(3) == [0, 1, 3]
    assert t.path_to(5) == [0, 5]


def test_subtree():
    t = build()
    assert sorted(t.subtree(0)) == list(range(7))
    assert sorted(t.subtree(1)) == [1, 3, 4, 6]
    assert sorted(t.subtree(4)) == [4, 6]
    assert t.subtree(2) == [2]


def test_edges_by_status_and_failed_count():
    t = build()
    # 6 edges (the root has none): 2 failed, 4 succeeded, none pending
    assert t.edges_by_status() == {EdgeStatus.SUCCEEDED: 4, EdgeStatus.FAILED: 2,
                                   EdgeStatus.PENDING: 0}
    assert t.failed_count == 2


def test_solution_is_the_first_goal_found():
    t = build()
    assert t.solved and t.goal_ids == [6]
    assert t.solution() == [0, 1, 4, 6]
    t.add_child(0, state=s(9), status=OK, is_goal=True)  # a second, shorter goal later
    assert t.goal_ids == [6, 7]
    assert t.solution() == [0, 1, 4, 6]


def test_unsolved_and_root_goal():
    t = TrajectoryTree(s(0), options=OPT, is_goal=False)
    assert not t.solved and t.solution() == []
    g = TrajectoryTree(s(0), options=OPT, is_goal=True)
    assert g.solved and g.solution() == [0]
    assert not g.root.expandable  # a goal is not grown further


def test_node_flags():
    t = build()
    assert t[0].expandable and t[1].expandable and t[4].expandable
    assert not t[2].expandable and t[2].failed and t[2].reason == "blocked"
    assert t[5].dead_end and not t[5].expandable and not t[5].failed
    assert t[6].is_goal and not t[6].expandable and not t[6].dead_end
    assert not t[3].dead_end  # failed, not a dead end
    t[1].locked = True
    assert not t[1].expandable


def test_max_depth():
    t = build()
    assert t.max_depth() == 3
    u = TrajectoryTree(s(0), options=OPT, is_goal=False)
    u.add_child(0, state=s(1), status=FAIL)
    assert u.max_depth() == 0
    assert u.max_depth(succeeded_only=False) == 1


def test_signature_compares_trees():
    a, b = build(), build()
    assert a.signature() == b.signature()
    b[3].reason = "other reason"
    assert a.signature() != b.signature()
    c = build()
    c.add_child(0, state=s(1e-9), status=OK)
    d = build()
    d.add_child(0, state=s(2e-9), status=OK)
    assert c.signature() != d.signature()


@settings(max_examples=100, deadline=None)
@given(st.lists(st.tuples(st.integers(0, 10**6), st.booleans()), min_size=1, max_size=40))
def test_random_tree_invariants(spec):
    """For random trees: path_to ends where it starts from the root through parents,
    subtrees partition over the children, and status counts add up."""
    t = TrajectoryTree(s(0), options=OPT, is_goal=False)
    for pick, ok in spec:
        succeeded = [n.id for n in t if not n.failed]
        parent = succeeded[pick % len(succeeded)]
        t.add_child(parent, state=s(len(t)), status=OK if ok else FAIL, options=OPT)
    for node in t:
        path = t.path_to(node.id)
        assert path[0] == 0 and path[-1] == node.id
        assert len(path) == node.depth + 1
        assert all(t[b].parent == a for a, b in pairwise(path))
        sub = t.subtree(node.id)
        assert len(sub) == len(set(sub))
        expected = {node.id}.union(*[set(t.subtree(c)) for c in node.children])
        assert set(sub) == expected
        assert all(node.id in t.path_to(i) for i in sub)
    counts = t.edges_by_status()
    assert sum(counts.values()) == len(t) - 1
    assert counts[FAIL] == t.failed_count == sum(not ok for _, ok in spec)


def test_add_child_to_unknown_parent_raises():
    t = TrajectoryTree(s(0), options=OPT, is_goal=False)
    with pytest.raises(IndexError):
        t.add_child(5, state=s(1), status=OK)


def test_rewind_takes_back_nodes_but_keeps_a_replaced_trajectory() -> None:
    t = build()
    before = t.signature()
    mark = t.mark()
    t[1].times_selected += 2
    t[4].locked = True
    t.add_child(1, state=s(7), status=FAIL, reason="late")
    t.add_child(6, state=s(8), status=OK, is_goal=True)
    shorter = Trajectory("x", [0.0, 0.5])
    t[1].trajectory = shorter  # a deferred shortening landing meanwhile
    t.rewind(mark)
    assert t.signature() == before and len(t) == 7
    assert t[1].children == [3, 4] and t[6].children == []
    assert t[1].times_selected == 0 and not t[4].locked
    assert t.goal_ids == [6] and t.failed_count == 2
    assert t[1].trajectory is shorter
