"""Ready-made Rerun columns from numpy and pyarrow arrays, without the archetype layer.

``rr.<Archetype>.columns(...)`` validates and converts its inputs in Python on
every call (about 0.1–0.3 ms, more than the data costs to send when a flush
sends a few dozen entities). Here each archetype's component descriptors and
arrow types are read once from rerun itself (:class:`ColumnSpec`), and a
flush hands ``send_columns`` arrow arrays it built with a few numpy/pyarrow
calls: :class:`Column` and :class:`Timeline` implement the interfaces
``send_columns`` reads (``component_descriptor``/``as_arrow_array`` and
``timeline_name``/``as_arrow_array``). The rows are the same as the
archetype's would be.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
import pyarrow as pa
import rerun as rr

from hcsp.record.schema import ITERATION, PLANNING_TIME


@dataclass(frozen=True)
class Column:
    """One component column: ``array`` is a list array, one list (a row's batch) per row."""

    descriptor: Any
    array: pa.Array

    def component_descriptor(self) -> Any:
        return self.descriptor

    def as_arrow_array(self) -> pa.Array:
        return self.array


@dataclass(frozen=True)
class Timeline:
    """One index column of ``send_columns``: a timeline's name and its values (arrow)."""

    name: str
    array: pa.Array

    def timeline_name(self) -> str:
        return self.name

    def as_arrow_array(self) -> pa.Array:
        return self.array


def index(iterations: Sequence[int] | np.ndarray, seconds: Sequence[float] | np.ndarray,
          ) -> list[Timeline]:
    """The ``iteration`` (sequence) and ``planning_time`` (duration, s) index columns."""
    return [Timeline(ITERATION, pa.array(np.asarray(iterations, dtype=np.int64))),
            *duration_index(PLANNING_TIME, seconds)]


def duration_index(name: str, seconds: Sequence[float] | np.ndarray) -> list[Timeline]:
    """One duration timeline ``name`` with ``seconds``."""
    nanos = np.round(np.asarray(seconds, dtype=float) * 1e9).astype(np.int64)
    return [Timeline(name, pa.array(nanos.view("timedelta64[ns]"), type=pa.duration("ns")))]


def unit_offsets(n: int) -> pa.Array:
    """Offsets of ``n`` one-value rows."""
    return pa.array(np.arange(n + 1, dtype=np.int32))


def offsets_of(lengths: Sequence[int] | np.ndarray) -> pa.Array:
    """Offsets of rows of ``lengths`` values each."""
    out = np.zeros(len(lengths) + 1, dtype=np.int32)
    np.cumsum(np.asarray(lengths, dtype=np.int32), out=out[1:])
    return pa.array(out)


def rgb_u32(rgb: np.ndarray) -> np.ndarray:
    """Colours ``(n, 3)`` uint8 RGB as rerun's packed ``0xRRGGBBAA`` (opaque) ``(n,)``."""
    c = np.asarray(rgb, dtype=np.uint32).reshape(-1, 3)
    return (c[:, 0] << 24) | (c[:, 1] << 16) | (c[:, 2] << 8) | np.uint32(255)


class ColumnSpec:
    """The descriptors and arrow types of an archetype's columns, as rerun builds them.

    Args:
        template: the archetype's ``.columns(...)`` of one example row (names
            its components; its values are not used).
    """

    def __init__(self, template: Iterable[Any]) -> None:
        self._parts: dict[str, tuple[Any, pa.DataType]] = {}
        for column in template:
            descriptor = column.component_descriptor()
            name = descriptor.component.rpartition(":")[2]
            self._parts[name] = (descriptor, column.as_arrow_array().type)

    def item_type(self, name: str) -> pa.DataType:
        """The arrow type of one value of component ``name``."""
        return self._parts[name][1].value_type

    def column(self, name: str, values: np.ndarray | pa.Array, offsets: pa.Array) -> Column:
        """Component ``name`` (e.g. ``"translation"``) from its values and row offsets.

        ``values`` is ``(m,)`` for scalar components or ``(m, k)`` for
        fixed-size ones (converted to the component's element type); a pyarrow
        array is taken as is.
        """
        descriptor, list_type = self._parts[name]
        item = list_type.value_type
        if not isinstance(values, pa.Array):
            arr = np.asarray(values)
            if pa.types.is_fixed_size_list(item):
                flat = pa.array(np.ascontiguousarray(arr, dtype=item.value_type.to_pandas_dtype())
                                .ravel())
                values = pa.FixedSizeListArray.from_arrays(flat, type=item)
            else:
                values = pa.array(np.ascontiguousarray(arr, dtype=item.to_pandas_dtype()))
        return Column(descriptor, pa.ListArray.from_arrays(offsets, values, type=list_type))


def any_column(name: str, values: pa.Array | Sequence[Any] | np.ndarray,
               offsets: pa.Array | None = None) -> Column:
    """An ``AnyValues`` column ``name`` (one value per row unless ``offsets``)."""
    arr = values if isinstance(values, pa.Array) else pa.array(values)
    if offsets is None:
        offsets = unit_offsets(len(arr))
    return Column(rr.ComponentDescriptor(name), pa.ListArray.from_arrays(offsets, arr))


def any_columns(**columns: pa.Array | Sequence[Any] | np.ndarray) -> list[Column]:
    """``AnyValues`` columns, one value per row each."""
    return [any_column(name, values) for name, values in columns.items()]


TRANSFORM = ColumnSpec(rr.Transform3D.columns(translation=[[0.0, 0.0, 0.0]],
                                              quaternion=[[0.0, 0.0, 0.0, 1.0]]))
POINTS = ColumnSpec(rr.Points3D.columns(positions=[[0.0, 0.0, 0.0]], colors=[[0, 0, 0]],
                                        radii=[0.1]))
SCALARS = ColumnSpec(rr.Scalars.columns(scalars=[0.0]))
TEXT_LOG = ColumnSpec(rr.TextLog.columns(text=["x"], level=["WARN"]))
GRAPH_NODES = ColumnSpec(rr.GraphNodes.columns(node_ids=["a"], positions=[[0.0, 0.0]],
                                               colors=[[0, 0, 0]], labels=["a"]))
GRAPH_EDGES = ColumnSpec(rr.GraphEdges.columns(edges=[("a", "b")], graph_type=["directed"]))
#: the ``graph_type`` value of a directed graph, as rerun encodes it.
DIRECTED = next(iter(rr.GraphEdges.columns(graph_type=["directed"]))).as_arrow_array() \
    .values[0].as_py()
