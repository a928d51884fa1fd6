"""The pipelined driver: the in-process tree node for node (local and Ray workers,
any depth), speculations that hit, and a crash costs one expansion."""

from __future__ import annotations

import json
import subprocess
import sys

import pytest

from hcsp.core.tree import EdgeStatus
from hcsp.parallel import FAULT_ENV, LocalBackend, SceneSpec
from hcsp.parallel.pipeline import PipelinedPlanner
from tests.parallel.conftest import REPO


def _pipelined(scene, backend, *, seed: int, depth: int | None = None, **run):
    driver = PipelinedPlanner(scene.planner(seed=seed), backend, SceneSpec.from_scene(scene),
                              depth=depth)
    result = driver.run(**(run or {"budget": 400}))
    backend.drain()
    return driver, result


def test_the_tree_is_the_in_process_tree(pick, pick_local2, seed: int = 1) -> None:
    serial = pick.planner(seed=seed)
    serial.run(budget=400, until_solved=True)
    driver, result = _pipelined(pick, pick_local2, seed=seed)
    assert result.solved and serial.tree.solved
    assert driver.tree.signature() == serial.tree.signature()
    assert result.expansions == len(driver.tree) - 1 and result.lost == 0
    # the dive was overlapped: speculations were sent and the policy chose some of them
    assert result.speculated > 0 and 0 < result.hits <= result.speculated
    assert result.hits + result.discarded <= result.speculated + result.abandoned


def test_deeper_chains_and_gates_keep_the_tree(pick, pick_local2, gates8, gates8_spec) -> None:
    serial = pick.planner(seed=2)
    serial.run(budget=400, until_solved=True)
    driver, _ = _pipelined(pick, pick_local2, seed=2, depth=3)  # 3 along the chain, 2 workers
    assert driver.tree.signature() == serial.tree.signature()
    with LocalBackend(workers=2) as backend:  # many cheap, mostly failing expansions
        backend.start(gates8_spec)
        a, res = _pipelined(gates8, backend, seed=4, budget=300, until_solved=False)
    ref = gates8.planner(seed=4)
    ref.run(budget=300, until_solved=False)
    assert res.iterations == 300 and a.tree.signature() == ref.tree.signature()


def test_a_crashed_worker_costs_one_expansion(gates8, gates8_spec, monkeypatch) -> None:
    monkeypatch.setenv(FAULT_ENV, "crash@3")
    with LocalBackend(workers=2) as backend:
        backend.start(gates8_spec)
        driver, result = _pipelined(gates8, backend, seed=0, budget=400)
        restarts = backend.stats.restarts
    assert result.solved and result.lost >= 1 and restarts >= 1
    node = next(n for n in driver.tree if n.iteration == 3)
    assert node.status is EdgeStatus.FAILED and "exit code 70" in node.reason
    assert sorted(n.iteration for n in driver.tree)[1:] == list(range(1, len(driver.tree)))


def test_ray_workers_give_the_same_tree(pick) -> None:
    ray = pytest.importorskip("ray")
    from hcsp.parallel.ray_backend import RayBackend

    ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False)
    try:
        with RayBackend(workers=2) as backend:
            backend.start(SceneSpec.from_scene(pick))
            driver, result = _pipelined(pick, backend, seed=1)
    finally:
        ray.shutdown()
    serial = pick.planner(seed=1)
    serial.run(budget=400, until_solved=True)
    assert result.solved and driver.tree.signature() == serial.tree.signature()


def test_plan_cli_pipeline_matches_the_serial_plan(tmp_path) -> None:
    def plan(*extra: str) -> dict:
        out = tmp_path / f"{len(extra)}.json"
        proc = subprocess.run([sys.executable, "-m", "hcsp", "plan", "scenes/gates_3.yaml",
                               "--seed", "5", "--json", str(out), *extra],
                              capture_output=True, text=True, timeout=300, cwd=REPO)
        assert proc.returncode == 0, proc.stderr
        return json.loads(out.read_text())

    serial, piped = plan(), plan("--workers", "2", "--pipeline")
    assert piped["parallel"]["mode"] == "in order, pipelined"
    assert piped["solution"] == serial["solution"] and piped["iterations"] == serial["iterations"]
    bad = subprocess.run([sys.executable, "-m", "hcsp", "plan", "scenes/gates_3.yaml",
                          "--pipeline"], capture_output=True, text=True, timeout=120, cwd=REPO)
    assert bad.returncode == 2 and "--pipeline needs --workers or --ray" in bad.stderr
