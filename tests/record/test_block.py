"""The per-block statistics: counts as of each iteration, Beta parameters, metrics."""

from __future__ import annotations

import math

import numpy as np

from hcsp.record.block import Block, Counts, beta_stats, block_stats, events_up_to


def test_events_up_to_counts_by_node_and_step() -> None:
    # events: node 3 at steps 0 and 2, node 5 at step 1
    ev_node, ev_k = np.array([3, 5, 3]), np.array([0, 1, 2])
    node = np.array([3, 3, 3, 5, 5, 7])
    k = np.array([0, 1, 2, 0, 1, 2])
    assert events_up_to(ev_node, ev_k, node, k).tolist() == [1, 1, 2, 0, 1, 0]
    assert events_up_to(np.array([], int), np.array([], int), node, k).tolist() == [0] * 6


def test_beta_parameters_match_mean_and_count() -> None:
    mu, n = np.array([0.25, 1.0, 0.0]), np.array([3.0, 0.0, 9.0])
    sigma = np.sqrt(mu * (1 - mu) / (n + 2))
    out = beta_stats(mu, sigma, n, np.array([True, False, True]), 2.0)
    assert out["alpha"].tolist() == [1.0, 1.0, 0.0]
    assert out["beta"].tolist() == [3.0, 0.0, 10.0]
    # the Beta(α, β) mean and variance are the policy's μ and σ²
    a, b = out["alpha"][0], out["beta"][0]
    assert math.isclose(a / (a + b), 0.25)
    assert math.isclose(a * b / ((a + b) ** 2 * (a + b + 1)), sigma[0] ** 2)
    assert out["score"][0] == 0.25 + 2.0 * sigma[0]
    assert out["score"][1] == -math.inf


def test_block_stats_counts_children_and_visits_as_of_each_iteration() -> None:
    # tree: 0 -> 1 (it 1), 0 -> 2 (it 2), 1 -> 3 (it 3); root selected at 1, 2; node 1 at 3
    parents = np.array([-1, 0, 0, 1])
    changes = [
        [0, 0.5, 0.1, 1, 0.4, 0.2],          # it 1: root and node 1
        [0, 0.6, 0.1, 2, 0.3, 0.2, 0, 0.7, 0.1],  # it 2: root twice (last holds), node 2
        [1, 0.45, 0.15],                     # it 3: node 1
    ]
    block = Block.from_lists(
        its=[1, 2, 3], times=[0.1, 0.2, 0.3], selected=[0, 0, 1], new=[1, 2, 3],
        step_s=[0.1, 0.1, 0.1], change_counts=[2, 3, 1],
        changes=[x for row in changes for x in row],
    )
    counts = Counts()
    counts.grow(4)
    counts.open[:] = True
    stats = block_stats(block, parents, counts)
    cols = stats.columns
    assert stats.steps.tolist() == [0, 1, 2] and stats.lengths.tolist() == [2, 2, 1]
    assert cols["node_id"].tolist() == [0, 1, 0, 2, 1]
    assert cols["mu"].tolist() == [0.5, 0.4, 0.7, 0.3, 0.45]
    assert cols["visits"].tolist() == [1, 0, 2, 0, 1]
    # root had 1 child after it 1 and 2 after it 2; node 1 got its child at it 3
    assert cols["alpha"].tolist() == [0.5 * 2, 0.4 * 1, 0.7 * 3, 0.3 * 1, 0.45 * 2]
    assert stats.root_mu[:2].tolist() == [0.5, 0.7] and math.isnan(stats.root_mu[2])
    assert counts.children[:4].tolist() == [2, 1, 0, 0]
    assert counts.visits[:4].tolist() == [2, 1, 0, 0]


def test_untracked_policy_gives_visit_rows_only() -> None:
    block = Block.from_lists(its=[1, 2], times=[0.1, 0.2], selected=[0, 1], new=[1, 2],
                             step_s=[0.1, 0.1], change_counts=[-1, -1], changes=[])
    counts = Counts()
    counts.grow(3)
    stats = block_stats(block, np.array([-1, 0, 1]), counts)
    assert stats.columns["node_id"].tolist() == [0, 1]
    assert stats.columns["visits"].tolist() == [1, 1]
    assert np.isnan(stats.columns["mu"]).all()
