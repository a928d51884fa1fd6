"""A block of new nodes as arrays: the ``tree/nodes`` columns and what the rest of a flush
needs (graph, counts, failures, metrics), read from the nodes in one pass per field.

Each column is one arrow array built from a list comprehension over the block
(no per-node archetype, no per-node string formatting but the action path);
states and trajectories are packed as :mod:`hcsp.record.state_codec` says.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import pyarrow as pa

from hcsp.core.state import State
from hcsp.core.tree import EdgeStatus, Node
from hcsp.record import schema as S
from hcsp.record.columns import Column, any_column, unit_offsets
from hcsp.record.state_codec import encode_states, encode_trajectories


@dataclass(frozen=True)
class NodeBlock:
    """New nodes of one flush (ids consecutive, in order); arrays of length n.

    Attributes:
        arrays: column name (:data:`~hcsp.record.schema.NODE_COLUMNS`) -> arrow values.
        ids, parents (−1: the root), depths, iterations (the one that added each): int64.
        failed, goal, has_options: bool.
        labels: the last action name of each node ("start" for the root).
        states: each node's state.
    """

    arrays: dict[str, pa.Array]
    ids: np.ndarray
    parents: np.ndarray
    depths: np.ndarray
    iterations: np.ndarray
    failed: np.ndarray
    goal: np.ndarray
    has_options: np.ndarray
    labels: list[str]
    states: list[State]

    @classmethod
    def of(cls, nodes: Sequence[Node]) -> NodeBlock:
        n = len(nodes)
        ids = np.fromiter((x.id for x in nodes), dtype=np.int64, count=n)
        parents = np.fromiter((-1 if x.parent is None else x.parent for x in nodes),
                              dtype=np.int64, count=n)
        depths = np.fromiter((x.depth for x in nodes), dtype=np.int64, count=n)
        iterations = np.fromiter((x.iteration for x in nodes), dtype=np.int64, count=n)
        statuses = [x.status for x in nodes]
        failed = np.fromiter((s is EdgeStatus.FAILED for s in statuses), dtype=bool, count=n)
        succeeded = np.fromiter((s is EdgeStatus.SUCCEEDED for s in statuses), dtype=bool,
                                count=n)
        goal = np.fromiter((x.is_goal for x in nodes), dtype=bool, count=n)
        locked = np.fromiter((x.locked for x in nodes), dtype=bool, count=n)
        has_options = np.fromiter((bool(x.options) for x in nodes), dtype=bool, count=n)
        paths = [x.action_path for x in nodes]
        arrays: dict[str, pa.Array] = {
            "node_id": pa.array(ids),
            "parent": pa.array(parents),
            "depth": pa.array(depths),
            "status": pa.array([s.value for s in statuses], type=pa.string()),
            "action_path": pa.array([S.PATH_SEPARATOR.join(p) for p in paths],
                                    type=pa.string()),
            "reason": pa.array([x.reason for x in nodes], type=pa.string()),
            "is_goal": pa.array(goal),
            # as Node.expandable: succeeded, not a goal, not locked, with options
            "expandable": pa.array(succeeded & ~goal & ~locked & has_options),
            # could a policy ever grow it (not failed, not a goal, with options)?
            "can_grow": pa.array(~failed & ~goal & has_options),
        }
        states = [x.state for x in nodes]
        arrays.update(encode_states(states))
        arrays.update(encode_trajectories([x.trajectory for x in nodes]))
        arrays["planning_time_s"] = pa.array([x.planning_time_s for x in nodes],
                                             type=pa.float64())
        labels = [p[-1] if p else "start" for p in paths]
        return cls(arrays, ids, parents, depths, iterations, failed, goal, has_options, labels,
                   states)

    def columns(self) -> list[Column]:
        """The ``tree/nodes`` component columns: one value per row, except the list
        columns (:data:`~hcsp.record.schema.NODE_LIST_COLUMNS`), whose row is the node's
        list of values."""
        unit = unit_offsets(len(self.ids))
        columns = []
        for name in S.NODE_COLUMNS:
            arr = self.arrays[name]
            if name in S.NODE_LIST_COLUMNS:
                columns.append(any_column(name, arr.values, arr.offsets))
            else:
                columns.append(any_column(name, arr, unit))
        return columns

