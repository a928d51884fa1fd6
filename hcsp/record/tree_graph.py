"""The trajectory tree as Rerun ``GraphNodes``/``GraphEdges``, in an indented layout.

Rerun's graph view shows the latest graph logged at the time cursor, so the
recorder logs snapshots of the whole tree: at every iteration while the tree
is small (≤ :data:`EVERY_ITERATION_UP_TO` nodes), then whenever it has grown
by :data:`GROWTH` since the last one, and at the end — about 1/(GROWTH − 1)
times the final node count in all.

Layout (m-free graph units): x = depth · :data:`DX`; y = the node's rank in
depth-first (creation-ordered) preorder · :data:`DY`, so every subtree is a
contiguous band below its root and no edges cross. It is computed with one
``lexsort`` over each node's path of child ranks.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import rerun as rr

from hcsp.core.tree import Node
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
    """Incremental bookkeeping for the graph snapshots of one tree."""

    def __init__(self) -> None:
        self.parents: list[int] = []
        self.id_text: list[str] = []
        self.parent_text: list[str] = []
        self.labels: list[str] = []
        self.rgb: list[tuple[int, int, int]] = []
        self.paths = np.full((64, 8), -1, dtype=np.int32)
        self._child_count: list[int] = []
        self._last_snapshot = 0

    def add(self, node: Node) -> None:
        """Note a node just added (ids arrive in order)."""
        i = node.id
        if i >= len(self.paths) or node.depth > self.paths.shape[1]:
            rows = max(len(self.paths), 2 * (i + 1))
            cols = max(self.paths.shape[1], 2 * node.depth)
            grown = np.full((rows, cols), -1, dtype=np.int32)
            grown[: len(self.paths), : self.paths.shape[1]] = self.paths
            self.paths = grown
        if node.parent is not None:
            p = node.parent
            self.paths[i, : node.depth - 1] = self.paths[p, : node.depth - 1]
            self.paths[i, node.depth - 1] = self._child_count[p]
            self._child_count[p] += 1
        self._child_count.append(0)
        self.parents.append(-1 if node.parent is None else node.parent)
        self.id_text.append(str(i))
        self.parent_text.append("" if node.parent is None else self.id_text[node.parent])
        self.labels.append(node.action_path[-1] if node.action_path else "start")
        if node.parent is None:
            rgb = ROOT_RGB
        elif node.failed:
            rgb = FAILED_RGB
        elif node.is_goal:
            rgb = GOAL_RGB
        else:
            rgb = SUCCEEDED_RGB
        self.rgb.append(rgb)

    def lock(self, node_ids: Sequence[int]) -> None:
        for i in node_ids:
            if self.rgb[i] != FAILED_RGB:
                self.rgb[i] = LOCKED_RGB

    def due(self, n_nodes: int) -> bool:
        """Is a snapshot due now that the tree has ``n_nodes`` nodes?"""
        if n_nodes <= EVERY_ITERATION_UP_TO or n_nodes >= GROWTH * self._last_snapshot:
            self._last_snapshot = n_nodes
            return True
        return False

    def log_snapshot(self, rec: rr.RecordingStream, n_nodes: int, iteration: int,
                     planning_time_s: float) -> None:
        """Log the first ``n_nodes`` nodes and their edges as of ``iteration``."""
        from hcsp.record.schema import ITERATION, PLANNING_TIME

        rec.set_time(ITERATION, sequence=iteration)
        rec.set_time(PLANNING_TIME, duration=planning_time_s)
        ids = np.array(self.id_text[:n_nodes])
        edges = np.column_stack([np.array(self.parent_text[1:n_nodes], dtype=ids.dtype), ids[1:]])
        rec.log(
            GRAPH,
            rr.GraphNodes(
                node_ids=ids,
                positions=indented_layout(self.paths[:n_nodes]),
                colors=np.array(self.rgb[:n_nodes], dtype=np.uint8),
                labels=np.array(self.labels[:n_nodes]),
            ),
            rr.GraphEdges(edges=edges, graph_type="directed"),
        )
        rec.reset_time()
