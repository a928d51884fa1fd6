"""The tree schedules on local spawned workers: exactness, determinism, faults."""

from __future__ import annotations

import math

import pytest

from hcsp.core.tree import EdgeStatus
from hcsp.parallel import (
    FAULT_ENV,
    BackendError,
    ExpansionDispatched,
    LocalBackend,
    SceneSpec,
    Schedule,
    scene_driver,
)
from hcsp.scene import load_scene
from tests.parallel.conftest import SCENES

BUDGET = 300


@pytest.fixture(scope="module")
def local2(gates8_spec):
    with LocalBackend(workers=2, timeout_s=60.0) as backend:
        backend.start(gates8_spec)
        yield backend


def _grow(scene, backend, *, seed: int, k: int | None = None, strategy: str = "mcts",
          mode: str = "tree-ordered", **run):
    driver = scene_driver(scene, backend, strategy=strategy, seed=seed,
                          schedule=Schedule(mode, k))
    result = driver.run(**(run or {"budget": BUDGET, "until_solved": False}))
    backend.drain()
    return driver, result


def test_one_in_flight_is_the_in_process_planner(gates8, local2) -> None:
    """k = 1: nothing is ever pending at a choice, so the tree is bit for bit the
    in-process planner's, for every strategy — the job reproduces the expansion."""
    for strategy in ("mcts", "normalized", "random", "backtracking"):
        serial = gates8.planner(strategy=strategy, seed=3)
        serial.run(budget=BUDGET, until_solved=False)
        driver, result = _grow(gates8, local2, seed=3, k=1, strategy=strategy)
        assert result.expansions == BUDGET and result.abandoned == 0
        assert driver.tree.signature() == serial.tree.signature(), strategy


@pytest.mark.parametrize("strategy", ["mcts", "normalized"])
def test_same_seed_and_k_give_the_same_tree(gates8, local2, strategy: str) -> None:
    a, _ = _grow(gates8, local2, seed=7, k=2, strategy=strategy)
    b, _ = _grow(gates8, local2, seed=7, k=2, strategy=strategy)
    c, _ = _grow(gates8, local2, seed=7, k=3, strategy=strategy)  # 3 in flight on 2 workers
    d, _ = _grow(gates8, local2, seed=7, k=3, strategy=strategy)
    serial = gates8.planner(strategy=strategy, seed=7)
    serial.run(budget=BUDGET, until_solved=False)
    assert len(a.tree) == BUDGET + 1
    assert a.tree.signature() == b.tree.signature()
    assert c.tree.signature() == d.tree.signature()
    # pending counts change the choices: k shapes the tree
    assert a.tree.signature() != serial.tree.signature()
    assert a.tree.signature() != c.tree.signature()


def test_pending_counts_spread_choices_and_leave_no_trace(gates8, local2) -> None:
    """With k in flight MCTS picks a different source while one is pending (unless it
    still wins), and after the run no pending count is left in the scores."""
    events = []
    driver = scene_driver(gates8, local2, seed=11, observers=[events.append],
                          schedule=Schedule("tree", 2))
    driver.run(budget=200, until_solved=False)
    sources = [e.node_id for e in events if isinstance(e, ExpansionDispatched)]
    assert len(sources) == 200
    assert len(set(sources)) > 20
    policy = driver.planner.policy
    assert policy._pending == {}
    # every score is again the one the statistics give (bit for bit)
    mu, sigma = policy.value_arrays()
    for i in range(len(driver.tree)):
        n = policy.n_children[i]
        assert mu[i] == policy.value[i]
        assert sigma[i] == math.sqrt(max(mu[i] * (1 - mu[i]), 0.0) / (n + 2.0))


@pytest.mark.slow
def test_as_completed_mode_solves_a_manipulation_scene() -> None:
    scene = load_scene(SCENES / "table_rearrangement.yaml")  # PDDL files beside the scene
    with LocalBackend(workers=2) as backend:
        backend.start(SceneSpec.from_scene(scene))
        _, result = _grow(scene, backend, seed=0, mode="tree", budget=200, time_limit=120.0)
        assert result.solved and result.stopped_by == "solved"
        assert result.lost == 0
        serial = scene.planner(seed=0)
        serial.run(budget=200)
        exact, _ = _grow(scene, backend, seed=0, k=1, budget=200)
        assert exact.tree.signature() == serial.tree.signature()


def _faulty_run(gates8, gates8_spec, monkeypatch, fault: str, *, timeout_s: float | None):
    monkeypatch.setenv(FAULT_ENV, fault)
    with LocalBackend(workers=2, timeout_s=timeout_s) as backend:
        backend.start(gates8_spec)
        driver, result = _grow(gates8, backend, seed=0, budget=400, until_solved=True)
        return driver, result, backend.stats


@pytest.mark.parametrize("fault,timeout_s,words", [
    ("crash@3", None, "died during the expansion (worker process exited (exit code 70))"),
    ("hang@3", 1.5, "expansion timed out after 1.5 s"),
    ("raise@3", None, "failed: RuntimeError: injected fault at iteration 3"),
])
def test_a_failing_worker_costs_one_expansion(gates8, gates8_spec, monkeypatch, fault,
                                             timeout_s, words) -> None:
    driver, result, stats = _faulty_run(gates8, gates8_spec, monkeypatch, fault,
                                        timeout_s=timeout_s)
    assert result.solved
    hit = [n for n in driver.tree if n.iteration == 3]
    assert len(hit) == 1
    node = hit[0]
    assert node.status is EdgeStatus.FAILED and words in node.reason
    assert result.lost == 1
    others = [n for n in driver.tree if n.iteration != 3 and n.failed]
    assert all("worker" not in n.reason for n in others)
    assert stats.restarts == (0 if fault.startswith("raise") else 1)


def test_a_worker_that_cannot_build_the_scene_is_one_line(gates8_spec) -> None:
    data = dict(gates8_spec.data, domain={"type": "gates", "params": {"walls": 0}})
    bad = SceneSpec(gates8_spec.source, data, "broken")
    with pytest.raises(BackendError) as err, LocalBackend(workers=1) as backend:
        backend.start(bad)
    text = str(err.value)
    assert "\n" not in text
    assert text.startswith("local worker 0 could not start: SceneError") and "walls" in text


def test_arrival_order_does_not_wait_for_a_hung_worker(gates8, gates8_spec, monkeypatch) -> None:
    """Folding as outcomes arrive, the search solves on the other worker while one hangs;
    the hung expansion is abandoned when the run stops, long before its timeout."""
    monkeypatch.setenv(FAULT_ENV, "hang@2")
    with LocalBackend(workers=2, timeout_s=60.0) as backend:
        backend.start(gates8_spec)
        driver = scene_driver(gates8, backend, seed=0, schedule=Schedule("tree"))
        result = driver.run(budget=400)  # no drain: closing the backend kills the hung worker
        assert result.solved and result.wall_s < 30.0
        assert result.abandoned >= 1 and 2 not in {n.iteration for n in driver.tree}
