"""State and Trajectory: immutable plain data (thesis §2.1, §2.2)."""

from __future__ import annotations

import json
import os
import pickle
import subprocess
import sys

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from hcsp.core.state import Attachment, State
from hcsp.core.trajectory import Trajectory

# -- State ------------------------------------------------------------------------


def test_arrays_are_read_only_float64_copies():
    src = np.array([1.0, 2.0, 3.0])
    s = State({"arm": src, "x": [4]})
    assert s["arm"].dtype == np.float64 and s["x"].dtype == np.float64
    with pytest.raises(ValueError):
        s["arm"][0] = 9.0
    src[0] = 9.0  # the caller's array is not shared
    assert s["arm"].tolist() == [1.0, 2.0, 3.0]


def test_parts_mapping_cannot_be_assigned():
    s = State({"x": [1.0]})
    with pytest.raises(TypeError):
        s.parts["y"] = np.zeros(1)  # type: ignore[index]
    with pytest.raises(AttributeError):
        s.facts = frozenset({"F"})  # type: ignore[misc]


def test_read_only_input_of_another_dtype_is_converted():
    # A read-only int array must not be stored as is: parts are float64, and a
    # state built from ints must equal (and hash like) the same state from floats.
    ints = np.array([1, 2])
    ints.setflags(write=False)
    s = State({"x": ints})
    assert s["x"].dtype == np.float64
    floats = State({"x": [1.0, 2.0]})
    assert s == floats
    assert hash(s) == hash(floats)
    assert s.digest() == floats.digest()


def test_read_only_view_of_a_writable_array_is_not_aliased():
    base = np.zeros(2)
    view = base.view()
    view.setflags(write=False)  # read-only, but its memory can still change
    s = State({"x": view})
    base[0] = 5.0
    assert s["x"].tolist() == [0.0, 0.0]


def test_attachments_cannot_be_mutated_in_place():
    s = State({"x": [0.0]})
    with pytest.raises(TypeError):
        s.attachments["cup"] = Attachment("cup", "hand", np.eye(4))  # type: ignore[index]
    assert len(s.attachments) == 0


def test_with_parts_copies_changed_and_shares_untouched():
    s = State({"base": [0.0, 0.0, 0.0], "arm": [0.1, 0.2]}, facts={"On(A,T)"})
    t = s.with_parts(base=[1.0, 2.0, 0.5], gripper=[0.04])
    # the original is unchanged
    assert s["base"].tolist() == [0.0, 0.0, 0.0] and "gripper" not in s.parts
    assert t["base"].tolist() == [1.0, 2.0, 0.5] and t["gripper"].tolist() == [0.04]
    # untouched parts are the very same (read-only) arrays: §2.2 "retain the full state"
    assert t["arm"] is s["arm"]
    assert t.facts == s.facts


def test_with_facts_attach_detach_return_new_states():
    s = State({"x": [0.0]}, facts={"A", "B"})
    t = s.with_facts(add={"C"}, remove={"A"})
    assert s.facts == {"A", "B"} and t.facts == {"B", "C"}
    att = Attachment("cup", "hand", np.eye(4))
    held = s.attach(att)
    assert "cup" in held.attachments and "cup" not in s.attachments
    assert held.attachments["cup"] == att
    assert held.detach("cup") == s
    with pytest.raises(ValueError):
        att.T_link_obj[0, 0] = 2.0


def test_digest_is_independent_of_construction_order_and_input_type():
    a = State({"x": [1.5], "y": np.array([2.0, 3.0])}, facts=["F1", "F2"])
    b = State({"y": (2.0, 3.0), "x": np.float64(1.5)[None]}, facts={"F2", "F1"})
    assert a == b and a.digest() == b.digest() and hash(a) == hash(b)


def test_digest_is_sensitive_to_one_ulp():
    x = 0.3
    up = float(np.nextafter(x, np.inf))
    assert up != x
    a, b = State({"x": [x]}), State({"x": [up]})
    assert a.digest() != b.digest()
    assert a != b


def test_digest_distinguishes_facts_and_attachments():
    s = State({"x": [0.0]})
    assert s.digest() != s.with_facts(add={"F"}).digest()
    t = np.eye(4)
    held = s.attach(Attachment("cup", "hand", t))
    assert s.digest() != held.digest()
    t2 = t.copy()
    t2[0, 3] = 0.01
    assert held.digest() != s.attach(Attachment("cup", "hand", t2)).digest()


def test_digest_is_stable_across_interpreters():
    # Not Python's randomised hash(): the same bytes in a fresh process (another
    # PYTHONHASHSEED) must give the same hex digest, or replays could not compare trees.
    s = State({"x": [0.25], "arm": [1.0, -2.0]}, facts={"On(A,T)"})
    code = (
        "from hcsp.core.state import State;"
        "print(State({'arm': [1.0, -2.0], 'x': [0.25]}, facts={'On(A,T)'}).digest())"
    )
    out = subprocess.run(
        [sys.executable, "-c", code],
        capture_output=True, text=True, check=True,
        env={**os.environ, "PYTHONHASHSEED": "12345"},
    )
    assert out.stdout.strip() == s.digest()


def test_to_dict_from_dict_round_trip_through_json():
    t = np.arange(16, dtype=float).reshape(4, 4) / 7.0
    s = State(
        {"base": [0.1, -0.2, 3.0], "arm": [1e-300, 2.5]},
        facts={"Holding(cup)", "On(A,T)"},
        attachments={"cup": Attachment("cup", "hand", t)},
    )
    d = json.loads(json.dumps(s.to_dict()))
    back = State.from_dict(d)
    assert back == s
    assert back.digest() == s.digest()
    assert d["facts"] == ["Holding(cup)", "On(A,T)"]  # sorted, plain strings


def test_pickle_round_trip():
    s = State({"x": [1.0]}, facts={"F"}).attach(Attachment("o", "l", np.eye(4)))
    back = pickle.loads(pickle.dumps(s))
    assert back == s and back.digest() == s.digest()


finite = st.floats(allow_nan=False, allow_infinity=False, width=64)
part_names = st.sampled_from(["x", "y", "arm", "base"])
parts = st.dictionaries(part_names, st.lists(finite, min_size=1, max_size=4), max_size=4)
facts = st.frozensets(st.sampled_from(["A", "B", "On(A,T)"]))


@settings(max_examples=150, deadline=None)
@given(parts=parts, facts=facts)
def test_round_trip_property(parts, facts):
    s = State(parts, facts)
    back = State.from_dict(json.loads(json.dumps(s.to_dict())))
    assert back == s and back.digest() == s.digest() and hash(back) == hash(s)


# values chosen to collide often, including the tricky 0.0 / -0.0 pair
tricky = st.sampled_from([0.0, -0.0, 1.0, 0.5, float(np.nextafter(0.5, 1.0))])


@settings(max_examples=300, deadline=None)
@given(a=st.lists(tricky, min_size=1, max_size=2), b=st.lists(tricky, min_size=1, max_size=2))
def test_equal_states_hash_equal(a, b):
    """The hash contract: a == b implies hash(a) == hash(b) (and digest equality)."""
    sa, sb = State({"x": a}), State({"x": b})
    if sa == sb:
        assert hash(sa) == hash(sb)
        assert sa.digest() == sb.digest()
    # equality is exactly "same digest" for these single-part states
    assert (sa == sb) == (sa.digest() == sb.digest())


def test_state_equals_itself_even_with_nan():
    s = State({"x": [float("nan")]})
    assert s == s
    assert s == State({"x": [float("nan")]})
    assert len({s, State({"x": [float("nan")]})}) == 1


def test_equality_respects_names_facts_attachments_and_shape():
    s = State({"x": [1.0, 2.0]})
    assert s != State({"y": [1.0, 2.0]})
    assert s != State({"x": [1.0, 2.0]}, facts={"F"})
    assert s != State({"x": [[1.0, 2.0]]})
    assert s != s.attach(Attachment("o", "l", np.eye(4)))
    assert s.__eq__(42) is NotImplemented


def test_scalar_and_get():
    s = State({"x": [2.5], "arm": [1.0, 2.0]})
    assert s.scalar("x") == 2.5
    assert isinstance(s.scalar("x"), float)
    assert s.get("missing") is None and s.get("missing", 7) == 7


# -- Trajectory -----------------------------------------------------------------------


def test_trajectory_length_by_hand():
    # segments (0,0)->(3,4): 5 and (3,4)->(3,6): 2, total 7
    tr = Trajectory("base", [[0.0, 0.0], [3.0, 4.0], [3.0, 6.0]], duration_s=2.0)
    assert tr.length == pytest.approx(7.0, abs=1e-12)
    assert Trajectory("p", [[1.0, 1.0]]).length == 0.0
    assert Trajectory.virtual_step("grasp").length == 0.0


def test_trajectory_one_d_waypoints_become_a_column():
    tr = Trajectory("x", [0.0, 1.0, 3.0])
    assert tr.waypoints.shape == (3, 1)
    assert tr.length == pytest.approx(3.0)  # |1-0| + |3-1|


def test_trajectory_reversed():
    wp = [[0.0, 0.0], [1.0, 0.0], [1.0, 2.0]]
    tr = Trajectory("arm", wp, duration_s=1.5)
    rev = tr.reversed()
    assert rev.waypoints.tolist() == wp[::-1]
    assert (rev.group, rev.virtual, rev.duration_s) == ("arm", False, 1.5)
    assert rev.length == pytest.approx(tr.length)
    assert rev.reversed() == tr
    assert rev != tr
    assert tr.waypoints.tolist() == wp  # the original is untouched


def test_trajectory_is_read_only_and_copies_input():
    src = np.array([[0.0], [1.0]])
    tr = Trajectory("x", src)
    src[0, 0] = 5.0
    assert tr.waypoints[0, 0] == 0.0
    with pytest.raises(ValueError):
        tr.waypoints[0, 0] = 1.0


def test_virtual_step():
    v = Trajectory.virtual_step("grasp", duration_s=0.5)
    assert v.virtual and v.group == "grasp" and v.duration_s == 0.5
    assert v.waypoints.shape == (0, 0)
    assert v.to_dict() == {"group": "grasp", "waypoints": [], "virtual": True, "duration_s": 0.5}


def test_trajectory_equal_implies_same_hash():
    a = Trajectory("x", [[0.0], [1.0]])
    b = Trajectory("x", [[-0.0], [1.0]])
    if a == b:
        assert hash(a) == hash(b)
    assert a == Trajectory("x", np.array([[0.0], [1.0]]))
    assert hash(a) == hash(Trajectory("x", np.array([[0.0], [1.0]])))


def test_attachment_equal_implies_same_hash():
    t = np.eye(4)
    t_neg = t.copy()
    t_neg[0, 1] = -0.0
    a, b = Attachment("o", "l", t), Attachment("o", "l", t_neg)
    if a == b:
        assert hash(a) == hash(b)


# -- digest: unambiguous encoding ----------------------------------------------------------


def test_digest_distinguishes_shapes():
    a, b = State({"x": [1.0, 2.0]}), State({"x": [[1.0, 2.0]]})
    assert a != b
    assert a.digest() != b.digest()


def test_digest_does_not_run_facts_together():
    # "AFB" and {"A", "B"} must not encode alike (a plain b"F" + fact concatenation would)
    a = State({"x": [0.0]}, facts={"AFB"})
    b = State({"x": [0.0]}, facts={"A", "B"})
    assert a != b and a.digest() != b.digest()


def test_digest_does_not_run_part_names_into_data():
    # The float whose bytes read "bbbbbbbb", then an empty part named "bbbbbbbb":
    # concatenating names and bytes would give both states the same stream.
    f = float(np.frombuffer(b"bbbbbbbb", dtype="<f8")[0])
    a = State({"a": [1.0, f]})
    b = State({"a": [1.0], "bbbbbbbb": np.zeros(0)})
    assert a != b and a.digest() != b.digest()


def test_digest_distinguishes_attachment_fields():
    t = np.eye(4)
    a = State({"x": [0.0]}).attach(Attachment("cu", "phand", t))
    b = State({"x": [0.0]}).attach(Attachment("cup", "hand", t))
    assert a != b and a.digest() != b.digest()


shapes = st.sampled_from([(1,), (2,), (1, 2), (2, 1), (0,)])


@settings(max_examples=300, deadline=None)
@given(
    pa=st.dictionaries(st.sampled_from(["a", "ab", "b"]), shapes, max_size=3),
    pb=st.dictionaries(st.sampled_from(["a", "ab", "b"]), shapes, max_size=3),
    fa=st.frozensets(st.sampled_from(["A", "B", "AFB", "FB"])),
    fb=st.frozensets(st.sampled_from(["A", "B", "AFB", "FB"])),
)
def test_digest_equal_iff_states_equal(pa, pb, fa, fb):
    sa = State({k: np.ones(s) for k, s in pa.items()}, fa)
    sb = State({k: np.ones(s) for k, s in pb.items()}, fb)
    assert (sa == sb) == (sa.digest() == sb.digest())
