"""Ch. 5 formulas against values computed by hand (arithmetic in the comments)."""

from __future__ import annotations

import math

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from hcsp.policies.formulas import (
    JEFFREYS,
    bayes_ucb2,
    beta_from_children,
    beta_from_sums,
    beta_mean,
    beta_variance,
    cousin_prior,
    posterior_mean,
    posterior_variance,
    relative_levels,
    ucb1,
    z_test,
)


def test_beta_mean():
    # 2 / (2 + 3) = 0.4 ; Jeffreys 0.5 / 1 = 0.5
    assert beta_mean(2.0, 3.0) == pytest.approx(0.4, abs=1e-15)
    assert beta_mean(0.5, 0.5) == pytest.approx(0.5, abs=1e-15)
    assert JEFFREYS == 0.5


def test_beta_variance():
    # αβ / ((α+β)² (α+β+1)): 2·3 / (25 · 6) = 6 / 150 = 0.04
    assert beta_variance(2.0, 3.0) == pytest.approx(0.04, abs=1e-15)
    # Jeffreys: 0.25 / (1 · 2) = 0.125
    assert beta_variance(0.5, 0.5) == pytest.approx(0.125, abs=1e-15)
    # Beta(1, 1) is uniform: 1 / 12
    assert beta_variance(1.0, 1.0) == pytest.approx(1.0 / 12.0, abs=1e-15)


def test_bayes_ucb2_eq_5_2():
    # μ = 0.3, σ² = 0.01, N = 100: 0.3 + sqrt(2 · ln 100 · 0.01)
    # ln 100 = 4.605170186; 2 · 4.605170186 · 0.01 = 0.09210340372; sqrt = 0.3034854258
    assert bayes_ucb2(0.3, 0.01, 100) == pytest.approx(0.6034854258, abs=1e-9)
    # N = 1 gives ln 1 = 0: the bonus vanishes
    assert bayes_ucb2(0.7, 0.2, 1) == pytest.approx(0.7, abs=1e-15)
    # σ² = 0: pure exploitation
    assert bayes_ucb2(0.25, 0.0, 1000) == pytest.approx(0.25, abs=1e-15)
    # N = 0 is treated as 1 (no attempts yet: no bonus, and no log of 0)
    assert bayes_ucb2(0.4, 0.1, 0) == pytest.approx(0.4, abs=1e-15)


def test_ucb1_eq_5_1():
    # r = 0.5, n = 4, N = 100: 0.5 + sqrt(2 · 4.605170186 / 4) = 0.5 + sqrt(2.302585093)
    # sqrt(2.302585093) = 1.517427129
    assert ucb1(0.5, 4, 100) == pytest.approx(2.017427129, abs=1e-9)
    assert ucb1(0.9, 3, 1) == pytest.approx(0.9, abs=1e-15)


def test_beta_from_children_eq_5_3():
    # prior mean 0.4 (α_prior = 0.4, β_prior = 0.6), children E = 1, 0, 0.5 (N = 3, Σ = 1.5)
    # α = 0.4 + 3 · 1.5/3 = 1.9 ;  β = 0.6 + 3 · (1 − 1.5/3) = 0.6 + 1.5 = 2.1
    alpha, beta = beta_from_children(0.4, [1.0, 0.0, 0.5])
    assert alpha == pytest.approx(1.9, abs=1e-15) and beta == pytest.approx(2.1, abs=1e-15)
    assert beta_from_sums(0.4, 1.5, 3) == pytest.approx((1.9, 2.1), abs=1e-15)
    # mean 1.9 / 4 = 0.475 ; variance 1.9 · 2.1 / (16 · 5) = 3.99 / 80 = 0.049875
    assert posterior_mean(0.4, 1.5, 3) == pytest.approx(0.475, abs=1e-15)
    assert posterior_variance(0.475, 3) == pytest.approx(0.049875, abs=1e-15)
    assert beta_variance(alpha, beta) == pytest.approx(0.049875, abs=1e-15)


def test_beta_without_children_is_the_prior():
    # no children: Beta(μ_prior, 1 − μ_prior), a unit-weight prior (α + β = 1)
    assert beta_from_children(0.3, []) == pytest.approx((0.3, 0.7), abs=1e-15)
    assert posterior_mean(0.3, 0.0, 0) == pytest.approx(0.3, abs=1e-15)
    # variance of Beta(0.3, 0.7) = 0.21 / (1 · 2) = 0.105 = μ(1 − μ)/(0 + 2)
    assert posterior_variance(0.3, 0) == pytest.approx(0.105, abs=1e-15)


@settings(max_examples=200, deadline=None)
@given(
    prior=st.floats(0.0, 1.0),
    kids=st.lists(st.floats(0.0, 1.0), max_size=12),
)
def test_posterior_helpers_agree_with_the_beta(prior, kids):
    alpha, beta = beta_from_children(prior, kids)
    assert alpha + beta == pytest.approx(1.0 + len(kids))
    mean = posterior_mean(prior, sum(kids), len(kids))
    assert mean == pytest.approx(beta_mean(alpha, beta), abs=1e-12)
    assert posterior_variance(mean, len(kids)) == pytest.approx(
        beta_variance(alpha, beta), abs=1e-12
    )
    assert 0.0 <= mean <= 1.0


def test_cousin_prior_two_levels():
    # siblings: Σ = 0.5 over 2 ; first cousins: Σ = 1.0 over 4 ; Jeffreys above
    # μ_2 = (0.5 + 1.0) / (1 + 4) = 0.3
    # μ_1 = (0.3 + 0.5) / (1 + 2) = 0.8 / 3 = 0.26666…
    assert cousin_prior([(0.5, 2), (1.0, 4)]) == pytest.approx(0.8 / 3.0, abs=1e-15)


def test_cousin_prior_three_levels():
    # siblings Σ 0.2 over 1, first cousins Σ 0.5 over 2, second cousins Σ 1.0 over 4
    # μ_3 = (0.5 + 1.0)/5 = 0.3 ; μ_2 = (0.3 + 0.5)/3 = 8/30 ; μ_1 = (8/30 + 6/30)/2 = 7/30
    assert cousin_prior([(0.2, 1), (0.5, 2), (1.0, 4)]) == pytest.approx(7.0 / 30.0, abs=1e-15)


def test_cousin_prior_matches_the_thesis_beta_form():
    # μ_k = E[Beta(μ_{k+1} + Σ, (1 − μ_{k+1}) + N − Σ)], written with beta_mean
    levels = [(0.9, 3), (0.1, 5), (2.0, 7)]
    mu = 0.5
    for total, n in reversed(levels):
        mu = beta_mean(mu + total, (1.0 - mu) + n - total)
    assert cousin_prior(levels) == pytest.approx(mu, abs=1e-15)


def test_cousin_prior_base_cases():
    assert cousin_prior([]) == JEFFREYS
    assert cousin_prior([], base=0.2) == 0.2
    # one level with a custom base: (0.2 + 1) / (1 + 2) = 0.4
    assert cousin_prior([(1.0, 2)], base=0.2) == pytest.approx(0.4, abs=1e-15)


def same_levels(got, expected) -> bool:
    """Level lists equal: counts exactly, sums to 1e-12."""
    return len(got) == len(expected) and all(
        n == m and abs(a - b) < 1e-12 for (a, n), (b, m) in zip(got, expected, strict=True)
    )


def test_relative_levels_excludes_self_and_stops_at_a_repeat():
    # S has value 0.2. C(1) (siblings incl. S): Σ 0.6 over 2 ; C(2) adds nobody
    # (Σ 0.6 over 2) ; C(3): Σ 1.6 over 5
    sums, counts = [0.6, 0.6, 1.6], [2, 2, 5]
    # stopping at the repeat: only siblings, without S: (0.6 − 0.2, 2 − 1)
    assert same_levels(relative_levels(sums, counts, 0.2, stop_at_repeat=True), [(0.4, 1)])
    # skipping it: siblings, then C(3) without S: (1.6 − 0.2, 5 − 1)
    got = relative_levels(sums, counts, 0.2, stop_at_repeat=False)
    assert same_levels(got, [(0.4, 1), (1.4, 4)])


def test_relative_levels_only_child():
    # S alone under its parent (C(1) = C(0) = {S}); cousins appear at k = 2
    sums, counts = [0.3, 1.3], [1, 3]
    assert relative_levels(sums, counts, 0.3, stop_at_repeat=True) == []
    assert same_levels(relative_levels(sums, counts, 0.3, stop_at_repeat=False), [(1.0, 2)])
    # so the prior is Jeffreys, or (0.5 + 1.0)/(1 + 2) = 0.5 when continuing up
    assert cousin_prior(relative_levels(sums, counts, 0.3, stop_at_repeat=True)) == 0.5
    assert relative_levels([], [], 0.7, stop_at_repeat=True) == []


def test_z_test_by_hand():
    # a: mean 10, sd 3, n 9 -> var/n = 1 ; b: mean 7, sd 4, n 16 -> var/n = 1
    # se = sqrt(2) ; z = 3 / sqrt(2) = 2.121320344 ; p = erfc(z / sqrt 2) = erfc(1.5)
    # erfc(1.5) = 0.033894853524689 (tables)
    z, p = z_test(10.0, 3.0, 9, 7.0, 4.0, 16)
    assert z == pytest.approx(2.121320344, abs=1e-9)
    assert p == pytest.approx(0.0338948535, abs=1e-9)
    z2, p2 = z_test(7.0, 4.0, 16, 10.0, 3.0, 9)
    assert z2 == pytest.approx(-z) and p2 == pytest.approx(p)


def test_z_test_five_percent_and_degenerate():
    # z = 1.959963985 is the two-sided 5 % point
    z, p = z_test(1.959963985, 1.0, 1, 0.0, 0.0, 1)
    assert z == pytest.approx(1.959963985) and p == pytest.approx(0.05, abs=1e-9)
    assert z_test(1.0, 0.0, 5, 1.0, 0.0, 5) == (0.0, 1.0)
    assert z_test(2.0, 0.0, 5, 1.0, 0.0, 5) == (math.inf, 0.0)


def test_z_test_on_the_thesis_numbers():
    # §5.3, 3 gates: MCTS μ 59.4 σ 52.6 vs normalized μ 289.9 σ 479.3, N = 1000
    # se = sqrt((52.6² + 479.3²)/1000) = sqrt(232.49525) = 15.24779; z = −230.5/15.24779
    z, p = z_test(59.4, 52.6, 1000, 289.9, 479.3, 1000)
    assert z == pytest.approx(-230.5 / math.sqrt(232.49525), rel=1e-12)
    assert z == pytest.approx(-15.1169, abs=1e-3)
    assert p < 1e-4
    # 8 gates, N = 200: the thesis also reports p < .0001
    _, p8 = z_test(224.17, 129.162343971, 200, 1913.795, 4009.85483315, 200)
    assert p8 < 1e-4
