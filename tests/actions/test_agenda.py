"""Agenda resolution: a tree node is (state, remaining work in the hierarchy)."""

from __future__ import annotations

from hcsp.actions.general import (
    CheckpointAction,
    ParallelAction,
    RepetitionAction,
    SequenceAction,
)
from hcsp.core.action import (
    CheckpointReached,
    ExpansionContext,
    describe,
    find_action,
    resolve_after,
    resolve_root,
)
from tests.toy import Increment, at_least, start

CTX = ExpansionContext(node_id=0, iteration=0)


def hierarchy():
    a, b, c = Increment("a"), Increment("b"), Increment("c")
    return SequenceAction(
        "task",
        [
            ParallelAction("either", [a, SequenceAction("two", [b, c])]),
            CheckpointAction("cp", RepetitionAction("rep", Increment("d"), at_least(3))),
        ],
    )


def test_resolve_root_lists_each_first_primitive_with_its_path():
    res = resolve_root(hierarchy(), start(), CTX)
    assert not res.reaches_goal and res.events == ()
    assert [o.path for o in res.options] == [
        ("task", "either", "a"),
        ("task", "either", "two", "b"),
    ]


def test_resolve_after_walks_the_remaining_agenda():
    h = hierarchy()
    opt_a, opt_b = resolve_root(h, start(), CTX).options
    # after b, the inner sequence still owes c
    after_b = resolve_after(opt_b.agenda, start(1.0), ExpansionContext(1, 1))
    assert [o.path for o in after_b.options] == [("task", "either", "two", "c")]
    # after a, the parallel is done; the checkpoint is entered here (node 7) and
    # its repetition wants d while x < 3
    after_a = resolve_after(opt_a.agenda, start(1.0), ExpansionContext(7, 1))
    assert [o.path for o in after_a.options] == [("task", "cp", "rep", "d")]
    (opt_d,) = after_a.options
    # x reaches 3: the repetition, then the checkpoint (entered at 7), then the task end
    done = resolve_after(opt_d.agenda, start(3.0), ExpansionContext(9, 2))
    assert done.reaches_goal and done.options == ()
    assert done.events == (CheckpointReached("cp", 7),)
    # x = 2 < 3: one more d, no checkpoint yet
    more = resolve_after(opt_d.agenda, start(2.0), ExpansionContext(9, 2))
    assert not more.reaches_goal and more.events == ()
    assert [o.primitive.name for o in more.options] == ["d"]


def test_checkpoint_completed_on_entry_reports_its_entry():
    cp = CheckpointAction("cp", RepetitionAction("rep", Increment("d"), at_least(3)))
    res = resolve_root(cp, start(5.0), CTX)
    assert res.reaches_goal and res.events == (CheckpointReached("cp", 0),)


def test_walk_describe_find():
    h = hierarchy()
    names = [a.name for a in h.walk()]
    assert names == ["task", "either", "a", "two", "b", "c", "cp", "rep", "d"]
    assert find_action(h, "rep").type_name == "repetition"
    assert find_action(h, "missing") is None
    text = describe(h)
    assert text.splitlines()[0] == "sequence task"
    assert "      increment d" in text.splitlines()
    assert h.children()[0].name == "either" and not h.is_primitive
    assert find_action(h, "a").is_primitive and find_action(h, "a").children() == ()
