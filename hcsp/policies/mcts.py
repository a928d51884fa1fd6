"""MCTS for configuration space planning (thesis ch. 5), with incremental statistics.

Each state S has a Beta distribution over P(S → end) (eq. 5.3):

* a failed sample or a dead end has mean 0, a goal state mean 1;
* otherwise ``α = μ_prior + Σ_c E[c]``, ``β = (1 − μ_prior) + N − Σ_c E[c]``
  over its N children (failed ones included);
* ``μ_prior`` comes from S's relatives at its depth (§5.2): siblings, then
  cousins, recursively, Jeffreys' 0.5 at the top (:func:`cousin_prior`).

Selection is global (our reading of §5.1: "at each step the algorithm must
choose a state to sample from"): every expandable state competes by
Bayes-UCT2 (eq. 5.2), ``μ + sqrt(2 ln(t) σ²)``, t the iteration.

Cost. Priors and means depend on each other across the whole tree, so an
exact update after each sample is O(nodes). Instead, statistics are kept as
running group sums and updated incrementally: after a sample, the new node's
ancestors are updated exactly, up to ``sibling_refresh`` of its siblings get
fresh priors, and ``sweep`` further nodes (round robin over the tree) are
refreshed, so every value converges to the fixed point of the equations.
Before each choice the winner is refreshed from the current sums and the
arg-max asked again until the winner is fresh (lazy validation, as in a lazy
greedy priority queue), so no choice rests on a stale prior. The arg-max is
exact and sub-linear (:class:`~hcsp.policies.topk.UpperBoundIndex`). An
iteration costs O(depth · changed nodes) plus O(nodes / 512) for the bounds.
``tests/policies/test_mcts.py`` checks convergence against a direct
evaluation of the equations.

Parallel search (§7.1.1, :mod:`hcsp.parallel`) keeps several expansions in
flight; :meth:`MCTSPolicy.add_pending` counts each in its source's score as
one more child until its outcome is observed — a *virtual visit*: σ shrinks,
μ stays, so only the exploration term drops (as in WU-UCT). With nothing
pending the arithmetic is the one above, bit for bit.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from hcsp.core.policy import Candidate, Policy, Selection
from hcsp.core.tree import TrajectoryTree
from hcsp.policies.formulas import cousin_prior, relative_levels
from hcsp.policies.topk import UpperBoundIndex


class MCTSPolicy(Policy):
    """Bayes-UCT2 over Beta distributions with sibling → cousin priors.

    Keyword Args:
        stop_at_repeat: where the prior recursion meets a group with no new
            relatives: stop with Jeffreys' prior (True, the thesis's wording) or
            skip the group and continue up to the root (False).
        sibling_refresh: siblings whose priors are refreshed after each sample.
        sweep: nodes refreshed round robin per iteration.
        top_candidates: how many ranked candidates a Selection reports.
        validate: at most this many times per selection, the winner's prior is
            refreshed and the arg-max taken again (until the winner is fresh).
    """

    name = "mcts"

    def __init__(
        self,
        *,
        stop_at_repeat: bool = True,
        sibling_refresh: int = 16,
        sweep: int = 16,
        top_candidates: int = 8,
        validate: int = 64,
    ) -> None:
        self.stop_at_repeat = stop_at_repeat
        self.sibling_refresh = sibling_refresh
        self.sweep = sweep
        self.top_candidates = top_candidates
        self.validate = validate

    # -- state ---------------------------------------------------------------
    def reset(self, tree: TrajectoryTree, rng: np.random.Generator) -> None:
        super().reset(tree, rng)
        self.tree = tree
        self.parent: list[int] = []
        self.n_children: list[int] = []
        self.child_sum: list[float] = []
        self.value: list[float] = []
        self.prior: list[float] = []
        self.terminal: list[float | None] = []
        self.groups: list[tuple[int, ...]] = []  # group id per level k = 1..depth
        self.g_sum: list[float] = []
        self.g_count: list[int] = []
        self.g_index: dict[tuple[int, int], int] = {}
        self._sibling_cursor: dict[int, int] = {}
        self._sweep_cursor = 0
        self._last_t = 1
        self.expandable: list[bool] = []
        self._pending: dict[int, int] = {}  # node id -> expansions in flight (parallel search)
        self.index = UpperBoundIndex()
        self._changes: list[float] | None = [] if getattr(self, "_tracking", False) else None
        self._add_node(tree, 0)

    def _sync(self, node_id: int) -> None:
        """Tell the score index a node's μ, σ or expandability changed."""
        mu = self.value[node_id]
        n = self.n_children[node_id]
        pending = self._pending.get(node_id) if self._pending else None
        if pending:  # each expansion in flight counts as one more child (add_pending)
            n += pending
        sigma = math.sqrt(max(mu * (1.0 - mu), 0.0) / (n + 2.0))
        self.index.set(node_id, mu, sigma, self.expandable[node_id])
        if self._changes is not None:  # flat, so no tuple per change for the GC to track
            self._changes += (node_id, mu, sigma)

    def _terminal_value(self, node) -> float | None:
        if node.is_goal:
            return 1.0
        if node.failed or node.dead_end:
            return 0.0
        return None

    def _add_node(self, tree: TrajectoryTree, node_id: int) -> None:
        node = tree[node_id]
        parent = -1 if node.parent is None else node.parent
        groups: list[int] = []
        anc = parent
        while anc >= 0:
            key = (anc, node.depth)
            gid = self.g_index.get(key)
            if gid is None:
                gid = len(self.g_sum)
                self.g_index[key] = gid
                self.g_sum.append(0.0)
                self.g_count.append(0)
            groups.append(gid)
            anc = self.parent[anc]
        self.parent.append(parent)
        self.n_children.append(0)
        self.child_sum.append(0.0)
        self.groups.append(tuple(groups))
        self.terminal.append(self._terminal_value(node))
        for gid in groups:
            self.g_count[gid] += 1
        self.prior.append(self._compute_prior(node_id, own_value=0.0))
        v = self.terminal[node_id]
        v = self.prior[node_id] if v is None else v
        self.value.append(v)
        for gid in groups:
            self.g_sum[gid] += v
        self.expandable.append(node.expandable)
        self._sync(node_id)

    # -- formulas over the running sums --------------------------------------
    def _compute_prior(self, node_id: int, *, own_value: float) -> float:
        gids = self.groups[node_id]
        sums = [self.g_sum[g] for g in gids]
        counts = [self.g_count[g] for g in gids]
        levels = relative_levels(sums, counts, own_value, stop_at_repeat=self.stop_at_repeat)
        return cousin_prior(levels)

    def _own_value(self, node_id: int) -> float:
        t = self.terminal[node_id]
        if t is not None:
            return t
        return (self.prior[node_id] + self.child_sum[node_id]) / (1.0 + self.n_children[node_id])

    def _set_value(self, node_id: int, v: float, dirty: dict[int, float]) -> None:
        """Store a node's new mean and queue its parent for an update."""
        delta = v - self.value[node_id]
        if delta == 0.0:
            return
        self.value[node_id] = v
        self._sync(node_id)
        for gid in self.groups[node_id]:
            self.g_sum[gid] += delta
        p = self.parent[node_id]
        if p >= 0:
            self.child_sum[p] += delta
            dirty[p] = 0.0

    def _propagate(self, dirty: dict[int, float]) -> None:
        """Recompute queued nodes' means, deepest first, up to the root."""
        depth = self.tree.nodes
        while dirty:
            node_id = max(dirty, key=lambda i: depth[i].depth)
            del dirty[node_id]
            self._set_value(node_id, self._own_value(node_id), dirty)

    def _refresh(self, node_id: int, dirty: dict[int, float]) -> None:
        """Recompute one node's prior from its relatives, then its mean."""
        if self.parent[node_id] < 0:
            return
        self.prior[node_id] = self._compute_prior(node_id, own_value=self.value[node_id])
        self._set_value(node_id, self._own_value(node_id), dirty)

    # -- policy interface -----------------------------------------------------
    def observe(self, tree: TrajectoryTree, node_id: int) -> None:
        self._add_node(tree, node_id)
        p = self.parent[node_id]
        dirty: dict[int, float] = {}
        self.n_children[p] += 1
        self.child_sum[p] += self.value[node_id]
        self.expandable[p] = tree[p].expandable
        self._sync(p)
        dirty[p] = 0.0
        # siblings: the group that changed most
        siblings = tree[p].children
        if len(siblings) > 1:
            k = min(self.sibling_refresh, len(siblings) - 1)
            start = self._sibling_cursor.get(p, 0)
            for j in range(k):
                sib = siblings[(start + j) % len(siblings)]
                if sib != node_id:
                    self._refresh(sib, dirty)
            self._sibling_cursor[p] = (start + k) % len(siblings)
        # round-robin sweep over the whole tree
        n = len(self.value)
        for _ in range(min(self.sweep, n)):
            self._refresh(self._sweep_cursor % n, dirty)
            self._sweep_cursor = (self._sweep_cursor + 1) % n
        self._propagate(dirty)

    def add_pending(self, tree: TrajectoryTree, node_id: int) -> None:
        """Until its outcome is observed, a pending expansion of ``node_id`` counts in
        that node's *score* as one more child of its own mean (a virtual visit): with
        P pending, ``σ' = sqrt(μ(1 − μ)/(N + P + 2))`` and μ stays. The next
        selection thus spreads to other states unless this one still wins. The
        statistics other nodes read (means, priors, group sums) are untouched, so
        removing the last pending count restores the node's score exactly."""
        self._pending[node_id] = self._pending.get(node_id, 0) + 1
        self._sync(node_id)

    def remove_pending(self, tree: TrajectoryTree, node_id: int) -> None:
        left = self._pending.get(node_id, 0) - 1
        if left > 0:
            self._pending[node_id] = left
        else:
            self._pending.pop(node_id, None)
        self._sync(node_id)

    def on_locked(self, tree: TrajectoryTree, node_ids: Sequence[int]) -> None:
        for i in node_ids:
            self.expandable[i] = False
            self.index.disable(i)

    @staticmethod
    def exploration_coefficient(t: int) -> float:
        """sqrt(2 ln t): eq. 5.2's μ + sqrt(2 ln(t) σ²) is μ + coefficient·σ."""
        return math.sqrt(2.0 * math.log(max(t, 1)))

    def scores(self, t: int) -> np.ndarray:
        """Every node's Bayes-UCT2 score at iteration t (−inf: not expandable)."""
        return self.index.scores(self.exploration_coefficient(t))

    def select(self, tree: TrajectoryTree, iteration: int) -> Selection | None:
        self._last_t = iteration
        coef = self.exploration_coefficient(iteration)
        # The winner's prior may be stale (its cousins changed since its last
        # refresh): refresh it from the current group sums and ask again until
        # the winner is fresh, so no choice rests on an out-of-date prior.
        self.validations = 0
        for _ in range(self.validate):
            top = self.index.top(coef, 1)
            if not top:
                return None
            best = top[0][1]
            before = self.value[best]
            dirty: dict[int, float] = {}
            self._refresh(best, dirty)
            self._propagate(dirty)
            self.validations += 1
            if abs(self.value[best] - before) <= 1e-12:
                break
        top = self.index.top(coef, self.top_candidates)
        if not top:
            return None
        best = top[0][1]
        cands = [Candidate(i, self._weights(i, score), chosen=(i == best)) for score, i in top]
        return Selection(best, "bayes-ucb2", tuple(cands))

    def _weights(self, i: int, score: float) -> dict[str, float]:
        mu = self.value[i]
        n = self.n_children[i]
        if self.terminal[i] is not None:  # failed / dead end (0) or goal (1): settled
            alpha, beta = mu * (1.0 + n), (1.0 - mu) * (1.0 + n)
        else:
            alpha = self.prior[i] + self.child_sum[i]
            beta = (1.0 - self.prior[i]) + n - self.child_sum[i]
        return {
            "alpha": alpha,
            "beta": beta,
            "mu": mu,
            "sigma": math.sqrt(max(mu * (1.0 - mu) / (n + 2.0), 0.0)),
            "score": score,
            "prior": self.prior[i],
            "children": float(n),
        }

    def track_changes(self) -> bool:
        self._tracking = True
        if getattr(self, "_changes", None) is None:
            n = self.index.size if hasattr(self, "index") else 0
            self._changes = [x for i in range(n)
                             for x in (i, float(self.index.mu[i]), float(self.index.sigma[i]))]
        return True

    def drain_changes(self) -> list[float] | None:
        if self._changes is None:
            return None
        changes, self._changes = self._changes, []
        return changes

    def value_arrays(self) -> tuple[np.ndarray, np.ndarray]:
        """μ (posterior mean) and σ of every node, by node id (the score index's copies)."""
        n = self.index.size
        return self.index.mu[:n].copy(), self.index.sigma[:n].copy()

    def node_stats(self, node_id: int) -> dict[str, float]:
        if node_id >= len(self.value):
            return {}
        coef = self.exploration_coefficient(self._last_t)
        mu = self.value[node_id]
        sigma = math.sqrt(max(mu * (1.0 - mu), 0.0) / (self.n_children[node_id] + 2.0))
        score = mu + coef * sigma if self.expandable[node_id] else -math.inf
        stats = self._weights(node_id, score)
        stats["visits"] = float(self.tree[node_id].times_selected)
        return stats
