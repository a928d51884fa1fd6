"""Statistics of benchmark trials (thesis §5.3, Figs. 5.3 and 5.4).

A trial's outcome is its *iterations to solve*: the planner iteration on which
the first goal state was added, or ``budget + 1`` when the budget ran out —
the thesis's convention: "unsuccessful trials were optimistically assumed to
be solved if given one more iteration". All quantities here are in planner
iterations (dimensionless counts) unless stated otherwise.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from hcsp.policies.formulas import z_test


def iterations_to_solve(solved: bool, iterations: int, *, budget: int) -> int:
    """A trial's outcome: ``iterations`` if solved, else ``budget + 1``."""
    return int(iterations) if solved else int(budget) + 1


def budget_grid(budget: int, *, points: int = 40) -> list[int]:
    """Log-spaced integer budgets from 1 up to and including ``budget``.

    Duplicates (rounding at the small end) are removed, so fewer than
    ``points`` values may come back; the last one is always ``budget``.
    """
    if budget < 1:
        raise ValueError("budget must be >= 1")
    raw = np.logspace(0.0, math.log10(budget), max(int(points), 2))
    grid = sorted({round(b) for b in raw.tolist()} | {int(budget)})
    return [b for b in grid if 1 <= b <= budget]


def success_by_budget(iterations: Sequence[int], budgets: Sequence[int]) -> list[list[float]]:
    """``[[b, fraction of trials solved within b iterations], ...]`` (Fig. 5.3).

    A trial counts as solved within ``b`` when its iterations-to-solve is
    ``<= b``; unsolved trials carry ``budget + 1`` and so never count.
    """
    its = np.sort(np.asarray(iterations, dtype=np.int64))
    n = len(its)
    out: list[list[float]] = []
    for b in budgets:
        solved = int(np.searchsorted(its, int(b), side="right"))
        out.append([int(b), solved / n if n else 0.0])
    return out


@dataclass(frozen=True)
class Summary:
    """Summary of one strategy's iterations-to-solve over all worlds.

    Attributes:
        n: number of trials.
        mean: mean iterations per trial (unsolved trials as budget + 1).
        std: sample standard deviation (ddof = 1; 0 for a single trial).
        median: median iterations per trial.
        solved: fraction of trials solved within the budget, in [0, 1].
    """

    n: int
    mean: float
    std: float
    median: float
    solved: float


def summarize(iterations: Sequence[int], *, budget: int) -> Summary:
    """Mean, sample std, median and solved fraction of iterations-to-solve."""
    its = np.asarray(iterations, dtype=np.float64)
    n = len(its)
    if n == 0:
        raise ValueError("no trials to summarize")
    std = float(np.std(its, ddof=1)) if n > 1 else 0.0
    return Summary(
        n=n,
        mean=float(np.mean(its)),
        std=std,
        median=float(np.median(its)),
        solved=float(np.count_nonzero(its <= budget)) / n,
    )


def compare(a: Summary, b: Summary) -> tuple[float, float]:
    """Two-sample z-test of ``a``'s mean against ``b``'s: ``(z, two-sided p)``."""
    return z_test(a.mean, a.std, a.n, b.mean, b.std, b.n)


def median_ratio_ci(baseline: Sequence[float], treated: Sequence[float], *,
                    level: float = 0.95, resamples: int = 20000, seed: int = 0
                    ) -> tuple[float, float]:
    """Paired percentile-bootstrap interval of ``median(baseline) / median(treated)``
    (e.g. a speed-up of wall times): trial i of both samples shares its seed, so
    trials are resampled with replacement as pairs; deterministic for ``seed``."""
    a = np.asarray(baseline, dtype=np.float64)
    b = np.asarray(treated, dtype=np.float64)
    if len(a) == 0 or len(a) != len(b):
        raise ValueError(f"need paired trials, got {len(a)} and {len(b)}")
    if not 0.0 < level < 1.0:
        raise ValueError(f"level must be in (0, 1), got {level}")
    idx = np.random.default_rng(seed).integers(0, len(a), size=(resamples, len(a)))
    ratios = np.median(a[idx], axis=1) / np.median(b[idx], axis=1)
    tail = 100.0 * (1.0 - level) / 2.0
    lo, hi = np.percentile(ratios, [tail, 100.0 - tail])
    return float(lo), float(hi)
