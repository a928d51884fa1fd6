"""The executing robot on the trajectory tree (thesis §6.1): a position and a clock.

The robot is always at a point of the tree — on a node, or part-way along an
edge towards a neighbour. Each time it reaches a node it asks its
:class:`TraversalPolicy` where to head and starts along the first edge of the
tree path there (or waits). Edges are reversible and take their trajectory's
``duration_s`` either way (virtual steps take no time). It only ever moves
along succeeded edges: every node it heads for is reached, and so is every
node on the tree path between two reached nodes.

Planning and execution share one clock: :meth:`Executor.advance` moves the
robot by the time a planning iteration took (measured, or modelled for a
benchmark). The planner is not told where the robot is. Once the tree holds a
solution every policy heads for its goal node; :meth:`Executor.finish` then
runs the clock until the robot gets there and says how long that took — the
execution time after planning that Fig. 6.3 compares.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from hcsp.core.tree import TrajectoryTree
from hcsp.execution.traversal import (
    TreeShape,
    average_branching,
    choose_target,
    greedy_target,
    next_hop,
)


class TraversalPolicy:
    """Where the robot heads while the solution is not known (the root by default)."""

    name = "conservative"

    def target(self, shape: TreeShape, at: int) -> int:
        return 0


class Conservative(TraversalPolicy):
    """§6.1.1: wait at the root until a complete path exists."""


class Greedy(TraversalPolicy):
    """§6.1.2: towards the reached node farthest from the root."""

    name = "greedy"

    def target(self, shape: TreeShape, at: int) -> int:
        return greedy_target(shape, at)


@dataclass
class MinExpectedTraversals(TraversalPolicy):
    """§6.1.3 with a fixed ``b`` (``math.inf`` allowed) or, with ``b=None``, the tree's
    current average branching factor (the thesis's dynamic b); ``lam`` weighs |c − s|."""

    b: float | None = None
    lam: float = 0.0
    b_used: list[float] = field(default_factory=list)

    @property
    def name(self) -> str:  # type: ignore[override]
        return "dynamic" if self.b is None else f"b={self.b:g}"

    def target(self, shape: TreeShape, at: int) -> int:
        b = average_branching(shape) if self.b is None else self.b
        self.b_used.append(b)
        return choose_target(shape, at, b=b, lam=self.lam)


@dataclass
class Move:
    """An edge the robot traversed: from node ``a`` to its neighbour ``b``, ending at ``t``."""

    a: int
    b: int
    t: float


class Executor:
    """The robot on ``tree`` following ``policy``; the clock starts at 0 s at the root."""

    def __init__(self, tree: TrajectoryTree, policy: TraversalPolicy) -> None:
        self.tree = tree
        self.policy = policy
        self.clock = 0.0
        self.at = 0  # the node the robot is at, or left from
        self.toward: int | None = None  # the neighbour it is moving to
        self.remaining = 0.0  # seconds left on the current edge
        self.moves: list[Move] = []
        self.known: int | None = None
        self._shape: TreeShape | None = None
        self._shape_size = -1

    # -- geometry of the tree ---------------------------------------------------
    def shape(self) -> TreeShape:
        """The tree as the robot knows it: the first :attr:`known` nodes."""
        n = len(self.tree) if self.known is None else min(self.known, len(self.tree))
        if self._shape is None or self._shape_size != n:
            self._shape = TreeShape.of(self.tree, n=n)
            self._shape_size = n
        return self._shape

    def _solution_goal(self) -> int | None:
        n = len(self.tree) if self.known is None else self.known
        goals = [g for g in self.tree.goal_ids if g < n]
        return goals[0] if goals else None

    def edge_duration(self, a: int, b: int) -> float:
        """Seconds to traverse the edge between neighbours ``a`` and ``b`` (either way)."""
        child = b if self.tree[b].parent == a else a
        traj = self.tree[child].trajectory
        return 0.0 if traj is None else float(traj.duration_s)

    def target(self) -> int:
        """Where the robot heads now: the first known goal once there is one, else the
        policy's choice."""
        goal = self._solution_goal()
        return self.policy.target(self.shape(), self.at) if goal is None else goal

    @property
    def at_goal(self) -> bool:
        goal = self._solution_goal()
        return self.toward is None and goal is not None and self.at == goal

    # -- the clock --------------------------------------------------------------
    def advance(self, dt: float, *, known: int | None = None) -> None:
        """Let ``dt`` seconds pass (a planning iteration): move and decide at nodes.

        ``known``: only nodes with smaller ids exist for the robot during these
        seconds (what the tree held when the iteration began); None: all.
        """
        self.known = known
        budget = float(dt)
        while True:
            if self.toward is None:
                hop = next_hop(self.shape(), self.at, self.target())
                if hop == self.at:
                    self.clock += budget
                    return
                self.toward = hop
                self.remaining = self.edge_duration(self.at, hop)
            if self.remaining > budget:
                self.remaining -= budget
                self.clock += budget
                return
            budget -= self.remaining
            self.clock += self.remaining
            self.moves.append(Move(self.at, self.toward, self.clock))
            self.at, self.toward, self.remaining = self.toward, None, 0.0

    def finish(self) -> float:
        """Run the clock until the robot stands at the solution's goal; the seconds it took.

        Raises:
            ValueError: the tree holds no solution.
        """
        self.known = None
        if not self.tree.solved:
            raise ValueError("no solution to execute")
        start = self.clock
        while not self.at_goal:
            if self.toward is None:
                hop = next_hop(self.shape(), self.at, self.target())
                if hop == self.at:
                    raise RuntimeError("the robot cannot progress towards the goal")
                self.toward, self.remaining = hop, self.edge_duration(self.at, hop)
            self.clock += self.remaining
            self.moves.append(Move(self.at, self.toward, self.clock))
            self.at, self.toward, self.remaining = self.toward, None, 0.0
        return self.clock - start

    def traversals_since(self, t: float) -> int:
        """Edges completed after time ``t``."""
        return sum(1 for m in self.moves if m.t > t)
