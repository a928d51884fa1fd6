"""Pending counts in the policies: MCTS's virtual visit, by hand."""

from __future__ import annotations

import math

import numpy as np
import pytest

from hcsp.scene import load_scene
from tests.parallel.conftest import SCENES


def _grown():
    scene = load_scene(SCENES / "gates_3.yaml")
    planner = scene.planner(seed=2)
    planner.run(budget=40, until_solved=False)
    return planner


def test_pending_expansions_change_only_the_sources_score() -> None:
    planner = _grown()
    policy, tree = planner.policy, planner.tree
    node = next(n.id for n in tree if n.expandable and policy.n_children[n.id] >= 2)
    mu0, sigma0 = (a.copy() for a in policy.value_arrays())
    values = list(policy.value)
    policy.add_pending(tree, node)
    policy.add_pending(tree, node)
    mu, sigma = policy.value_arrays()
    n, v = policy.n_children[node], policy.value[node]
    # by hand: two more children, of the node's own mean
    want_mu = v
    assert mu[node] == pytest.approx(want_mu, rel=1e-12)
    assert sigma[node] == pytest.approx(math.sqrt(want_mu * (1 - want_mu) / (n + 2 + 2)),
                                        rel=1e-12)
    assert sigma[node] < sigma0[node]
    assert mu[node] == mu0[node]
    others = np.arange(len(mu)) != node
    assert np.array_equal(mu[others], mu0[others]) and np.array_equal(sigma[others],
                                                                       sigma0[others])
    assert policy.value == values  # the statistics themselves are untouched
    policy.remove_pending(tree, node)
    policy.remove_pending(tree, node)
    mu2, sigma2 = policy.value_arrays()
    assert np.array_equal(mu2, mu0) and np.array_equal(sigma2, sigma0)  # bit for bit
