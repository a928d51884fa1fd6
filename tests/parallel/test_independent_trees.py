"""Independent trees on shared workers (root parallelization): exact trees, the winner,
budgets, faults — on real worker processes."""

from __future__ import annotations

import pytest

from hcsp.core.tree import EdgeStatus
from hcsp.parallel import FAULT_ENV, LocalBackend
from hcsp.parallel.roots import independent_trees, split_in_flight, tree_seed

SEEDS = (0, 1, 2, 3, 4, 5)


@pytest.fixture(scope="module")
def local2(gates8_spec):
    with LocalBackend(workers=2, timeout_s=60.0) as backend:
        backend.start(gates8_spec)
        yield backend


def _serial_solve(scene, seed: int, budget: int = 400):
    """The in-process planner of ``seed`` run to its first solution."""
    planner = scene.planner(seed=seed)
    result = planner.run(budget=budget)
    return planner, result


def test_tree_seeds_and_shares() -> None:
    assert tree_seed(9, 0) == 9
    seeds = {tree_seed(9, i) for i in range(8)}
    assert len(seeds) == 8
    assert tree_seed(9, 3) == tree_seed(9, 3) != tree_seed(10, 3)
    assert split_in_flight(2, 2) == [1, 1]
    assert split_in_flight(5, 2) == [3, 2]
    with pytest.raises(ValueError, match="3 trees need at least 3 expansions in flight"):
        split_in_flight(2, 3)


@pytest.mark.parametrize("seed", SEEDS)
def test_deterministic_winner_is_the_lowest_iteration_solve(gates8, local2, seed: int) -> None:
    """With one expansion in flight per tree and folding in dispatch order, each tree
    is the in-process planner of its seed, so the winner is the tree whose serial run
    solves at the fewest iterations (ties: the lower index), node for node."""
    serial = [_serial_solve(gates8, tree_seed(seed, i)) for i in range(2)]
    key = min((r.iterations, i) for i, (_, r) in enumerate(serial) if r.solved)
    runs = []
    for _ in range(2):
        driver = independent_trees(gates8, local2, trees=2, seed=seed, deterministic=True)
        runs.append((driver, driver.run(budget=400)))
        local2.drain()
    for driver, result in runs:
        assert result.solved and result.stopped_by == "solved"
        assert result.winner == key[1]
        assert result.iterations == key[0]
        assert driver.tree.signature() == serial[key[1]][0].tree.signature()
        assert result.solution == tuple(serial[key[1]][0].tree.solution())
        assert result.tree_seeds == (seed, tree_seed(seed, 1))
        assert result.tree_solved[key[1]]
    assert runs[0][0].tree.signature() == runs[1][0].tree.signature()


def test_arrival_order_reports_a_solved_tree_of_its_own_seed(gates8, local2) -> None:
    """Folding as outcomes arrive, the first tree to solve ends the run; whichever it
    is, its tree is exactly its seed's in-process tree (one in flight per tree)."""
    for seed in SEEDS:
        driver = independent_trees(gates8, local2, trees=2, seed=seed)
        result = driver.run(budget=400)
        local2.drain()
        assert result.solved and result.winner in (0, 1)
        planner, serial = _serial_solve(gates8, result.tree_seeds[result.winner])
        assert serial.solved and serial.iterations == result.iterations
        assert driver.tree.signature() == planner.tree.signature()
        assert sum(result.tree_solved) == 1
        assert result.expansions >= result.iterations
        # the loser was stopped where it was: its own serial prefix, unsolved
        loser = driver.drivers[1 - result.winner]
        assert not loser.planner.tree.solved and loser.in_flight == {}


def test_budget_is_per_tree_and_one_tree_is_the_ordinary_run(gates8, local2) -> None:
    driver = independent_trees(gates8, local2, trees=2, seed=3, deterministic=True)
    result = driver.run(budget=4)
    local2.drain()
    assert not result.solved and result.stopped_by == "budget" and result.winner == -1
    assert result.tree_iterations == (4, 4) and result.expansions == 8
    # one tree, two in flight: the shared-tree driver's deterministic tree
    from hcsp.parallel import parallel_planner

    one = independent_trees(gates8, local2, trees=1, seed=3, in_flight=2, deterministic=True)
    r1 = one.run(budget=400)
    local2.drain()
    shared = parallel_planner(gates8, local2, seed=3, in_flight=2, deterministic=True)
    r2 = shared.run(budget=400)
    local2.drain()
    assert r1.solved and r2.solved and r1.iterations == r2.iterations
    assert one.tree.signature() == shared.tree.signature()


def test_a_crashing_worker_costs_one_expansion_of_one_tree(gates8, gates8_spec,
                                                          monkeypatch) -> None:
    """Both trees' iteration 3 crash their worker: each costs that tree one failed
    edge with the reason, the workers are replaced and a tree still solves."""
    monkeypatch.setenv(FAULT_ENV, "crash@3")
    with LocalBackend(workers=2, timeout_s=60.0) as backend:
        backend.start(gates8_spec)
        driver = independent_trees(gates8, backend, trees=2, seed=0, deterministic=True)
        result = driver.run(budget=400)
        restarts = backend.stats.restarts
    assert result.solved
    assert result.lost == 2 and restarts == 2
    for d in driver.drivers:
        hit = [n for n in d.planner.tree if n.iteration == 3]
        assert len(hit) == 1
        assert hit[0].status is EdgeStatus.FAILED
        assert "died during the expansion" in hit[0].reason


def test_a_time_limit_stops_every_tree_and_abandons_hung_expansions(
        gates8, gates8_spec, monkeypatch) -> None:
    """Both trees' iteration 2 hangs its worker (timeout far away): the time limit ends
    the run, unsolved, with both expansions abandoned."""
    monkeypatch.setenv(FAULT_ENV, "hang@2")
    with LocalBackend(workers=2, timeout_s=60.0) as backend:
        backend.start(gates8_spec)
        driver = independent_trees(gates8, backend, trees=2, seed=1)
        result = driver.run(budget=400, time_limit=1.0)
    assert result.stopped_by == "time_limit" and not result.solved
    assert result.abandoned == 2 and result.tree_iterations == (2, 2)
    assert 1.0 <= result.wall_s < 10.0
    assert all(d.in_flight == {} for d in driver.drivers)
