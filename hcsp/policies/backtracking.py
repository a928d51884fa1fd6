"""The backtracking strategy of thesis §2.2 item 2.

"Edges are traversed forward until a failure occurs. Upon failure, the planner
backtracks to a preceding state and a new intermediate state is generated and
attempted. The number of edges that are backtracked increases until the
planner makes it past where it is stuck."

Our reading: the planner keeps a current state and extends it. After the
f-th consecutive failure below the deepest depth reached so far ("where it is
stuck"), it restarts from the ancestor ``f - 1`` edges above the state whose
extension failed (f = 1: try that state again). Reaching a new deepest depth
resets f.
"""

from __future__ import annotations

from hcsp.core.policy import Candidate, Policy, Selection
from hcsp.core.tree import TrajectoryTree


def backtrack_target(path: list[int], failures: int) -> int:
    """The state to retry from after ``failures`` consecutive failures.

    ``path`` runs from the root to the state whose extension failed; the
    result lies ``failures - 1`` edges above its end (never above the root).
    """
    back = max(failures - 1, 0)
    return path[max(len(path) - 1 - back, 0)]


class BacktrackingPolicy(Policy):
    name = "backtracking"

    def reset(self, tree: TrajectoryTree, rng) -> None:
        super().reset(tree, rng)
        self.current = 0
        self.failures = 0
        self.best_depth = 0

    def observe(self, tree: TrajectoryTree, node_id: int) -> None:
        node = tree[node_id]
        if node.expandable:
            self.current = node_id
            if node.depth > self.best_depth:
                self.best_depth = node.depth
                self.failures = 0
            return
        self.failures += 1
        parent = node.parent if node.parent is not None else 0
        self.current = backtrack_target(tree.path_to(parent), self.failures)

    def select(self, tree: TrajectoryTree, iteration: int) -> Selection | None:
        cur = self.current
        # a locked or exhausted state: climb until something can grow
        while cur is not None and not tree[cur].expandable:
            cur = tree[cur].parent
        if cur is None:
            expandable = [n.id for n in tree if n.expandable]
            if not expandable:
                return None
            cur = max(expandable, key=lambda i: (tree[i].depth, -i))
        self.current = cur
        weights = {"failures": float(self.failures), "depth": float(tree[cur].depth)}
        cand = Candidate(cur, weights, chosen=True)
        return Selection(cur, "backtrack", (cand,))

    def node_stats(self, node_id: int) -> dict[str, float]:
        return {"current": float(node_id == self.current), "failures": float(self.failures)}
