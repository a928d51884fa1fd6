"""Exact top-k of ``μ + k·σ`` over a growing set, without rescoring everything.

Bayes-UCT2 (eq. 5.2) ranks every expandable state by ``μ + sqrt(2 ln t)·σ``.
The coefficient ``sqrt(2 ln t)`` grows every iteration, so a plain heap goes
stale. :class:`UpperBoundIndex` splits the items into blocks and keeps, per
block, an *upper bound* of its best score at the coefficient it was last
evaluated with, and an upper bound of its largest σ. Because ``μ + k·σ`` grows
by at most ``Δk·max σ`` when k grows, ``bound + Δk·σ_max`` bounds the block at
any later k. A query evaluates blocks in order of their bounds and stops when
no remaining block can beat the k-th best found: the answer is exact (ties go
to the lower index, as ``numpy.argmax`` does) and costs O(blocks) plus a few
block evaluations instead of O(items).
"""

from __future__ import annotations

import numpy as np


class UpperBoundIndex:
    """Items with (μ, σ, enabled); answers exact top-k of ``μ + coef·σ``.

    Keyword Args:
        block: items per block (a power of two is not required).
        capacity: initial capacity (grows by doubling).
    """

    def __init__(self, *, block: int = 512, capacity: int = 1024) -> None:
        self.block = block
        self.size = 0
        self.mu = np.zeros(capacity)
        self.sigma = np.zeros(capacity)
        self.enabled = np.zeros(capacity, dtype=bool)
        nb = capacity // block + 1
        self.b_bound = np.full(nb, -np.inf)
        self.b_coef = np.zeros(nb)
        self.b_sigma = np.zeros(nb)

    def _grow(self, size: int) -> None:
        cap = len(self.mu)
        if size <= cap:
            return
        new = max(size, 2 * cap)
        self.mu = np.concatenate([self.mu, np.zeros(new - cap)])
        self.sigma = np.concatenate([self.sigma, np.zeros(new - cap)])
        self.enabled = np.concatenate([self.enabled, np.zeros(new - cap, dtype=bool)])
        nb = new // self.block + 1
        extra = nb - len(self.b_bound)
        self.b_bound = np.concatenate([self.b_bound, np.full(extra, -np.inf)])
        self.b_coef = np.concatenate([self.b_coef, np.zeros(extra)])
        self.b_sigma = np.concatenate([self.b_sigma, np.zeros(extra)])

    def set(self, i: int, mu: float, sigma: float, enabled: bool) -> None:
        """Add item ``i`` (``i <= size``) or change it."""
        if i >= self.size:
            self._grow(i + 1)
            self.size = i + 1
        self.mu[i] = mu
        self.sigma[i] = sigma
        self.enabled[i] = enabled
        if enabled:
            b = i // self.block
            score = mu + self.b_coef[b] * sigma
            if score > self.b_bound[b]:
                self.b_bound[b] = score
            if sigma > self.b_sigma[b]:
                self.b_sigma[b] = sigma

    def disable(self, i: int) -> None:
        self.enabled[i] = False  # bounds stay valid (they only over-estimate)

    def scores(self, coef: float) -> np.ndarray:
        """Every item's score (−inf when disabled): O(items), for inspection."""
        s = self.mu[: self.size] + coef * self.sigma[: self.size]
        return np.where(self.enabled[: self.size], s, -np.inf)

    def _evaluate(self, b: int, coef: float) -> tuple[np.ndarray, np.ndarray]:
        lo, hi = b * self.block, min((b + 1) * self.block, self.size)
        s = self.mu[lo:hi] + coef * self.sigma[lo:hi]
        on = self.enabled[lo:hi]
        s = np.where(on, s, -np.inf)
        self.b_coef[b] = coef
        self.b_bound[b] = s.max() if hi > lo else -np.inf
        self.b_sigma[b] = self.sigma[lo:hi][on].max() if on.any() else 0.0
        return s, np.arange(lo, hi)

    def top(self, coef: float, k: int = 1) -> list[tuple[float, int]]:
        """The ``k`` best ``(score, index)`` pairs, best first (finite scores only)."""
        nb = (self.size + self.block - 1) // self.block
        if nb == 0:
            return []
        bound = self.b_bound[:nb] + np.maximum(coef - self.b_coef[:nb], 0.0) * self.b_sigma[:nb]
        order = np.argsort(-bound, kind="stable")
        best: list[tuple[float, int]] = []
        for b in order.tolist():
            if not np.isfinite(bound[b]):
                break
            # the slack absorbs rounding in the bound (a tie must still be seen)
            if len(best) >= k and bound[b] < best[-1][0] - 1e-9:
                break
            s, idx = self._evaluate(b, coef)
            finite = np.isfinite(s)
            if not finite.any():
                continue
            s, idx = s[finite], idx[finite]
            if len(s) > k:
                part = np.argsort(-s, kind="stable")[:k]  # ties: lower index first
                s, idx = s[part], idx[part]
            best.extend(zip(s.tolist(), idx.tolist(), strict=True))
            best.sort(key=lambda p: (-p[0], p[1]))
            del best[k:]
        return best
