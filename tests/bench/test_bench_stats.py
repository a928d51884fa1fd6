"""Statistics helpers of hcsp.bench against values computed by hand."""

from __future__ import annotations

import math

import numpy as np
import pytest

from hcsp.bench.gates import GatesConfig, planner_seed
from hcsp.bench.stats import (
    budget_grid,
    compare,
    iterations_to_solve,
    success_by_budget,
    summarize,
)

# Four trials with budget 10; the last one was unsolved and counts as 10 + 1 = 11.
ITS = [2, 4, 4, 11]


def test_iterations_to_solve() -> None:
    assert iterations_to_solve(True, 7, budget=10) == 7
    assert iterations_to_solve(False, 10, budget=10) == 11


def test_summarize_by_hand() -> None:
    # mean   = (2 + 4 + 4 + 11) / 4 = 21 / 4 = 5.25
    # deviations: -3.25, -1.25, -1.25, 5.75; squares 10.5625 + 1.5625 + 1.5625 + 33.0625 = 46.75
    # sample variance = 46.75 / (4 - 1) = 15.58333…, std = 3.947573…
    # median = (4 + 4) / 2 = 4; solved = 3 of 4 trials are <= 10 → 0.75
    s = summarize(ITS, budget=10)
    assert s.n == 4
    assert s.mean == pytest.approx(5.25)
    assert s.std == pytest.approx(math.sqrt(46.75 / 3))
    assert s.std == pytest.approx(3.947573, abs=1e-6)
    assert s.median == 4.0
    assert s.solved == 0.75
    assert summarize([5], budget=10).std == 0.0
    with pytest.raises(ValueError):
        summarize([], budget=10)


def test_success_by_budget_by_hand() -> None:
    # within 1: none; within 2: {2} → 1/4; within 3: still 1/4; within 4: {2, 4, 4} → 3/4;
    # within 10: the unsolved 11 never counts → 3/4 (= the solved fraction).
    got = success_by_budget(ITS, [1, 2, 3, 4, 10])
    assert got == [[1, 0.0], [2, 0.25], [3, 0.25], [4, 0.75], [10, 0.75]]


def test_budget_grid() -> None:
    # logspace(0, log10(10), 3) = 1, 3.1623, 10 → rounded 1, 3, 10
    assert budget_grid(10, points=3) == [1, 3, 10]
    grid = budget_grid(10_000)
    assert grid[0] == 1 and grid[-1] == 10_000
    assert grid == sorted(set(grid))
    assert budget_grid(1) == [1]


def test_compare_z_test_by_hand() -> None:
    # a = ITS: mean 5.25, var 15.58333 (n = 4); b = [1, 1, 1, 1]: mean 1, std 0 (n = 4)
    # se = sqrt(15.58333 / 4 + 0 / 4) = sqrt(3.895833) = 1.973787
    # z  = (5.25 - 1) / 1.973787 = 2.153221; two-sided p = erfc(z / √2) ≈ 0.0313
    z, p = compare(summarize(ITS, budget=10), summarize([1, 1, 1, 1], budget=10))
    assert z == pytest.approx(2.153221, abs=1e-5)
    assert p == pytest.approx(0.0313, abs=5e-4)


def test_planner_seed_is_deterministic_and_distinct() -> None:
    seeds = {planner_seed(0, i) for i in range(100)}
    assert len(seeds) == 100
    assert planner_seed(3, 7) == planner_seed(3, 7)
    assert planner_seed(0, 1) != planner_seed(1, 0)


@pytest.mark.parametrize(
    "kwargs",
    [{"walls": 0}, {"worlds": 0}, {"budget": 0}, {"c": 0.0}, {"strategies": ("nope",)},
     {"strategies": ()}, {"strategies": ("mcts", "mcts")}],
)
def test_config_validation(kwargs: dict) -> None:
    with pytest.raises(ValueError):
        GatesConfig(**kwargs).validate()


def test_median_ratio_interval_holds_the_ratio_and_narrows_with_data() -> None:
    from hcsp.bench.stats import median_ratio_ci

    lo, hi = median_ratio_ci([4.0] * 5, [2.0] * 5)  # no spread: exactly 2
    assert lo == hi == 2.0
    rng = np.random.default_rng(1)
    a, b = rng.lognormal(1.0, 0.8, 400), rng.lognormal(0.5, 0.8, 400)
    small = median_ratio_ci(a[:10], b[:10])
    large = median_ratio_ci(a, b)
    true = math.exp(0.5)  # ratio of the medians e^1 / e^0.5
    assert large[0] < true < large[1]
    assert large[1] - large[0] < small[1] - small[0]
    assert median_ratio_ci(a[:10], b[:10]) == small  # deterministic
    # paired: a constant per-trial ratio is recovered exactly however spread the trials
    spread = rng.lognormal(2.0, 1.5, 30)
    assert median_ratio_ci(1.3 * spread, spread) == pytest.approx((1.3, 1.3))
    with pytest.raises(ValueError):
        median_ratio_ci([1.0, 2.0], [1.0])
