"""Trajectory-tree traversal while planning goes on (thesis §6.1): pure functions.

The tree is given as arrays over node ids (:class:`TreeShape`): parent (−1 for
the root), depth, and whether a node can be stood on (a succeeded edge leads
to it). Trajectories are reversible, so the robot can move between any two
reached nodes along the tree path; ``tree_distance`` counts those edges.

Where to head while the solution is not known:

* **conservative** (§6.1.1): stay at the root.
* **greedy** (§6.1.2): towards the reached node farthest from the root.
* **minimum expected edge traversals** (§6.1.3): towards the node ``s``
  minimising ``C(s) = λ·|c − s| + E[s → goal]``.

Our reading of E[s → goal] (the thesis's formula as printed degenerates;
docs/experiments/interleaved-execution.md shows why). Once planning completes,
a robot standing at ``s`` walks back up to the deepest node ``a`` of its root
path that lies on the solution,
then forward along the solution: ``|T₁| = depth(s) − depth(a)`` edges in the
tree and ``|T₂| = L − depth(a)`` edges still to be found. With an expected
branching factor ``b``, a reached node at depth ``j`` lies on the solution with
probability ``q^j`` (``q = 1/b``: at each level the solution continues through
this branch rather than one of the ``b`` a planner grows on average), so::

    E[s → goal] = Σ_{j < d} q^j (1 − q) (d − j + L − j) + q^d (L − d),   d = depth(s)

— the thesis's ``Σ_T p(T₂)(|T₁| + |T₂|)`` over the possible completions. ``L``
adds the same constant to every node, so it never changes a decision and is
taken as the current maximum depth. Along a chain ``E(d+1) − E(d) =
1 − 2q^{d+1}``: ``b = 1`` heads for the deepest node (greedy), ``b ≥ 2`` never
leaves the root (conservative), and ``b`` a little above 1 — what the
thesis's trees show, and what :func:`average_branching` measures — goes some
way down and waits. Traversals made while planning continues do not count
in the time after planning, so ``λ`` defaults to 0; with ``λ = 1`` (the
printed |c − s|) the robot never moves before the solution exists, whatever
``b``. Ties go to the node closest to the robot, then to the one with the
deepest descendant, then to the lowest id.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from hcsp.core.tree import EdgeStatus, TrajectoryTree


@dataclass(frozen=True)
class TreeShape:
    """The parts of a tree traversal decisions need (arrays indexed by node id).

    Attributes:
        parent: parent id, −1 for the root.
        depth: edges from the root.
        reached: a succeeded edge leads to the node (the root counts).
        goal: the node is in the hierarchy's goal set.
    """

    parent: np.ndarray
    depth: np.ndarray
    reached: np.ndarray
    goal: np.ndarray

    @classmethod
    def of(cls, tree: TrajectoryTree, *, n: int | None = None) -> TreeShape:
        """The first ``n`` nodes of ``tree`` (None: all)."""
        nodes = tree.nodes if n is None else tree.nodes[:n]
        return cls(
            np.array([-1 if n.parent is None else n.parent for n in nodes], dtype=np.int64),
            np.array([n.depth for n in nodes], dtype=np.int64),
            np.array([n.status is EdgeStatus.SUCCEEDED for n in nodes], dtype=bool),
            np.array([n.is_goal for n in nodes], dtype=bool),
        )

    def __len__(self) -> int:
        return len(self.parent)

    def path_to_root(self, node: int) -> list[int]:
        """``node``, its parent, …, the root."""
        out = [node]
        while self.parent[out[-1]] >= 0:
            out.append(int(self.parent[out[-1]]))
        return out


def tree_distance(shape: TreeShape, a: int, b: int) -> int:
    """Edges between nodes ``a`` and ``b`` along the tree (through their common ancestor)."""
    up_a = shape.path_to_root(a)
    on_a = {n: i for i, n in enumerate(up_a)}
    for j, n in enumerate(shape.path_to_root(b)):
        if n in on_a:
            return on_a[n] + j
    raise ValueError(f"nodes {a} and {b} are not in one tree")


def next_hop(shape: TreeShape, at: int, target: int) -> int:
    """The neighbour of ``at`` on the tree path to ``target`` (``at`` itself if equal)."""
    if at == target:
        return at
    up = shape.path_to_root(target)
    if at in up:  # target is below: step to the child on its root path
        return up[up.index(at) - 1]
    return int(shape.parent[at])


def average_branching(shape: TreeShape) -> float:
    """Mean number of reached children over reached nodes that have any (≥ 1; 1 for a chain)."""
    reached = np.flatnonzero(shape.reached)
    kids = np.bincount(shape.parent[reached[shape.parent[reached] >= 0]],
                       minlength=len(shape))
    internal = kids[kids > 0]
    return float(internal.mean()) if len(internal) else 1.0


def expected_to_goal(depth: int, b: float, *, levels: int) -> float:
    """``E[s → goal]`` for a reached node at ``depth`` (module docstring), ``b >= 1``
    (``math.inf``: only the root is surely on the solution)."""
    if b < 1.0:
        raise ValueError(f"branching factor b must be >= 1, got {b}")
    q = 0.0 if math.isinf(b) else 1.0 / b
    d, L = int(depth), int(levels)
    total = sum(q**j * (1.0 - q) * (d - j + L - j) for j in range(d))
    return total + q**d * (L - d)


def _deepest_below(shape: TreeShape) -> np.ndarray:
    """For each node, the largest depth among reached nodes of its subtree."""
    best = np.where(shape.reached, shape.depth, -1)
    for i in np.argsort(-shape.depth, kind="stable"):
        p = shape.parent[i]
        if p >= 0 and best[i] > best[p]:
            best[p] = best[i]
    return best


def choose_target(shape: TreeShape, at: int, *, b: float, lam: float = 0.0) -> int:
    """The reached node minimising ``λ·|at − s| + E[s → goal]`` (ties in the module docstring)."""
    reached = np.flatnonzero(shape.reached)
    levels = int(shape.depth[reached].max()) + 1
    deepest = _deepest_below(shape)
    best_key, best = None, at
    for s in reached.tolist():
        dist = tree_distance(shape, at, s)
        cost = lam * dist + expected_to_goal(int(shape.depth[s]), b, levels=levels)
        key = (round(cost, 12), dist, -int(deepest[s]), s)
        if best_key is None or key < best_key:
            best_key, best = key, s
    return best


def greedy_target(shape: TreeShape, at: int) -> int:
    """The reached node farthest from the root (ties: closest to ``at``, then lowest id)."""
    reached = np.flatnonzero(shape.reached)
    far = int(shape.depth[reached].max())
    candidates = [int(s) for s in reached if shape.depth[s] == far]
    return min(candidates, key=lambda s: (tree_distance(shape, at, s), s))
