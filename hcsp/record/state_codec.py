"""States and trajectories in a recording: exact (bit for bit), columnar, cheap to write.

A block of nodes' states becomes three arrow columns, one row per state:

* ``state_layout`` (string): the parts' names and shapes, ``name:shape;...``
  (``shape`` its dimensions joined by ``x``, empty for a scalar); a run has
  few distinct layouts, so each is formatted once;
* ``state_values`` (list of float64): every part's values, row-major, in
  layout order. Raw float64 keeps NaN payloads and ``-0.0``, so a replayed
  state has the very digest of the planned one;
* ``state_extra`` (string): facts and attachments as JSON ("" when there are
  none, as for most states).

A trajectory is ``trajectory_group`` (null: none), ``trajectory_virtual``,
``trajectory_duration_s``, ``trajectory_rows``, ``trajectory_cols`` and
``trajectory_values`` (the ``rows × cols`` waypoints row-major).
"""

from __future__ import annotations

import json
from collections.abc import Sequence

import numpy as np
import pyarrow as pa

from hcsp.core.state import Attachment, State
from hcsp.core.trajectory import Trajectory
from hcsp.record.columns import offsets_of

STATE_COLUMNS = ("state_layout", "state_values", "state_extra")
TRAJECTORY_COLUMNS = ("trajectory_group", "trajectory_virtual", "trajectory_duration_s",
                      "trajectory_rows", "trajectory_cols", "trajectory_values")

_LAYOUTS: dict[tuple[tuple[str, ...], tuple[tuple[int, ...], ...]], tuple[str, int]] = {}


def _layout(names: tuple[str, ...], shapes: tuple[tuple[int, ...], ...]) -> tuple[str, int]:
    """``(layout text, number of values)`` of parts ``names`` with ``shapes`` (cached: a
    run has few distinct layouts)."""
    key = (names, shapes)
    found = _LAYOUTS.get(key)
    if found is None:
        text = ";".join(f"{name}:{'x'.join(map(str, shape))}"
                        for name, shape in zip(names, shapes, strict=True))
        size = sum(int(np.prod(shape, dtype=np.int64)) for shape in shapes)
        found = _LAYOUTS[key] = (text, size)
    return found


def _list_array(flat: list[np.ndarray], sizes: list[int]) -> pa.Array:
    """A list<float64> array with rows of ``sizes`` values from the concatenated ``flat``."""
    values = np.concatenate(flat) if flat else np.zeros(0)
    return pa.ListArray.from_arrays(offsets_of(sizes), pa.array(values, type=pa.float64()))


def _extra(state: State) -> str:
    """Facts and attachments as JSON."""
    return json.dumps({
        "facts": sorted(state.facts),
        "attachments": {k: {"link": a.link, "T_link_obj": a.T_link_obj.tolist()}
                        for k, a in state.attachments.items()},
    })


def encode_states(states: Sequence[State]) -> dict[str, pa.Array]:
    """The :data:`STATE_COLUMNS` of ``states`` (one row each)."""
    layouts, sizes, flat = [], [], []
    get = _LAYOUTS.get
    for state in states:
        parts = state.parts
        values = list(parts.values())
        names, shapes = tuple(parts.keys()), tuple([v.shape for v in values])  # dict views
        found = get((names, shapes)) or _layout(names, shapes)
        layouts.append(found[0])
        sizes.append(found[1])
        flat += values
    if any(v.ndim != 1 for v in flat):
        flat = [v.ravel() for v in flat]
    extra = ["" if not s.facts and not s.attachments else _extra(s) for s in states]
    return {"state_layout": pa.array(layouts, type=pa.string()),
            "state_values": _list_array(flat, sizes),
            "state_extra": pa.array(extra, type=pa.string())}


def decode_state(layout: str, values: Sequence[float] | np.ndarray, extra: str) -> State:
    """Inverse of :func:`encode_states` for one row.

    Raises:
        ValueError: malformed layout or too few/many values.
    """
    flat = np.asarray(values, dtype=np.float64)
    parts: dict[str, np.ndarray] = {}
    at = 0
    for item in layout.split(";") if layout else ():
        name, sep, shape_text = item.rpartition(":")
        if not sep:
            raise ValueError(f"malformed state layout {layout!r}")
        shape = tuple(int(d) for d in shape_text.split("x")) if shape_text else ()
        size = int(np.prod(shape, dtype=np.int64))
        if at + size > len(flat):
            raise ValueError(f"state layout {layout!r} needs more than {len(flat)} values")
        parts[name] = flat[at: at + size].reshape(shape).copy()
        at += size
    if at != len(flat):
        raise ValueError(f"state layout {layout!r} holds {at} values, the row {len(flat)}")
    if not extra:
        return State(parts)
    data = json.loads(extra)
    atts = {k: Attachment(k, v["link"], np.asarray(v["T_link_obj"], dtype=float))
            for k, v in data.get("attachments", {}).items()}
    return State(parts, frozenset(data.get("facts", ())), atts)


def encode_trajectories(trajectories: Sequence[Trajectory | None]) -> dict[str, pa.Array]:
    """The :data:`TRAJECTORY_COLUMNS` of ``trajectories`` (one row each; None: none)."""
    n = len(trajectories)
    have = [k for k, t in enumerate(trajectories) if t is not None]
    real = [trajectories[k] for k in have]
    wps = [t.waypoints for t in real]  # type: ignore[union-attr]
    group: list[str | None] = [None] * n
    for k, t in zip(have, real, strict=True):
        group[k] = t.group  # type: ignore[union-attr]
    virtual = np.zeros(n, dtype=bool)
    virtual[have] = [t.virtual for t in real]  # type: ignore[union-attr]
    duration = np.zeros(n)
    duration[have] = [t.duration_s for t in real]  # type: ignore[union-attr]
    rows = np.zeros(n, dtype=np.int32)
    cols = np.zeros(n, dtype=np.int32)
    if wps:
        shapes = np.array([w.shape for w in wps], dtype=np.int32).reshape(-1, 2)
        rows[have], cols[have] = shapes[:, 0], shapes[:, 1]
    sizes = (rows.astype(np.int64) * cols).tolist()
    flat = [w.ravel() for w in wps]
    return {"trajectory_group": pa.array(group, type=pa.string()),
            "trajectory_virtual": pa.array(virtual),
            "trajectory_duration_s": pa.array(duration),
            "trajectory_rows": pa.array(rows),
            "trajectory_cols": pa.array(cols),
            "trajectory_values": _list_array(flat, sizes)}


def decode_trajectory(group: str | None, virtual: bool, duration_s: float, rows: int, cols: int,
                      values: Sequence[float] | np.ndarray) -> Trajectory | None:
    """Inverse of :func:`encode_trajectories` for one row.

    Raises:
        ValueError: the values do not fill ``rows × cols``.
    """
    if group is None:
        return None
    flat = np.asarray(values, dtype=np.float64)
    if len(flat) != rows * cols:
        raise ValueError(f"a {rows}x{cols} trajectory with {len(flat)} values")
    return Trajectory(group, flat.reshape(rows, cols).copy(), bool(virtual), float(duration_s))
