"""MCTS (ch. 5): the incremental statistics, hand-computed trees, and Bayes-UCT2 selection.

The policy keeps running sums and refreshes a few nodes per iteration, so its
values *converge* to the fixed point of eq. 5.3 and §5.2 rather than being
exact after every sample. To compare with :func:`exact_values` we let them
settle by calling the policy's own refresh step on every node until nothing
changes (``settle`` below uses its private ``_refresh`` / ``_propagate``: the
same calls its per-iteration sweep makes).
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from hcsp.actions.general import CheckpointAction, RepetitionAction, SequenceAction
from hcsp.core.action import Option
from hcsp.core.events import NodeSelected
from hcsp.core.search import Planner
from hcsp.core.state import State
from hcsp.core.tree import EdgeStatus, TrajectoryTree
from hcsp.domains.gates import gate_hierarchy, generate_gate_world, start_state
from hcsp.policies.mcts import MCTSPolicy
from hcsp.policies.mcts_reference import exact_values
from tests.toy import Increment, UniformSet, at_least, start

OPT = (Option(Increment("inc"), (), ("inc",)),)


def settle(policy: MCTSPolicy, *, max_sweeps: int = 5000) -> int:
    """Refresh every node until the values stop changing; returns the sweeps used."""
    for sweep in range(1, max_sweeps + 1):
        before = list(policy.value)
        dirty: dict[int, float] = {}
        for i in range(len(policy.value)):
            policy._refresh(i, dirty)
        policy._propagate(dirty)
        if max(abs(a - b) for a, b in zip(before, policy.value, strict=True)) < 1e-15:
            return sweep
    raise AssertionError("MCTS statistics did not settle")


def feed(spec, **kw):
    """Build a tree node by node from ``(parent, kind)`` pairs, showing each to the policy.

    kind: ``ok`` (expandable), ``fail`` (red), ``goal``, ``dead`` (no options).
    """
    tree = TrajectoryTree(State({"x": [0.0]}), options=OPT, is_goal=False)
    policy = MCTSPolicy(**kw)
    policy.reset(tree, np.random.default_rng(0))
    for parent, kind in spec:
        fields = {
            "ok": dict(status=EdgeStatus.SUCCEEDED, options=OPT),
            "fail": dict(status=EdgeStatus.FAILED, reason="red"),
            "goal": dict(status=EdgeStatus.SUCCEEDED, is_goal=True),
            "dead": dict(status=EdgeStatus.SUCCEEDED),
        }[kind]
        node = tree.add_child(parent, state=State({"x": [float(len(tree))]}), **fields)
        policy.observe(tree, node.id)
    return tree, policy


def mu(policy, i):
    return policy.node_stats(i)["mu"]


def check_against(policy, tree, means, priors=None, *, stop_at_repeat=True, tol=1e-12):
    exact_mean, exact_prior = exact_values(tree, stop_at_repeat=stop_at_repeat)
    for i, m in means.items():
        assert exact_mean[i] == pytest.approx(m, abs=tol), f"exact mean of node {i}"
    for i, p in (priors or {}).items():
        assert exact_prior[i] == pytest.approx(p, abs=tol), f"exact prior of node {i}"
    settle(policy)
    for i, m in means.items():
        assert mu(policy, i) == pytest.approx(m, abs=tol), f"incremental mean of node {i}"
    for i, p in (priors or {}).items():
        assert policy.node_stats(i)["prior"] == pytest.approx(p, abs=tol)


# -- hand-computed trees ---------------------------------------------------------------


def test_two_children_one_failed():
    # 0 ─ 1 (ok, leaf), 2 (failed)
    # prior_1 = siblings {2}: (0.5 + 0)/(1 + 1) = 0.25 ; μ_1 = prior_1 (no children)
    # prior_2 = siblings {1}: (0.5 + 0.25)/2 = 0.375 ; μ_2 = 0 (failed)
    # μ_0 = (0.5 + 0.25 + 0)/(1 + 2) = 0.25
    tree, policy = feed([(0, "ok"), (0, "fail")])
    check_against(policy, tree, {0: 0.25, 1: 0.25, 2: 0.0}, {0: 0.5, 1: 0.25, 2: 0.375})


def test_three_levels_stopping_at_a_repeated_group():
    # 0 ─┬─ 1 ─┬─ 3 (ok)          C(1,3) = {3,4}, C(2,3) = {3,4} too: the recursion
    #    │     └─ 4 (failed)      stops there (Jeffreys above the siblings)
    #    └─ 2 (failed)
    # prior_3 = (0.5 + 0)/2 = 0.25 = μ_3 ; prior_4 = (0.5 + 0.25)/2 = 0.375
    # prior_1 = (0.5 + μ_2)/2 = 0.25 ; μ_1 = (0.25 + 0.25 + 0)/(1 + 2) = 1/6
    # prior_2 = (0.5 + 1/6)/2 = 1/3 ; μ_0 = (0.5 + 1/6 + 0)/3 = 2/9
    spec = [(0, "ok"), (0, "fail"), (1, "ok"), (1, "fail")]
    means = {0: 2 / 9, 1: 1 / 6, 2: 0.0, 3: 0.25, 4: 0.0}
    priors = {1: 0.25, 2: 1 / 3, 3: 0.25, 4: 0.375}
    for stop in (True, False):  # no group to skip here: both readings agree
        tree, policy = feed(spec, stop_at_repeat=stop)
        check_against(policy, tree, means, priors, stop_at_repeat=stop)


COUSINS = [(0, "ok"), (0, "ok"), (1, "ok"), (2, "fail"), (2, "fail")]
"""0 ─┬─ 1 ── 3 (ok)
      └─ 2 ─┬─ 4 (failed)
            └─ 5 (failed)"""


def test_cousins_with_jeffreys_at_an_only_child():
    # Node 3 is an only child: C(1,3) = {3} = C(0,3), so its prior is Jeffreys 0.5
    # and μ_3 = 0.5. Then 1 and 2 are coupled through each other's priors:
    #   μ_2 = prior_2/3, prior_2 = (0.5 + μ_1)/2 ;  μ_1 = (prior_1 + 0.5)/2, prior_1 = (0.5 + μ_2)/2
    #   => μ_1 = 0.375 + (0.5 + μ_1)/24 => 23 μ_1 = 9.5 => μ_1 = 19/46
    #   => μ_2 = (0.5 + 19/46)/6 = 7/46 ; μ_0 = (0.5 + 19/46 + 7/46)/3 = 49/138
    # prior_4: C(1) = {4,5} (Σ 0 without 4, 1 node), C(2) = {3,4,5} (Σ 0.5, 2 nodes)
    #   => (0.5 + 0.5)/(1 + 2) = 1/3, then (1/3 + 0)/(1 + 1) = 1/6
    tree, policy = feed(COUSINS, stop_at_repeat=True)
    check_against(
        policy, tree,
        {0: 49 / 138, 1: 19 / 46, 2: 7 / 46, 3: 0.5, 4: 0.0, 5: 0.0},
        {3: 0.5, 1: (0.5 + 7 / 46) / 2, 2: (0.5 + 19 / 46) / 2, 4: 1 / 6, 5: 1 / 6},
    )


def test_cousins_skipping_the_repeated_group():
    # stop_at_repeat=False: node 3 skips C(1) and uses C(2) = {3,4,5} without itself:
    #   prior_3 = (0.5 + 0)/(1 + 2) = 1/6 = μ_3
    #   μ_1 = (0.5 + μ_2)/4 + 1/12 and μ_2 = (0.5 + μ_1)/6
    #   => 24 μ_1 = 5 + 0.5 + μ_1 => μ_1 = 11/46 ; μ_2 = (0.5 + 11/46)/6 = 17/138
    #   μ_0 = (0.5 + 11/46 + 17/138)/3 = (69 + 33 + 17)/414 = 119/414
    tree, policy = feed(COUSINS, stop_at_repeat=False)
    check_against(
        policy, tree,
        {0: 119 / 414, 1: 11 / 46, 2: 17 / 138, 3: 1 / 6},
        {3: 1 / 6},
        stop_at_repeat=False,
    )


def test_goal_failed_and_dead_end_values():
    # 0 ─ 1 (goal), 2 (failed), 3 (ok leaf), 4 (dead end)
    # μ_1 = 1, μ_2 = μ_4 = 0 ; prior_3 = (0.5 + 1 + 0 + 0)/(1 + 3) = 0.375 = μ_3
    # μ_0 = (0.5 + 1 + 0 + 0.375 + 0)/(1 + 4) = 0.375
    tree, policy = feed([(0, "goal"), (0, "fail"), (0, "ok"), (0, "dead")])
    check_against(policy, tree, {0: 0.375, 1: 1.0, 2: 0.0, 3: 0.375, 4: 0.0})
    # before and after settling, terminal values are exact
    assert mu(policy, 1) == 1.0 and mu(policy, 2) == 0.0 and mu(policy, 4) == 0.0


# -- gate worlds: incremental statistics converge to the exact fixed point ----------------


def grow(walls: int, seed: int, iterations: int, **kw):
    world = generate_gate_world(walls, np.random.default_rng(seed))
    policy = MCTSPolicy(**kw)
    planner = Planner(gate_hierarchy(world), start_state(), policy, seed=seed)
    planner.run(budget=iterations, until_solved=False)
    return planner, policy


@pytest.mark.parametrize(
    ("walls", "seed", "stop", "iterations"),
    [(3, 0, True, 250), (3, 1, False, 250), (8, 2, True, 400), (8, 3, False, 400),
     (8, 4, True, 1100)],  # 1100 > 1024: the policy's arrays must grow
)
def test_incremental_statistics_settle_to_exact_values(walls, seed, stop, iterations):
    planner, policy = grow(walls, seed, iterations, stop_at_repeat=stop)
    tree = planner.tree
    assert len(tree) == iterations + 1 and tree.failed_count > 0
    means, priors = exact_values(tree, stop_at_repeat=stop)
    settle(policy)
    for node in tree:
        stats = policy.node_stats(node.id)
        assert stats["mu"] == pytest.approx(means[node.id], abs=1e-9)
        assert stats["prior"] == pytest.approx(priors[node.id], abs=1e-9)
        if node.failed:
            assert stats["mu"] == 0.0
        if node.is_goal:
            assert stats["mu"] == 1.0


def test_values_stay_consistent_with_eq_5_3_during_the_search():
    """After every sample (before any settling) each open node's mean is exactly
    eq. 5.3 over its current prior and children: only the priors lag behind."""
    world = generate_gate_world(5, np.random.default_rng(5))
    policy = MCTSPolicy()
    planner = Planner(gate_hierarchy(world), start_state(), policy, seed=5)
    for _ in range(150):
        planner.step()
        tree = planner.tree
        for node in tree:
            stats = policy.node_stats(node.id)
            if node.failed or node.dead_end:
                assert stats["mu"] == 0.0
            elif node.is_goal:
                assert stats["mu"] == 1.0
            else:
                kids = [mu(policy, c) for c in node.children]
                expected = (stats["prior"] + sum(kids)) / (1.0 + len(kids))
                assert stats["mu"] == pytest.approx(expected, abs=1e-12)
                assert stats["children"] == len(kids)
                # α, β of eq. 5.3 with the unit-weight prior
                assert stats["alpha"] == pytest.approx(stats["prior"] + sum(kids), abs=1e-12)
                assert stats["alpha"] + stats["beta"] == pytest.approx(1.0 + len(kids))


# -- selection: Bayes-UCT2 over the expandable nodes ---------------------------------------


class SelectionChecker:
    """At each NodeSelected, recompute eq. 5.2 for every node from node_stats."""

    def __init__(self, planner: Planner, policy: MCTSPolicy) -> None:
        self.planner, self.policy = planner, policy
        self.checked = 0

    def __call__(self, event) -> None:
        if not isinstance(event, NodeSelected):
            return
        tree, t = self.planner.tree, event.iteration
        scores = {}
        for node in tree:
            stats = self.policy.node_stats(node.id)
            if not node.expandable:
                assert stats["score"] == -math.inf, f"node {node.id} is not expandable"
                continue
            a, b = stats["alpha"], stats["beta"]
            mean = a / (a + b)  # eq. 5.3's Beta
            var = a * b / ((a + b) ** 2 * (a + b + 1.0))
            assert mean == pytest.approx(stats["mu"], abs=1e-12)
            score = mean + math.sqrt(2.0 * math.log(t) * var)  # eq. 5.2, N = t
            assert stats["score"] == pytest.approx(score, abs=1e-12)
            scores[node.id] = score
        sel = event.selection
        best = max(scores.values())
        assert scores[sel.node_id] == pytest.approx(best, abs=1e-12)
        assert sel.rule == "bayes-ucb2"
        chosen = [c for c in sel.candidates if c.chosen]
        assert len(chosen) == 1 and chosen[0].node_id == sel.node_id
        ranked = [c.weights["score"] for c in sel.candidates]
        assert ranked == sorted(ranked, reverse=True)
        assert all(tree[c.node_id].expandable for c in sel.candidates)
        expected_len = min(self.policy.top_candidates, len(scores))
        assert len(sel.candidates) == expected_len
        self.checked += 1


@pytest.mark.parametrize(("walls", "seed"), [(3, 10), (8, 11)])
def test_select_is_the_argmax_of_bayes_ucb2(walls, seed):
    world = generate_gate_world(walls, np.random.default_rng(seed))
    policy = MCTSPolicy()
    planner = Planner(gate_hierarchy(world), start_state(), policy, seed=seed)
    checker = SelectionChecker(planner, policy)
    planner.subscribe(checker)
    planner.run(budget=150, until_solved=False)
    assert checker.checked == 150


def test_select_respects_checkpoint_locks():
    hierarchy = SequenceAction(
        "t",
        [
            CheckpointAction(
                "cp",
                RepetitionAction(
                    "r", UniformSet("u", ok=lambda s, t, rng: t.scalar("x") > 0.6), at_least(0.9)
                ),
            ),
            RepetitionAction(
                "count",
                Increment("inc", ok=lambda s, t, rng: rng.random() < 0.5),
                at_least(1e9),
                max_repeats=10**6,
            ),
        ],
    )
    policy = MCTSPolicy()
    planner = Planner(hierarchy, start(), policy, seed=3)
    checker = SelectionChecker(planner, policy)
    planner.subscribe(checker)
    planner.run(budget=120, until_solved=False)
    assert any(n.locked for n in planner.tree) and checker.checked == 120


def test_first_selection_is_the_root():
    world = generate_gate_world(3, np.random.default_rng(0))
    policy = MCTSPolicy()
    planner = Planner(gate_hierarchy(world), start_state(), policy, seed=0)
    sel = policy.select(planner.tree, 1)
    assert sel.node_id == 0
    assert policy.node_stats(0)["mu"] == 0.5 and policy.node_stats(0)["prior"] == 0.5


def test_nothing_expandable_selects_none():
    tree, policy = feed([(0, "fail")])
    tree.root.locked = True
    policy.on_locked(tree, [0])
    assert policy.select(tree, 2) is None


@pytest.mark.parametrize(
    "kw", [dict(sibling_refresh=0, sweep=0), dict(sibling_refresh=1, sweep=1), dict(sweep=10**6)]
)
def test_refresh_budgets_change_speed_not_the_fixed_point(kw):
    planner, policy = grow(6, 21, 300, **kw)
    means, _ = exact_values(planner.tree)
    settle(policy)
    assert max(abs(mu(policy, i) - means[i]) for i in range(len(planner.tree))) < 1e-9


def test_a_single_candidate_is_the_chosen_one():
    world = generate_gate_world(3, np.random.default_rng(2))
    policy = MCTSPolicy(top_candidates=1)
    planner = Planner(gate_hierarchy(world), start_state(), policy, seed=2)
    planner.run(budget=60, until_solved=False)
    sel = policy.select(planner.tree, 61)
    (cand,) = sel.candidates
    assert cand.chosen and cand.node_id == sel.node_id


def one_step_priors(tree, means, *, stop_at_repeat=True):
    """§5.2 priors recomputed from the *current* means (no fixed point): what a
    node's prior should be right after its relatives changed."""
    from hcsp.policies.formulas import cousin_prior, relative_levels

    ancestors, sums, counts = {}, {}, {}
    for node in tree:
        anc, cur = [], node.parent
        while cur is not None:
            anc.append(cur)
            cur = tree[cur].parent
        ancestors[node.id] = anc
        for a in anc:
            key = (a, node.depth)
            sums[key] = sums.get(key, 0.0) + means[node.id]
            counts[key] = counts.get(key, 0) + 1
    out = {}
    for node in tree:
        keys = [(a, node.depth) for a in ancestors[node.id]]
        levels = relative_levels([sums[k] for k in keys], [counts[k] for k in keys],
                                 means[node.id], stop_at_repeat=stop_at_repeat)
        out[node.id] = cousin_prior(levels)
    return out


def test_the_chosen_node_never_rests_on_a_stale_prior():
    """Priors of nodes elsewhere may lag behind their cousins (they are
    refreshed round robin), but select() refreshes the winner until it is
    fresh: at the moment of choice, the chosen node's prior equals §5.2
    recomputed from the current means of its relatives."""
    checked = 0
    for seed in (0, 1):
        world = generate_gate_world(8, np.random.default_rng(100 + seed))
        policy = MCTSPolicy()
        planner = Planner(gate_hierarchy(world), start_state(), policy, seed=seed)
        original = policy.select

        def checked_select(tree, iteration, original=original, policy=policy):
            nonlocal checked
            sel = original(tree, iteration)
            if sel is not None and tree[sel.node_id].parent is not None:
                means = [mu(policy, i) for i in range(len(tree))]
                fresh = one_step_priors(tree, means)
                assert policy.node_stats(sel.node_id)["prior"] == pytest.approx(
                    fresh[sel.node_id], abs=1e-9
                )
                checked += 1
            return sel

        policy.select = checked_select
        planner.run(budget=150, until_solved=False)
    assert checked > 100


def test_value_arrays_match_node_stats() -> None:
    from hcsp.scene import load_scene

    scene = load_scene(Path(__file__).resolve().parents[2] / "scenes" / "gates_3.yaml")
    planner = scene.planner(strategy="mcts", seed=2)
    planner.run(budget=40, until_solved=False)
    mu, sigma = planner.policy.value_arrays()
    assert len(mu) == len(sigma) == len(planner.tree)
    for i in range(len(planner.tree)):
        stats = planner.policy.node_stats(i)
        assert mu[i] == stats["mu"] and sigma[i] == pytest.approx(stats["sigma"], abs=1e-12)
    normalized = scene.planner(strategy="normalized", seed=2)
    assert normalized.policy.value_arrays() is None
