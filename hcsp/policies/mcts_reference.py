"""A direct, slow evaluation of the ch. 5 equations, for tests and comparisons.

:func:`exact_values` solves the coupled equations of :mod:`hcsp.policies.mcts`
(eq. 5.3 means, §5.2 priors) to a fixed point by repeated full sweeps over
the tree: O(nodes · depth) per sweep. The incremental policy must converge to
the same numbers.
"""

from __future__ import annotations

from hcsp.core.tree import TrajectoryTree
from hcsp.policies.formulas import cousin_prior, posterior_mean, relative_levels


def exact_values(
    tree: TrajectoryTree,
    *,
    stop_at_repeat: bool = True,
    tol: float = 1e-13,
    max_sweeps: int = 500,
    start: list[float] | None = None,
) -> tuple[list[float], list[float]]:
    """Fixed-point (means, priors) of every node, by full sweeps."""
    n = len(tree)
    ancestors: list[list[int]] = []
    for node in tree:
        anc, cur = [], node.parent
        while cur is not None:
            anc.append(cur)
            cur = tree[cur].parent
        ancestors.append(anc)
    terminal: list[float | None] = []
    for node in tree:
        terminal.append(
            1.0 if node.is_goal else 0.0 if (node.failed or node.dead_end) else None
        )
    value = list(start) if start is not None else [
        0.5 if t is None else t for t in terminal
    ]
    value = [v if t is None else t for v, t in zip(value, terminal, strict=True)]
    prior = [0.5] * n
    order = sorted(range(n), key=lambda i: -tree[i].depth)
    for _ in range(max_sweeps):
        sums: dict[tuple[int, int], float] = {}
        counts: dict[tuple[int, int], int] = {}
        for i, node in enumerate(tree):
            for a in ancestors[i]:
                key = (a, node.depth)
                sums[key] = sums.get(key, 0.0) + value[i]
                counts[key] = counts.get(key, 0) + 1
        for i, node in enumerate(tree):
            keys = [(a, node.depth) for a in ancestors[i]]
            levels = relative_levels(
                [sums[k] for k in keys], [counts[k] for k in keys], value[i],
                stop_at_repeat=stop_at_repeat,
            )
            prior[i] = cousin_prior(levels)
        change = 0.0
        new = list(value)
        for i in order:
            if terminal[i] is not None:
                continue
            kids = tree[i].children
            v = posterior_mean(prior[i], sum(new[c] for c in kids), len(kids))
            change = max(change, abs(v - value[i]))
            new[i] = v
        value = new
        if change < tol:
            break
    return value, prior
