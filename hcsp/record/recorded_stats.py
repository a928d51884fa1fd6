"""The policy's statistics of a recorded run, as of each iteration, derived on reading.

The recorder writes only what the policy changed, as it changed it: per
iteration the rows ``(node, μ, σ)`` of ``tree/stats`` and their count in
``run/iterations`` (−1: the policy has no values). Everything else the
workbench shows per node — α, β, the Bayes-UCT2 score, the visit count — is a
function of those rows, the tree's growth (parents, new nodes, selections) and
the checkpoint locks, so the reader derives it with the recorder's own block
functions (:func:`hcsp.record.block.block_stats`) over the whole run at once.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from hcsp.record import schema as S
from hcsp.record.block import Block, Counts, block_stats


def _unit(values: list) -> list:
    """One-value rows to plain values."""
    return [v[0] if isinstance(v, list) and v else v for v in values]


def derive_stats(it_rows: dict[str, list], stat_rows: dict[str, list], nodes: Sequence[Any],
                 locks: list[tuple[int, tuple[int, ...]]],
                 committed: int) -> dict[int, dict[str, np.ndarray]]:
    """Iteration -> the statistics columns (:data:`~hcsp.record.schema.STAT_COLUMNS`) of
    the nodes whose statistics changed in it, for iterations up to ``committed``.

    Args:
        it_rows: the ``run/iterations`` columns (iteration, selected, new_node, changes).
        stat_rows: the ``tree/stats`` columns (iteration, node_id, mu, sigma; a list
            per row).
        nodes: the recorded nodes by id (``parent``, ``can_grow``).
        locks: (iteration, node ids) of each checkpoint lock.
        committed: the last complete iteration.

    Raises:
        ValueError: the change rows disagree with their counts.
    """
    its = np.asarray(it_rows.get(S.ITERATION, []), dtype=np.int64)
    keep = its <= committed
    if not keep.any():
        return {}

    def column(name: str, dtype: Any) -> np.ndarray:
        return np.asarray(_unit(it_rows[name]), dtype=dtype)[keep]

    counts = column("changes", np.int64)
    by_it = {int(it): k for k, it in enumerate(stat_rows.get(S.ITERATION, []))
             if it <= committed}
    flat: list[np.ndarray] = []
    for it, n in zip(its[keep].tolist(), counts.tolist(), strict=True):
        if n <= 0:
            continue
        k = by_it.get(it)
        if k is None:
            raise ValueError(f"iteration {it}: {n} statistics changes, none recorded")
        row = np.column_stack([np.asarray(stat_rows[c][k], dtype=float)
                               for c in S.CHANGE_COLUMNS])
        if len(row) != n:
            raise ValueError(f"iteration {it}: {n} statistics changes, {len(row)} recorded")
        flat.append(row)
    changes = np.concatenate(flat) if flat else np.zeros((0, 3))
    block = Block(its[keep], np.zeros(int(keep.sum())), column("selected", np.int64),
                  column("new_node", np.int64), np.zeros(int(keep.sum())), counts, changes)
    n_nodes = len(nodes)
    tally = Counts()
    tally.add_nodes(np.arange(n_nodes, dtype=np.int64),
                    np.array([r.can_grow for r in nodes], dtype=bool), locks)
    parents = np.array([r.parent for r in nodes], dtype=np.int64)
    stats = block_stats(block, parents, tally)
    out: dict[int, dict[str, np.ndarray]] = {}
    start = 0
    for step, length in zip(stats.steps.tolist(), stats.lengths.tolist(), strict=True):
        out[int(block.its[step])] = {c: np.asarray(v[start: start + length], dtype=float)
                                     for c, v in stats.columns.items()}
        start += length
    return out
