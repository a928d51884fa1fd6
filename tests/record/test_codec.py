"""States and trajectories survive the recording's columnar codec bit for bit."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from hcsp.core.state import Attachment, State
from hcsp.core.trajectory import Trajectory
from hcsp.record.state_codec import (
    STATE_COLUMNS,
    TRAJECTORY_COLUMNS,
    decode_state,
    decode_trajectory,
    encode_states,
    encode_trajectories,
)


def round_trip_states(states: list[State]) -> list[State]:
    """Through the arrow columns, read back as the reader does (``to_pylist``)."""
    cols = encode_states(states)
    rows = [cols[c].to_pylist() for c in STATE_COLUMNS]
    return [decode_state(*row) for row in zip(*rows, strict=True)]


def round_trip_trajectories(trajectories: list) -> list:
    cols = encode_trajectories(trajectories)
    rows = [cols[c].to_pylist() for c in TRAJECTORY_COLUMNS]
    return [decode_trajectory(*row) for row in zip(*rows, strict=True)]

floats = st.floats(allow_nan=True, allow_infinity=True, width=64)
names = st.text(alphabet="abcdefghij_", min_size=1, max_size=6)


@st.composite
def arrays(draw) -> np.ndarray:
    shape = draw(st.sampled_from([(), (1,), (3,), (2, 2), (4, 4), (0,)]))
    size = int(np.prod(shape)) if shape else 1
    values = draw(st.lists(floats, min_size=size, max_size=size))
    return np.array(values, dtype=float).reshape(shape)


@st.composite
def states(draw) -> State:
    parts = draw(st.dictionaries(names, arrays(), max_size=4))
    facts = draw(st.frozensets(st.text(alphabet="OnAB(),T", min_size=1, max_size=8), max_size=3))
    atts = {}
    if draw(st.booleans()):
        T = np.array(draw(st.lists(floats.filter(np.isfinite), min_size=16, max_size=16)))
        atts["glass"] = Attachment("glass", "panda_hand", T.reshape(4, 4))
    return State(parts, facts, atts)


@settings(max_examples=200, deadline=None)
@given(st.lists(states(), min_size=1, max_size=4))
def test_state_round_trip_keeps_the_digest(block: list[State]) -> None:
    back = round_trip_states(block)
    assert [b.digest() for b in back] == [s.digest() for s in block]
    assert back == block


def test_negative_zero_and_nan_are_kept() -> None:
    state = State({"q": np.array([-0.0, np.nan, 1e-310, -np.inf])})
    nan = np.frombuffer(bytes.fromhex("0100000000f8ff7f"), dtype="<f8")[0]  # a payload
    other = State({"q": np.array([nan, 0.0]), "s": np.array(-0.0)})
    back, back_other = round_trip_states([state, other])
    assert back.digest() == state.digest()
    assert back_other.digest() == other.digest()
    assert np.signbit(back["q"][0])
    assert back_other["s"].shape == ()


def test_malformed_rows_are_errors() -> None:
    with pytest.raises(ValueError, match="needs more"):
        decode_state("q:3", [1.0, 2.0], "")
    with pytest.raises(ValueError, match="holds 1 values"):
        decode_state("q:1", [1.0, 2.0], "")
    with pytest.raises(ValueError, match="values"):
        decode_trajectory("arm", False, 1.0, 2, 2, [1.0])


@settings(max_examples=100, deadline=None)
@given(st.integers(0, 5), st.integers(1, 4), st.booleans(), floats.filter(np.isfinite), st.data())
def test_trajectory_round_trip(rows: int, cols: int, virtual: bool, duration: float,
                               data) -> None:
    values = data.draw(st.lists(floats, min_size=rows * cols, max_size=rows * cols))
    traj = Trajectory("arm", np.array(values, dtype=float).reshape(rows, cols), virtual,
                      duration)
    back, none = round_trip_trajectories([traj, None])
    assert back == traj and none is None
    assert back.waypoints.shape == (rows, cols)
    assert back.duration_s == traj.duration_s


def test_virtual_step_and_none() -> None:
    step = Trajectory.virtual_step("grasp", duration_s=0.5)
    assert round_trip_trajectories([None, step, None]) == [None, step, None]
