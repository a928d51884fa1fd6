"""The formulas of thesis ch. 5 as small pure functions.

Notation: a state's success distribution is ``Beta(α, β)``; its mean
``μ = α / (α + β)`` is E[P(state → end)].
"""

from __future__ import annotations

import math
from collections.abc import Sequence

JEFFREYS = 0.5
"""Jeffreys' prior mean (α = β = 0.5), used where no cousins add information."""


def beta_mean(alpha: float, beta: float) -> float:
    """E[Beta(α, β)] = α / (α + β)."""
    return alpha / (alpha + beta)


def beta_variance(alpha: float, beta: float) -> float:
    """Var[Beta(α, β)] = αβ / ((α + β)² (α + β + 1))."""
    s = alpha + beta
    return alpha * beta / (s * s * (s + 1.0))


def bayes_ucb2(mean: float, variance: float, total_attempts: int) -> float:
    """Eq. 5.2: B_i = μ_i + sqrt(2 ln(N) σ_i²), N the total planning attempts."""
    n = max(int(total_attempts), 1)
    return mean + math.sqrt(2.0 * math.log(n) * variance)


def ucb1(mean_reward: float, trials: int, total_trials: int) -> float:
    """Eq. 5.1 (for comparison): B_i = r_i + sqrt(2 ln(N) / n_i)."""
    return mean_reward + math.sqrt(2.0 * math.log(max(total_trials, 1)) / trials)


def beta_from_children(prior_mean: float, child_means: Sequence[float]) -> tuple[float, float]:
    """Eq. 5.3 with a unit-weight prior (α_prior + β_prior = 1, §5.2).

    ``α = μ_prior + N·(Σ_c E[c])/N`` and ``β = (1 − μ_prior) + N·(1 − (Σ_c E[c])/N)``:
    the N children count as N pseudo-observations of their expected success.
    """
    n = len(child_means)
    total = float(sum(child_means))
    return prior_mean + total, (1.0 - prior_mean) + n - total


def beta_from_sums(prior_mean: float, child_sum: float, n_children: int) -> tuple[float, float]:
    """:func:`beta_from_children` from the children's sum and count."""
    return prior_mean + child_sum, (1.0 - prior_mean) + n_children - child_sum


def posterior_mean(prior_mean: float, child_sum: float, n_children: int) -> float:
    """E of :func:`beta_from_sums`: ``(μ_prior + Σ) / (1 + N)``."""
    return (prior_mean + child_sum) / (1.0 + n_children)


def posterior_variance(mean: float, n_children: int) -> float:
    """Var of :func:`beta_from_sums` written with its mean: ``μ(1 − μ) / (N + 2)``."""
    return mean * (1.0 - mean) / (n_children + 2.0)


def cousin_prior(levels: Sequence[tuple[float, int]], *, base: float = JEFFREYS) -> float:
    """§5.2's recursive prior mean from groups of relatives.

    ``levels[j]`` is ``(Σ E[P(c → end)], |C|)`` over the group ``C(j+1, S)``:
    siblings first, then first cousins, and so on, each group *excluding S*.
    The farthest group gets the ``base`` (Jeffreys) prior; each nearer group's
    prior is the mean of the Beta built from the group above it::

        μ_k = E[Beta(μ_{k+1} + Σ_{C(k)}, (1 − μ_{k+1}) + |C(k)| − Σ_{C(k)})]
            = (μ_{k+1} + Σ_{C(k)}) / (1 + |C(k)|)

    Which groups to pass (where the recursion stops) is the caller's choice:
    :func:`relative_levels`.
    """
    mean = base
    for total, count in reversed(levels):
        mean = (mean + total) / (1.0 + count)
    return mean


def relative_levels(
    sums: Sequence[float], counts: Sequence[int], own_value: float, *, stop_at_repeat: bool
) -> list[tuple[float, int]]:
    """Choose the groups §5.2's recursion uses, excluding the state itself.

    ``sums[k-1], counts[k-1]`` describe ``C(k, S)`` *including* S (all states
    at S's depth below S's k-th ancestor), k = 1 … depth. Groups that add no
    new relatives (``C(k) = C(k−1)``; ``C(0) = {S}``) either stop the
    recursion there (``stop_at_repeat=True``, the thesis's wording: Jeffreys'
    prior is used) or are skipped so the recursion continues upward.
    """
    levels: list[tuple[float, int]] = []
    previous = 1
    for total, count in zip(sums, counts, strict=True):
        if count == previous:
            if stop_at_repeat:
                break
            continue
        levels.append((total - own_value, count - 1))
        previous = count
    return levels


def z_test(mean_a: float, std_a: float, n_a: int, mean_b: float, std_b: float, n_b: int):
    """Two-sample z-test on means; returns ``(z, two-sided p)``."""
    se = math.sqrt(std_a**2 / n_a + std_b**2 / n_b)
    if se == 0.0:
        return (0.0, 1.0) if mean_a == mean_b else (math.inf, 0.0)
    z = (mean_a - mean_b) / se
    return z, math.erfc(abs(z) / math.sqrt(2.0))
