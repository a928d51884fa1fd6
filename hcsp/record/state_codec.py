"""States and trajectories in a recording: exact, compact, cheap to write.

A state's parts become one string ``name:shape=v,v,...;name:shape=...``
(``shape`` its dimensions joined by ``x``, empty for a scalar; each value
Python's ``repr`` of the float64, which reads back bit for bit; a part holding
a NaN is ``name:shape#hex`` of its raw bytes instead), so a
replayed state has the very digest of the planned one. Facts and
attachments, which most states lack, go to a second string as JSON ("" when
there are none). A trajectory is ``group;virtual;duration;k x d=v,v,...``
(waypoints row-major), "" for none.
"""

from __future__ import annotations

import json

import numpy as np

from hcsp.core.state import Attachment, State
from hcsp.core.trajectory import Trajectory


def _numbers(value: np.ndarray) -> str:
    """``=v,v,…`` (repr of each float), or ``#hex`` of the raw bytes when a NaN is in
    it (a NaN's sign and payload are bits repr does not keep)."""
    flat = value.ravel().tolist()
    text = repr(flat[0]) if len(flat) == 1 else ",".join(map(repr, flat))
    if "nan" in text:
        return "#" + np.ascontiguousarray(value, dtype="<f8").tobytes().hex()
    return "=" + text


def _parse_numbers(text: str, shape: tuple[int, ...]) -> np.ndarray:
    if text.startswith("#"):
        return np.frombuffer(bytes.fromhex(text[1:]), dtype="<f8").astype(float).reshape(shape)
    numbers = text[1:]
    flat = [float(x) for x in numbers.split(",")] if numbers else []
    return np.array(flat, dtype=float).reshape(shape)


_HEADS: dict[tuple[str, tuple[int, ...]], str] = {}


def _head(name: str, shape: tuple[int, ...]) -> str:
    """``name:shape`` (cached: a run has few distinct part layouts)."""
    key = (name, shape)
    head = _HEADS.get(key)
    if head is None:
        head = _HEADS[key] = f"{name}:{'x'.join(map(str, shape))}"
    return head


def encode_state(state: State) -> tuple[str, str]:
    """``(parts, extra)`` strings of one state."""
    parts = ";".join(
        _head(name, value.shape) + _numbers(value) for name, value in state.parts.items()
    )
    if not state.facts and not state.attachments:
        return parts, ""
    extra = {
        "facts": sorted(state.facts),
        "attachments": {k: {"link": a.link, "T_link_obj": a.T_link_obj.tolist()}
                        for k, a in state.attachments.items()},
    }
    return parts, json.dumps(extra)


def decode_state(parts: str, extra: str) -> State:
    """Inverse of :func:`encode_state`.

    Raises:
        ValueError: malformed text.
    """
    values: dict[str, np.ndarray] = {}
    for item in parts.split(";") if parts else ():
        cut = min(i for i in (item.find("="), item.find("#")) if i >= 0)
        name, _, shape_text = item[:cut].rpartition(":")
        shape = tuple(int(d) for d in shape_text.split("x")) if shape_text else ()
        values[name] = _parse_numbers(item[cut:], shape)
    if not extra:
        return State(values)
    data = json.loads(extra)
    atts = {k: Attachment(k, v["link"], np.asarray(v["T_link_obj"], dtype=float))
            for k, v in data.get("attachments", {}).items()}
    return State(values, frozenset(data.get("facts", ())), atts)


def encode_trajectory(trajectory: Trajectory | None) -> str:
    if trajectory is None:
        return ""
    wp = trajectory.waypoints
    return (f"{trajectory.group};{int(trajectory.virtual)};{trajectory.duration_s!r};"
            f"{wp.shape[0]}x{wp.shape[1]}{_numbers(wp)}")


def decode_trajectory(text: str) -> Trajectory | None:
    """Inverse of :func:`encode_trajectory`.

    Raises:
        ValueError: malformed text.
    """
    if not text:
        return None
    group, virtual, duration, rest = text.rsplit(";", 3)
    cut = min(i for i in (rest.find("="), rest.find("#")) if i >= 0)
    rows, cols = (int(d) for d in rest[:cut].split("x"))
    return Trajectory(group, _parse_numbers(rest[cut:], (rows, cols)), virtual == "1",
                      float(duration))
