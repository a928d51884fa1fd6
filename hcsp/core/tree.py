"""The trajectory tree: nodes are intermediate states, edges trajectories.

Everything a user inspects is reachable from here: the state, the action path
that produced it, the edge's trajectory, its status and failure reason, its
planning time. Policies keep their own statistics keyed by node id.
"""

from __future__ import annotations

import enum
from collections.abc import Iterator
from dataclasses import dataclass, field

from hcsp.core.action import Option
from hcsp.core.state import State
from hcsp.core.trajectory import Trajectory


class EdgeStatus(enum.Enum):
    """Status of the edge into a node."""

    PENDING = "pending"
    SUCCEEDED = "succeeded"
    FAILED = "failed"


@dataclass(eq=False)
class Node:
    """One intermediate state in the tree and the edge that reached it.

    Attributes:
        id: index in :attr:`TrajectoryTree.nodes` (root is 0).
        parent: parent id, None for the root.
        depth: number of edges from the root.
        state: the configuration (for a failed node: the sample that could not
            be reached, or the parent's state when no sample was generated).
        status: status of the edge parent -> node.
        trajectory: the edge's trajectory (None for the root and failures).
        action_path: names from the hierarchy root to the primitive that
            produced the edge (empty for the root).
        reason: why the edge failed ("" otherwise).
        planning_time_s: wall time spent generating and planning the edge.
        iteration: planner iteration that created the node (0 for the root).
        options: the primitives that can grow this node (empty: a leaf).
        is_goal: the node's state lies in the hierarchy's goal set.
        locked: a checkpoint froze this node; it is never expanded again.
        children: ids of the children, in creation order.
        times_selected: how often a policy chose this node to expand.
    """

    id: int
    parent: int | None
    depth: int
    state: State
    status: EdgeStatus
    trajectory: Trajectory | None = None
    action_path: tuple[str, ...] = ()
    reason: str = ""
    planning_time_s: float = 0.0
    iteration: int = 0
    options: tuple[Option, ...] = ()
    is_goal: bool = False
    locked: bool = False
    children: list[int] = field(default_factory=list)
    times_selected: int = 0

    @property
    def failed(self) -> bool:
        return self.status is EdgeStatus.FAILED

    @property
    def expandable(self) -> bool:
        """Can a policy choose this node to grow the tree?"""
        return (
            self.status is EdgeStatus.SUCCEEDED
            and not self.is_goal
            and not self.locked
            and bool(self.options)
        )

    @property
    def dead_end(self) -> bool:
        """A reached state from which the hierarchy offers nothing more."""
        return self.status is EdgeStatus.SUCCEEDED and not self.is_goal and not self.options

    def signature(self) -> tuple:
        """Everything that must match for two runs to count as the same tree."""
        return (
            self.id,
            self.parent,
            self.status.value,
            self.action_path,
            self.state.digest(),
            self.reason,
            self.is_goal,
        )


@dataclass(frozen=True)
class TreeMark:
    """A point in a tree's growth (:meth:`TrajectoryTree.mark`) it can be rewound to.

    Attributes:
        size: how many nodes the tree had.
        node_fields: per node then present, ``(len(children), times_selected, locked)``.
        goals: how many goal ids were recorded.
        failed_count: how many failed edges there were.
    """

    size: int
    node_fields: tuple[tuple[int, int, bool], ...]
    goals: int
    failed_count: int


class TrajectoryTree:
    """A tree of intermediate states rooted at the start state."""

    def __init__(self, root_state: State, *, options: tuple[Option, ...], is_goal: bool) -> None:
        root = Node(
            id=0,
            parent=None,
            depth=0,
            state=root_state,
            status=EdgeStatus.SUCCEEDED,
            options=options,
            is_goal=is_goal,
        )
        self.nodes: list[Node] = [root]
        self.goal_ids: list[int] = [0] if is_goal else []
        self.failed_count = 0
        #: how many times the tree was rewound (:meth:`rewind`): a reader that caches
        #: nodes by id starts over when it changes (ids may have been reused)
        self.rewinds = 0

    @property
    def root(self) -> Node:
        return self.nodes[0]

    def __len__(self) -> int:
        return len(self.nodes)

    def __iter__(self) -> Iterator[Node]:
        return iter(self.nodes)

    def __getitem__(self, node_id: int) -> Node:
        return self.nodes[node_id]

    def add_child(self, parent_id: int, **fields) -> Node:
        """Append a child of ``parent_id``; ``fields`` as for :class:`Node`."""
        parent = self.nodes[parent_id]
        node = Node(id=len(self.nodes), parent=parent_id, depth=parent.depth + 1, **fields)
        self.nodes.append(node)
        parent.children.append(node.id)
        if node.is_goal:
            self.goal_ids.append(node.id)
        if node.failed:
            self.failed_count += 1
        return node

    def mark(self) -> TreeMark:
        """Where the tree stands now, for :meth:`rewind` (a speculative search grows
        the tree ahead of an outcome and may have to take it back)."""
        return TreeMark(len(self.nodes),
                        tuple((len(n.children), n.times_selected, n.locked) for n in self.nodes),
                        len(self.goal_ids), self.failed_count)

    def rewind(self, mark: TreeMark) -> None:
        """Remove every node added since ``mark`` and restore the children, selection
        counts and locks of the nodes before it. Their trajectories stay as they are
        (a deferred shortening may have replaced one since: it holds either way)."""
        del self.nodes[mark.size:]
        for node, (n_children, times_selected, locked) in zip(self.nodes, mark.node_fields,
                                                              strict=True):
            del node.children[n_children:]
            node.times_selected, node.locked = times_selected, locked
        del self.goal_ids[mark.goals:]
        self.failed_count = mark.failed_count
        self.rewinds += 1

    def path_to(self, node_id: int) -> list[int]:
        """Node ids from the root to ``node_id`` inclusive."""
        path = []
        cur: int | None = node_id
        while cur is not None:
            path.append(cur)
            cur = self.nodes[cur].parent
        return path[::-1]

    def subtree(self, node_id: int) -> list[int]:
        """Ids of ``node_id`` and all its descendants."""
        out, stack = [], [node_id]
        while stack:
            cur = stack.pop()
            out.append(cur)
            stack.extend(self.nodes[cur].children)
        return out

    def edges_by_status(self) -> dict[EdgeStatus, int]:
        """How many edges (non-root nodes) have each status."""
        counts = dict.fromkeys(EdgeStatus, 0)
        for node in self.nodes[1:]:
            counts[node.status] += 1
        return counts

    @property
    def solved(self) -> bool:
        return bool(self.goal_ids)

    def solution(self) -> list[int]:
        """Path root -> first goal node found (empty when unsolved)."""
        return self.path_to(self.goal_ids[0]) if self.goal_ids else []

    def max_depth(self, *, succeeded_only: bool = True) -> int:
        return max(
            (n.depth for n in self.nodes if not succeeded_only or not n.failed), default=0
        )

    def signature(self) -> list[tuple]:
        """Node-by-node signature; equal signatures mean identical trees."""
        return [n.signature() for n in self.nodes]
