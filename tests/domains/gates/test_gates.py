"""The gate traversal domain of §5.3 (Fig. 5.2)."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from hcsp.core.action import ExpansionContext
from hcsp.core.search import Planner
from hcsp.core.state import State
from hcsp.domains.gates import (
    DEFAULT_C,
    GateMove,
    GateWorld,
    gate_hierarchy,
    generate_gate_world,
    passed_all,
    start_state,
)
from hcsp.policies import make_policy

CTX = ExpansionContext(node_id=1, iteration=1)


def inside(openings: np.ndarray, p: float) -> bool:
    """Independent membership test: lo <= p <= hi for some opening."""
    return any(lo <= p <= hi for lo, hi in openings.tolist())


# -- world generation -----------------------------------------------------------------------


@settings(max_examples=100, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), walls=st.integers(1, 10))
def test_generated_walls_follow_the_thesis_recipe(seed, walls):
    world = generate_gate_world(walls, np.random.default_rng(seed))
    assert world.n_walls == walls and world.c == DEFAULT_C
    for ops in world.openings:
        assert ops.shape == (3, 2)  # 3 gates per wall
        assert ops[0, 0] == 0.0  # the first opening touches 0
        widths = ops[:, 1] - ops[:, 0]
        assert np.all(widths > 0)
        assert widths.sum() == pytest.approx(0.2, abs=1e-12)  # gates cover 20 %
        # sorted and disjoint, separated by gaps, all within the wall [0, 1]
        assert np.all(ops[1:, 0] > ops[:-1, 1])
        assert ops[-1, 1] < 1.0


def test_gaps_fill_the_rest_of_the_wall():
    # gate, gap, gate, gap, gate, gap: gaps are 80 % of the wall; the two inner gaps
    # are visible, the last one runs from the last opening to 1
    world = generate_gate_world(50, np.random.default_rng(3))
    for ops in world.openings:
        inner_gaps = ops[1:, 0] - ops[:-1, 1]
        last_gap = 1.0 - ops[-1, 1]
        assert inner_gaps.sum() + last_gap == pytest.approx(0.8, abs=1e-12)


def test_generation_is_deterministic_per_seed():
    a = generate_gate_world(8, np.random.default_rng(42))
    b = generate_gate_world(8, np.random.default_rng(42))
    c = generate_gate_world(8, np.random.default_rng(43))
    assert all(np.array_equal(x, y) for x, y in zip(a.openings, b.openings, strict=True))
    assert not all(np.array_equal(x, y) for x, y in zip(a.openings, c.openings, strict=True))
    assert a.to_dict() == b.to_dict()
    assert a.to_dict()["openings"][0] == a.openings[0].tolist()


def test_generation_options_and_validation():
    world = generate_gate_world(2, np.random.default_rng(0), n_gates=5, gate_fraction=0.5, c=0.3)
    assert world.openings[0].shape == (5, 2) and world.c == 0.3
    assert (world.openings[1][:, 1] - world.openings[1][:, 0]).sum() == pytest.approx(0.5)
    for bad in (dict(n_walls=0), dict(n_gates=0), dict(gate_fraction=0.0),
                dict(gate_fraction=1.5)):
        kw = {"n_walls": 3, **bad}
        n = kw.pop("n_walls")
        with pytest.raises(ValueError):
            generate_gate_world(n, np.random.default_rng(0), **kw)


def test_is_open_includes_the_edges_of_an_opening():
    world = GateWorld((np.array([[0.0, 0.1], [0.5, 0.6]]),))
    assert world.is_open(1, 0.0) and world.is_open(1, 0.1) and world.is_open(1, 0.55)
    assert not world.is_open(1, 0.3) and not world.is_open(1, 0.6000001)


# -- the transition -------------------------------------------------------------------------


def test_first_sample_is_uniform_on_the_whole_wall():
    world = generate_gate_world(3, np.random.default_rng(0))
    move = GateMove("move", world)
    rng = np.random.default_rng(123)
    ps = np.array([move.sample(start_state(), rng, CTX).target.scalar("p") for _ in range(8000)])
    assert ps.min() >= 0.0 and ps.max() <= 1.0
    # 10 equal bins, 800 expected each; sd = sqrt(8000 · 0.1 · 0.9) ≈ 26.8, so ±110 is
    # more than 4 sd
    counts, _ = np.histogram(ps, bins=10, range=(0.0, 1.0))
    assert np.all(np.abs(counts - 800) < 110)


@settings(max_examples=200, deadline=None)
@given(p=st.floats(0.0, 1.0), seed=st.integers(0, 2**32 - 1), wall=st.integers(1, 2))
def test_moves_sample_within_c_of_the_source_clipped(p, seed, wall):
    world = generate_gate_world(3, np.random.default_rng(0))
    move = GateMove("move", world)
    source = State({"wall": [wall], "p": [p]})
    target = move.sample(source, np.random.default_rng(seed), CTX).target
    q = target.scalar("p")
    c = world.c
    # U[p − c, p + c) clipped to [0, 1] (1e-12: the generator's rounding at the ends)
    assert max(p - c, 0.0) - 1e-12 <= q <= min(p + c, 1.0) + 1e-12
    assert 0.0 <= q <= 1.0
    assert target.scalar("wall") == wall + 1


def test_clipping_piles_samples_on_the_boundary():
    # from p = 0.02, U[-0.08, 0.12] is clipped: P(p' = 0) = 0.08 / 0.2 = 0.4
    # (sd of the fraction over 4000 draws ≈ 0.0077; tolerance 0.03 ≈ 4 sd)
    world = generate_gate_world(3, np.random.default_rng(0), c=0.1)
    move = GateMove("move", world)
    rng = np.random.default_rng(5)
    source = State({"wall": [1], "p": [0.02]})
    q = np.array([move.sample(source, rng, CTX).target.scalar("p") for _ in range(4000)])
    assert np.mean(q == 0.0) == pytest.approx(0.4, abs=0.03)
    assert q.max() <= 0.12 + 1e-12


@settings(max_examples=200, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), p=st.floats(0.0, 1.0), wall=st.integers(0, 2))
def test_success_iff_landing_in_an_opening(seed, p, wall):
    world = generate_gate_world(3, np.random.default_rng(seed % 1000))
    move = GateMove("move", world)
    rng = np.random.default_rng(seed)
    source = start_state() if wall == 0 else State({"wall": [wall], "p": [p]})
    target = move.sample(source, rng, CTX).target
    q = target.scalar("p")
    result = move.plan(source, target, rng, CTX)
    assert result.ok == inside(world.openings[wall], q)
    if result.ok:
        old = q if wall == 0 else p
        assert result.trajectory.waypoints.tolist() == [[wall, old], [wall + 1, q]]
    else:
        assert result.trajectory is None and f"hits wall {wall + 1}" in result.reason


def test_no_move_past_the_last_wall():
    world = generate_gate_world(2, np.random.default_rng(0))
    sample = GateMove("m", world).sample(State({"wall": [2], "p": [0.0]}),
                                          np.random.default_rng(0), CTX)
    assert sample.target is None and sample.reason
    assert passed_all(world)(State({"wall": [2], "p": [0.0]}))
    assert not passed_all(world)(State({"wall": [1], "p": [0.0]}))


# -- planning through a gate world ------------------------------------------------------------


@pytest.mark.parametrize(
    ("walls", "policy", "seed"),
    [(3, "normalized", 0), (3, "mcts", 1), (3, "random", 2), (8, "mcts", 3),
     (8, "normalized", 4)],
)
def test_solution_crosses_every_wall_through_openings(walls, policy, seed):
    world = generate_gate_world(walls, np.random.default_rng(seed))
    planner = Planner(gate_hierarchy(world), start_state(), make_policy(policy), seed=seed)
    res = planner.run(budget=20_000)
    assert res.solved
    tree = planner.tree
    path = tree.solution()
    assert len(path) - 1 == walls  # exactly one edge per wall
    for k, i in enumerate(path):
        node = tree[i]
        assert node.state.scalar("wall") == k
        if k:
            p = node.state.scalar("p")
            assert inside(world.openings[k - 1], p), f"node {i} is not in an opening"
            prev = tree[path[k - 1]].state
            if k > 1:  # within c of the previous position (the first move is free)
                assert abs(p - prev.scalar("p")) <= world.c + 1e-12
            assert node.action_path == ("traverse", "move")
    # every failed sample really hits a wall, every success lies in an opening
    for node in tree.nodes[1:]:
        wall = int(node.state.scalar("wall"))
        assert inside(world.openings[wall - 1], node.state.scalar("p")) == (not node.failed)
    assert tree[path[-1]].is_goal and not tree[path[-1]].options
