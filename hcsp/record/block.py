"""Iterations as arrays, and the per-iteration figures derived from them.

The recorder's hot path only appends plain numbers to lists; at a flush they
become a :class:`Block`, whose raw changes (node, μ, σ) go to the file as they
are, and :func:`block_metrics` gives the run's metrics. The reader turns the
whole recorded run into one :class:`Block` and :func:`block_stats` derives
each changed node's α, β, score and visit count *as of its iteration*. Counts
that carry from one block to the next (children, visits, failures) live in
:class:`Counts`, so any split into blocks gives the same figures.
"""

from __future__ import annotations

from array import array
from dataclasses import dataclass, field

import numpy as np

_NEVER = np.iinfo(np.int64).max


@dataclass(frozen=True)
class Block:
    """Iterations of one flush (arrays of equal length unless noted).

    Attributes:
        its: iteration numbers.
        times: the planner's accumulated time after each (s).
        selected: the node the policy selected (−1: none).
        new: the node the iteration added (−1: none).
        step_s: each iteration's duration (s).
        change_counts: how many rows of ``changes`` belong to each iteration
            (−1: the policy tracks no values).
        changes: ``(m, 3)`` rows ``(node id, μ, σ)`` in order; a node changed
            twice in one iteration keeps its last row.
    """

    its: np.ndarray
    times: np.ndarray
    selected: np.ndarray
    new: np.ndarray
    step_s: np.ndarray
    change_counts: np.ndarray
    changes: np.ndarray

    def times_of(self, iterations: np.ndarray) -> np.ndarray:
        """The planning time (s) after each of ``iterations`` (int array): its entry in
        :attr:`times`, or for an iteration the block lacks, that of the block's last
        iteration before it (the first's for one before them all)."""
        at = np.searchsorted(self.its, np.asarray(iterations, dtype=np.int64), side="right") - 1
        return self.times[np.maximum(at, 0)]

    @classmethod
    def from_lists(cls, its: list[int], times: list[float], selected: list[int], new: list[int],
                   step_s: list[float], change_counts: list[int], changes: list[float]) -> Block:
        return cls(
            np.asarray(its, dtype=np.int64), np.asarray(times, dtype=float),
            np.asarray(selected, dtype=np.int64), np.asarray(new, dtype=np.int64),
            np.asarray(step_s, dtype=float), np.asarray(change_counts, dtype=np.int64),
            np.asarray(changes, dtype=float).reshape(-1, 3),
        )


class StepBuffer:
    """The per-iteration numbers the recorder's hot path appends, until a flush takes them
    as a :class:`Block`.

    Typed ``array.array`` buffers: an append stores the raw number (no object kept
    alive, no container for the garbage collector to walk while the planner runs)
    and :meth:`take` reads them with ``np.frombuffer``. The arrays are emptied in
    place, so their bound ``append`` methods stay valid across flushes.

    Attributes:
        its, selected, new, change_counts: int64 per iteration (see :class:`Block`).
        step_s: float64 per iteration (s).
        changes: float64, the policy's flat ``(node id, μ, σ)`` triples in order.
    """

    def __init__(self) -> None:
        self.its = array("q")
        self.selected = array("q")
        self.new = array("q")
        self.step_s = array("d")
        self.change_counts = array("q")
        self.changes = array("d")

    def __len__(self) -> int:
        return len(self.its)

    def take(self, planning_time_s: float) -> Block:
        """The buffered iterations as a :class:`Block` (emptying the buffers).

        ``times`` is ``planning_time_s`` (the time before the first buffered
        iteration) plus the running sum of ``step_s``, added one by one as a
        running total of the steps would be (``np.cumsum`` adds sequentially).
        """
        def take(buf: array) -> np.ndarray:
            out = np.frombuffer(buf, dtype=np.int64 if buf.typecode == "q" else np.float64)
            out = out.copy()  # the view released before the buffer is emptied
            del buf[:]
            return out

        step_s = take(self.step_s)
        times = np.cumsum(np.concatenate([[planning_time_s], step_s]))[1:]
        return Block(take(self.its), times, take(self.selected), take(self.new), step_s,
                     take(self.change_counts), take(self.changes).reshape(-1, 3))


@dataclass
class Counts:
    """What carries across blocks, indexed by node id."""

    children: np.ndarray = field(default_factory=lambda: np.zeros(0))
    visits: np.ndarray = field(default_factory=lambda: np.zeros(0))
    open: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=bool))
    lock_it: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=np.int64))
    failed: int = 0
    best_depth: int = 0
    root_mu: float = float("nan")

    def grow(self, n: int) -> None:
        if n <= len(self.children):
            return
        size = max(n, 2 * len(self.children), 64)
        for name, fill in (("children", 0.0), ("visits", 0.0), ("open", False),
                           ("lock_it", _NEVER)):
            old = getattr(self, name)
            grown = np.full(size, fill, dtype=old.dtype)
            grown[: len(old)] = old
            setattr(self, name, grown)

    def add_nodes(self, ids: np.ndarray, can_grow: np.ndarray,
                  locks: list[tuple[int, tuple[int, ...]]]) -> None:
        """Note new nodes ``ids`` (``can_grow``: not failed, not a goal, with options:
        could a policy grow them?) and checkpoint locks (iteration, ids)."""
        if len(ids):
            self.grow(int(ids[-1]) + 1)
            self.open[ids] = can_grow
        for it, locked in locks:
            idx = np.asarray(locked, dtype=np.int64)
            self.lock_it[idx] = np.minimum(self.lock_it[idx], it)


def events_up_to(event_node: np.ndarray, event_k: np.ndarray, node: np.ndarray,
                 k: np.ndarray) -> np.ndarray:
    """For each query (node, k): how many events (event_node, event_k) name that node
    with event_k <= k (int arrays; k < 2**32)."""
    if not len(event_node):
        return np.zeros(len(node))
    scale = np.int64(1) << 32
    keys = np.sort(event_node.astype(np.int64) * scale + event_k)
    hi = np.searchsorted(keys, node * scale + k, side="right")
    lo = np.searchsorted(keys, node * scale, side="left")
    return (hi - lo).astype(float)


def beta_stats(mu: np.ndarray, sigma: np.ndarray, children: np.ndarray, expandable: np.ndarray,
               coefficient: float | np.ndarray) -> dict[str, np.ndarray]:
    """α, β and the Bayes-UCT2 score of nodes with posterior mean μ and n children.

    The policy's posterior of a node's success is Beta(α, β) with α + β = n + 1
    (its prior counts once, each child once) and mean μ, so α = μ(n + 1) and
    β = (1 − μ)(n + 1); the score is μ + coefficient·σ for expandable nodes and
    −∞ otherwise (eq. 5.2 with coefficient sqrt(2 ln t)).
    """
    total = children + 1.0
    score = np.where(expandable, mu + coefficient * sigma, -np.inf)
    return {"alpha": mu * total, "beta": (1.0 - mu) * total, "score": score}


def _change_rows(block: Block) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """(step index, node id, μ, σ) of every change, one per (step, node), sorted by both."""
    counts = block.change_counts
    untracked = counts < 0
    rows = block.changes
    ks = np.repeat(np.arange(len(counts)), np.maximum(counts, 0))
    if untracked.any():  # no values: the selected node, for its visit count
        pick = untracked & (block.selected >= 0)
        extra_k = np.flatnonzero(pick)
        extra = np.column_stack([block.selected[pick], np.full((len(extra_k), 2), np.nan)])
        rows = np.vstack([rows, extra])
        ks = np.concatenate([ks, extra_k])
    key = ks * (np.int64(1) << 32) + rows[:, 0].astype(np.int64)
    _, last = np.unique(key[::-1], return_index=True)  # sorted by (k, id)
    keep = len(key) - 1 - last
    return ks[keep], rows[keep, 0].astype(np.int64), rows[keep, 1], rows[keep, 2]


def root_changes(block: Block) -> np.ndarray:
    """Per iteration of ``block``, the root's last changed μ in it (NaN: unchanged)."""
    counts = block.change_counts
    out = np.full(len(counts), np.nan)
    ks = np.repeat(np.arange(len(counts)), np.maximum(counts, 0))
    is_root = block.changes[:, 0] == 0
    k, mu = ks[is_root], block.changes[is_root, 1]
    if len(k):
        last = np.r_[k[1:] != k[:-1], True]
        out[k[last]] = mu[last]
    return out


@dataclass(frozen=True)
class BlockStats:
    """The ``tree/stats`` rows of a block.

    Attributes:
        steps: indices (into the block) of the iterations with rows.
        lengths: rows per such iteration.
        columns: node_id, alpha, beta, mu, sigma, score, visits (all rows).
        root_mu: per iteration of the block, the root's μ if it changed (else NaN).
    """

    steps: np.ndarray
    lengths: np.ndarray
    columns: dict[str, np.ndarray]
    root_mu: np.ndarray


def block_stats(block: Block, parents: np.ndarray, counts: Counts) -> BlockStats:
    """The statistics rows of ``block`` (``parents``: every node's parent id, −1 for the
    root); advances ``counts`` past the block."""
    counts.grow(len(parents))
    k_all, id_all, mu_all, sigma_all = _change_rows(block)
    has_new = block.new >= 0
    child_of = parents[block.new[has_new]]
    child_k = np.flatnonzero(has_new)
    real = child_of >= 0
    sel_k = np.flatnonzero(block.selected >= 0)
    sel = block.selected[sel_k]
    children = counts.children[id_all] + events_up_to(child_of[real], child_k[real], id_all,
                                                      k_all)
    visits = counts.visits[id_all] + events_up_to(sel, sel_k, id_all, k_all)
    it_all = block.its[k_all]
    expandable = counts.open[id_all] & (counts.lock_it[id_all] > it_all)
    coef = np.sqrt(2.0 * np.log(np.maximum(it_all, 1)))
    stats = beta_stats(mu_all, sigma_all, children, expandable, coef)
    root = id_all == 0
    block_root = np.full(len(block.its), np.nan)
    block_root[k_all[root]] = mu_all[root]
    counts.children += np.bincount(child_of[real], minlength=len(counts.children))
    counts.visits += np.bincount(sel, minlength=len(counts.visits))
    lengths = np.bincount(k_all, minlength=len(block.its))
    steps = np.flatnonzero(lengths)
    columns = {"node_id": id_all, "alpha": stats["alpha"], "beta": stats["beta"], "mu": mu_all,
               "sigma": sigma_all, "score": stats["score"], "visits": visits}
    return BlockStats(steps, lengths[steps], columns, block_root)


def block_metrics(block: Block, first_id: int, failed: np.ndarray, depth: np.ndarray,
                  root_mu: np.ndarray, counts: Counts) -> dict[str, np.ndarray]:
    """Per iteration: nodes, failed edges, best succeeded depth, root success estimate μ₀.

    The block's new nodes are ids ``first_id, first_id + 1, ...`` with ``failed``
    and ``depth`` (arrays by new node); ``root_mu`` is the root's changed μ per
    iteration (:func:`root_changes`); advances ``counts``.
    """
    new = block.new
    k = new - first_id
    known = (new >= 0) & (k >= 0) & (k < len(failed))
    kk = np.where(known, k, 0)
    failed_step = known & failed[kk] if len(failed) else np.zeros(len(new), dtype=bool)
    depth_step = np.where(known & ~failed_step, depth[kk], 0) if len(depth) else \
        np.zeros(len(new), dtype=np.int64)
    failed_total = counts.failed + np.cumsum(failed_step)
    best_depth = np.maximum.accumulate(np.maximum(depth_step, counts.best_depth))
    n_nodes = np.maximum.accumulate(new + 1)
    root = root_mu.copy()
    if np.isnan(root[0]):
        root[0] = counts.root_mu
    seen = np.maximum.accumulate(np.where(np.isnan(root), -1, np.arange(len(root))))
    root = np.where(seen >= 0, root[np.maximum(seen, 0)], np.nan)
    counts.failed, counts.best_depth = int(failed_total[-1]), int(best_depth[-1])
    counts.root_mu = float(root[-1])
    return {"nodes": n_nodes.astype(float), "failed": failed_total.astype(float),
            "best_depth": best_depth.astype(float), "root_success": root}
