"""The trajectory tree as Rerun ``GraphNodes``/``GraphEdges``, in an indented layout.

Rerun's graph view shows the latest graph logged at the time cursor, so the
recorder logs snapshots of the whole tree: at every iteration while the tree
is small (≤ :data:`EVERY_ITERATION_UP_TO` nodes), then whenever it has grown
by :data:`GROWTH` since the last one, and at the end — about 1/(GROWTH − 1)
times the final node count in all. The snapshots due in one flush go out in
one ``send_columns`` (one row each).

Layout (m-free graph units): x = depth · :data:`DX`; y = the node's rank in
depth-first (creation-ordered) preorder · :data:`DY`, so every subtree is a
contiguous band below its root and no edges cross. It is computed with one
``lexsort`` over each node's path of child ranks.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import pyarrow as pa
import pyarrow.compute as pc  # imported here, not at a run's first snapshot (~30 ms)
import rerun as rr

from hcsp.record.columns import DIRECTED, GRAPH_EDGES, GRAPH_NODES, index, offsets_of, rgb_u32
from hcsp.record.schema import (
    FAILED_RGB,
    GOAL_RGB,
    GRAPH,
    LOCKED_RGB,
    ROOT_RGB,
    SUCCEEDED_RGB,
)

EVERY_ITERATION_UP_TO = 10
GROWTH = 2.0
DX, DY = 120.0, 30.0

ROOT, SUCCEEDED, FAILED, GOAL, LOCKED = range(5)
#: packed RGBA colour of each kind of node (index: ROOT … LOCKED).
PALETTE = rgb_u32(np.array([ROOT_RGB, SUCCEEDED_RGB, FAILED_RGB, GOAL_RGB, LOCKED_RGB]))


def indented_layout(rank_paths: np.ndarray) -> np.ndarray:
    """Positions ``(n, 2)`` from child-rank paths ``(n, depth)`` (−1 past a node's depth)."""
    n = len(rank_paths)
    if n == 0:
        return np.zeros((0, 2))
    order = np.lexsort(rank_paths.T[::-1])  # first column most significant
    rank = np.empty(n, dtype=float)
    rank[order] = np.arange(n)
    depth = (rank_paths >= 0).sum(axis=1)
    return np.column_stack([depth * DX, rank * DY])


class TreeGraph:
    """Incremental bookkeeping for the graph snapshots of one tree (arrays by node id)."""

    def __init__(self) -> None:
        self.n = 0
        self.parents = np.zeros(64, dtype=np.int64)
        self.kinds = np.zeros(64, dtype=np.int8)
        self.paths = np.full((64, 8), -1, dtype=np.int32)
        self.labels: list[str] = []
        self._child_count = np.zeros(64, dtype=np.int64)
        self._last_snapshot = 0

    def __len__(self) -> int:
        return self.n

    def _grow(self, rows: int, cols: int) -> None:
        if rows <= len(self.paths) and cols <= self.paths.shape[1]:
            return
        rows = max(rows, 2 * len(self.paths)) if rows > len(self.paths) else len(self.paths)
        cols = max(cols, 2 * self.paths.shape[1]) if cols > self.paths.shape[1] \
            else self.paths.shape[1]
        paths = np.full((rows, cols), -1, dtype=np.int32)
        paths[: len(self.paths), : self.paths.shape[1]] = self.paths
        self.paths = paths
        for name in ("parents", "kinds", "_child_count"):
            old = getattr(self, name)
            grown = np.zeros(rows, dtype=old.dtype)
            grown[: len(old)] = old
            setattr(self, name, grown)

    def add_block(self, ids: np.ndarray, parents: np.ndarray, depths: np.ndarray,
                  failed: np.ndarray, goal: np.ndarray, labels: list[str]) -> None:
        """Note nodes just added: ids ``n, n + 1, ...`` with their parents (−1: the root),
        depths, failed and goal flags and labels (arrays of one length)."""
        if not len(ids):
            return
        if int(ids[0]) != self.n:
            raise ValueError(f"node {int(ids[0])} after {self.n} nodes")
        total = self.n + len(ids)
        self._grow(total, int(depths.max()))
        real = parents >= 0
        rows, p, d = ids[real], parents[real], depths[real]
        # each child's rank among its parent's children, in id order
        order = np.argsort(p, kind="stable")
        sp = p[order]
        starts = np.flatnonzero(np.r_[True, sp[1:] != sp[:-1]])
        within = np.arange(len(sp)) - np.repeat(starts, np.diff(np.r_[starts, len(sp)]))
        rank = np.empty(len(sp), dtype=np.int64)
        rank[order] = self._child_count[sp] + within
        self._child_count[:total] += np.bincount(p, minlength=total)[:total]
        for depth in np.unique(d):  # parents' rows are complete before their children's
            m = d == depth
            self.paths[rows[m]] = self.paths[p[m]]
            self.paths[rows[m], depth - 1] = rank[m]
        self.parents[self.n: total] = parents
        kinds = np.where(failed, FAILED, np.where(goal, GOAL, SUCCEEDED))
        self.kinds[self.n: total] = np.where(real, kinds, ROOT)
        self.labels += labels
        self.n = total

    def lock(self, node_ids: Sequence[int]) -> None:
        idx = np.asarray(node_ids, dtype=np.int64)
        kinds = self.kinds[idx]
        self.kinds[idx] = np.where(kinds == FAILED, FAILED, LOCKED)

    def due(self, n_nodes: int) -> bool:
        """Is a snapshot due now that the tree has ``n_nodes`` nodes?"""
        if n_nodes <= EVERY_ITERATION_UP_TO or n_nodes >= GROWTH * self._last_snapshot:
            self._last_snapshot = n_nodes
            return True
        return False

    def log_snapshots(self, rec: rr.RecordingStream, sizes: Sequence[int],
                      iterations: Sequence[int], planning_time_s: Sequence[float]) -> None:
        """Log one snapshot per entry: the first ``sizes[k]`` nodes and their edges as of
        ``iterations[k]`` (planning time in s), in one ``send_columns``."""
        if not len(sizes):
            return
        sizes = [int(n) for n in sizes]
        total = self.n
        ids = pc.cast(pa.array(np.arange(total, dtype=np.int64)), pa.string())
        parent_ids = pc.cast(pa.array(np.maximum(self.parents[:total], 0)), pa.string())
        labels = pa.array(self.labels, type=pa.string())
        colors = PALETTE[self.kinds[:total]]
        positions = np.concatenate([indented_layout(self.paths[:n]) for n in sizes])
        node_offsets = offsets_of(sizes)
        edge_counts = [max(n - 1, 0) for n in sizes]
        edges = pa.StructArray.from_arrays(
            [pa.concat_arrays([parent_ids.slice(1, m) for m in edge_counts]),
             pa.concat_arrays([ids.slice(1, m) for m in edge_counts])],
            fields=list(GRAPH_EDGES.item_type("edges")))
        columns = [
            GRAPH_NODES.column("node_ids", pa.concat_arrays([ids.slice(0, n) for n in sizes]),
                               node_offsets),
            GRAPH_NODES.column("positions", positions, node_offsets),
            GRAPH_NODES.column("colors", np.concatenate([colors[:n] for n in sizes]),
                               node_offsets),
            GRAPH_NODES.column("labels", pa.concat_arrays([labels.slice(0, n) for n in sizes]),
                               node_offsets),
            GRAPH_EDGES.column("edges", edges, offsets_of(edge_counts)),
            GRAPH_EDGES.column("graph_type", np.full(len(sizes), DIRECTED),
                               offsets_of([1] * len(sizes))),
        ]
        rec.send_columns(GRAPH, indexes=index(iterations, planning_time_s), columns=columns)
