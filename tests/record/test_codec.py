"""States and trajectories survive the recording's text codec bit for bit."""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from hcsp.core.state import Attachment, State
from hcsp.core.trajectory import Trajectory
from hcsp.record.state_codec import (
    decode_state,
    decode_trajectory,
    encode_state,
    encode_trajectory,
)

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
@given(states())
def test_state_round_trip_keeps_the_digest(state: State) -> None:
    back = decode_state(*encode_state(state))
    assert back.digest() == state.digest()
    assert back == state


def test_negative_zero_and_nan_are_kept() -> None:
    state = State({"q": np.array([-0.0, np.nan, 1e-310, -np.inf])})
    back = decode_state(*encode_state(state))
    assert back.digest() == state.digest()
    assert np.signbit(back["q"][0])


@settings(max_examples=100, deadline=None)
@given(st.integers(0, 5), st.integers(1, 4), st.booleans(), floats.filter(np.isfinite), st.data())
def test_trajectory_round_trip(rows: int, cols: int, virtual: bool, duration: float,
                               data) -> None:
    values = data.draw(st.lists(floats, min_size=rows * cols, max_size=rows * cols))
    traj = Trajectory("arm", np.array(values, dtype=float).reshape(rows, cols), virtual,
                      duration)
    back = decode_trajectory(encode_trajectory(traj))
    assert back == traj
    assert back.waypoints.shape == (rows, cols)


def test_virtual_step_and_none() -> None:
    step = Trajectory.virtual_step("grasp", duration_s=0.5)
    assert decode_trajectory(encode_trajectory(step)) == step
    assert encode_trajectory(None) == "" and decode_trajectory("") is None
