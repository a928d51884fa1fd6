"""The baseline strategies of thesis §2.2 item 2: random and normalized.

* random: every expandable state equally likely.
* normalized: a state is chosen with probability ∝ 1 / (1 + times selected),
  which "promotes selection of underexplored edges".
"""

from __future__ import annotations

import numpy as np

from hcsp.core.policy import Candidate, Policy, Selection
from hcsp.core.tree import TrajectoryTree


def normalized_weights(times_selected: np.ndarray) -> np.ndarray:
    """Selection probabilities ∝ 1 / (1 + times selected), summing to 1."""
    w = 1.0 / (1.0 + np.asarray(times_selected, dtype=np.float64))
    return w / w.sum()


class _WeightedPolicy(Policy):
    """Samples an expandable node with probability ∝ a per-node weight."""

    rule = "weighted"
    top_candidates = 8

    def reset(self, tree: TrajectoryTree, rng: np.random.Generator) -> None:
        super().reset(tree, rng)
        self._ids: list[int] = []  # expandable node ids
        self._pos: dict[int, int] = {}
        self._sel = np.zeros(1024)
        self._consider(tree, 0)

    def _consider(self, tree: TrajectoryTree, node_id: int) -> None:
        if tree[node_id].expandable and node_id not in self._pos:
            pos = len(self._ids)
            self._pos[node_id] = pos
            self._ids.append(node_id)
            if len(self._ids) > len(self._sel):
                self._sel = np.concatenate([self._sel, np.zeros(len(self._sel))])
            self._sel[pos] = 0.0

    def _drop(self, node_id: int) -> None:
        pos = self._pos.pop(node_id, None)
        if pos is None:
            return
        last = self._ids.pop()
        last_sel = self._sel[len(self._ids)]
        if last != node_id:
            self._ids[pos] = last
            self._pos[last] = pos
            self._sel[pos] = last_sel

    def observe(self, tree: TrajectoryTree, node_id: int) -> None:
        self._consider(tree, node_id)

    def on_locked(self, tree: TrajectoryTree, node_ids) -> None:
        for i in node_ids:
            self._drop(i)

    def _probabilities(self, counts: np.ndarray) -> np.ndarray:
        raise NotImplementedError

    def select(self, tree: TrajectoryTree, iteration: int) -> Selection | None:
        n = len(self._ids)
        if n == 0:
            return None
        counts = self._sel[:n]
        probs = self._probabilities(counts)
        pick = int(np.searchsorted(np.cumsum(probs), self.rng.random() * probs.sum(), "right"))
        pick = min(pick, n - 1)
        self._sel[pick] += 1
        chosen = self._ids[pick]
        k = min(self.top_candidates, n)
        top = np.argsort(-probs, kind="stable")[:k].tolist()
        if pick not in top:
            top = [pick, *top[: k - 1]]
        cands = tuple(
            Candidate(
                self._ids[j],
                {"probability": float(probs[j]), "times_selected": float(counts[j])},
                chosen=(j == pick),
            )
            for j in top
        )
        return Selection(chosen, self.rule, cands)

    def node_stats(self, node_id: int) -> dict[str, float]:
        pos = self._pos.get(node_id)
        if pos is None:
            return {}
        n = len(self._ids)
        probs = self._probabilities(self._sel[:n])
        return {"probability": float(probs[pos]), "times_selected": float(self._sel[pos])}


class RandomPolicy(_WeightedPolicy):
    """Uniform over expandable states."""

    name = "random"
    rule = "uniform"

    def _probabilities(self, counts: np.ndarray) -> np.ndarray:
        return np.full(len(counts), 1.0 / len(counts))


class NormalizedPolicy(_WeightedPolicy):
    """Probability inversely proportional to how often a state was selected."""

    name = "normalized"
    rule = "1/(1+selected)"

    def _probabilities(self, counts: np.ndarray) -> np.ndarray:
        return normalized_weights(counts)
