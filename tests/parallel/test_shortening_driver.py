"""The shortening schedule: the search on one worker, shortening on the others — the
in-process tree and every trajectory, node for node (local and Ray), and a lost
worker costs one expansion or leaves one edge unshortened."""

from __future__ import annotations

import json

import numpy as np
import pytest

from hcsp.core.tree import EdgeStatus, TrajectoryTree
from hcsp.parallel import (
    FAULT_ENV,
    EdgeShortened,
    LocalBackend,
    SceneSpec,
    Schedule,
    ShorteningDriver,
    TreeDriver,
    make_driver,
)
from tests.cli_runner import run_hcsp
from tests.parallel.conftest import SCENES, assert_plan_usage_error, plan_pick

pytestmark = pytest.mark.slow


def _shortening(scene, backend, *, seed: int, **run):
    driver = ShorteningDriver(scene.planner(seed=seed), backend, SceneSpec.from_scene(scene))
    events: list[EdgeShortened] = []
    driver.planner.subscribe(
        lambda e: events.append(e) if isinstance(e, EdgeShortened) else None)
    result = driver.run(**(run or {"budget": 400}))
    backend.drain()
    return driver, result, events


def _same_trajectories(a: TrajectoryTree, b: TrajectoryTree, *,
                       every_edge: bool = False) -> None:
    """``a``'s trajectories are ``b``'s (the sequential planner's) on the solution path
    (on every edge with ``every_edge``); an edge off it whose shortening was not waited
    for keeps its unshortened path: the same group, from the same start to the same end."""
    exact = set(range(len(a))) if every_edge else set(a.solution())
    assert exact and exact <= set(range(len(a)))
    for x, y in zip(a, b, strict=True):
        assert (x.trajectory is None) == (y.trajectory is None), x.id
        if x.trajectory is None:
            continue
        assert x.trajectory.group == y.trajectory.group and x.trajectory.virtual == (
            y.trajectory.virtual)
        if x.id in exact or np.array_equal(x.trajectory.waypoints, y.trajectory.waypoints):
            assert np.array_equal(x.trajectory.waypoints, y.trajectory.waypoints), x.id
            assert x.trajectory.duration_s == y.trajectory.duration_s
        else:
            ends = [x.trajectory.waypoints[[0, -1]], y.trajectory.waypoints[[0, -1]]]
            assert np.array_equal(*ends), x.id


@pytest.mark.parametrize("seed", [1, 2])
def test_tree_and_trajectories_are_the_in_process_ones(pick, pick_local2, seed: int) -> None:
    serial = pick.planner(seed=seed)
    serial.run(budget=400, until_solved=True)
    driver, result, events = _shortening(pick, pick_local2, seed=seed)
    assert result.solved and serial.tree.solved and result.stopped_by == "solved"
    assert driver.tree.signature() == serial.tree.signature()
    _same_trajectories(driver.tree, serial.tree)
    # arm edges were shortened elsewhere; those off the solution not waited for
    moved = [n for n in driver.tree if n.trajectory is not None and not n.trajectory.virtual]
    assert result.shortened + result.kept_unshortened == len(events) > 0
    assert {e.node_id for e in events} <= {n.id for n in moved}
    assert result.shortening_lost == result.lost == 0
    assert result.mode == "shortening"
    assert result.expansions == len(driver.tree) - 1
    assert 0 < result.search_wall_s <= result.wall_s


def test_a_run_to_a_budget_waits_for_every_shortening(pick, pick_local2) -> None:
    serial = pick.planner(seed=2)
    serial.run(budget=60, until_solved=False)
    driver, result, events = _shortening(pick, pick_local2, seed=2, budget=60,
                                         until_solved=False)
    assert driver.tree.signature() == serial.tree.signature() and result.stopped_by == "budget"
    _same_trajectories(driver.tree, serial.tree, every_edge=True)
    assert result.unshortened == 0 and result.shortened + result.kept_unshortened == len(events)


@pytest.mark.ray
def test_ray_workers_give_the_same_tree_and_trajectories(pick) -> None:
    ray = pytest.importorskip("ray")
    from hcsp.parallel.ray_backend import RayBackend

    ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False)
    try:
        with RayBackend(workers=2) as backend:
            backend.start(SceneSpec.from_scene(pick))
            driver, result, _ = _shortening(pick, backend, seed=1)
    finally:
        ray.shutdown()
    serial = pick.planner(seed=1)
    serial.run(budget=400, until_solved=True)
    assert result.solved and driver.tree.signature() == serial.tree.signature()
    _same_trajectories(driver.tree, serial.tree)


def test_one_worker_shortens_after_the_search(pick) -> None:
    serial = pick.planner(seed=1)
    serial.run(budget=400, until_solved=True)
    with LocalBackend(workers=1) as backend:
        spec = SceneSpec.from_scene(pick)
        backend.start(spec)
        driver, result, events = _shortening(pick, backend, seed=1)
        # the factory's one-worker schedule shortens inline instead: the same tree
        inline = make_driver(pick.planner(seed=1), backend, spec,
                             schedule=Schedule("shortening"))
        inline_result = inline.run(budget=400)
    assert driver.tree.signature() == serial.tree.signature()
    _same_trajectories(driver.tree, serial.tree)
    # nothing could be shortened while the only worker searched
    last_node = max(n.iteration for n in driver.tree)
    assert events and all(e.elapsed_s > 0 for e in events)
    assert result.iterations == last_node
    assert isinstance(inline, TreeDriver) and inline.k == 1 and inline.mode == "tree-ordered"
    assert inline_result.shortened == 0 and inline.tree.signature() == serial.tree.signature()
    _same_trajectories(inline.tree, serial.tree)


def test_a_crashed_worker_costs_one_expansion(pick, monkeypatch) -> None:
    serial = pick.planner(seed=1)
    serial.run(budget=400, until_solved=True)
    crash_at = next(n.iteration for n in serial.tree
                    if n.trajectory is not None and not n.trajectory.virtual)
    monkeypatch.setenv(FAULT_ENV, f"crash@{crash_at}")
    with LocalBackend(workers=2) as backend:
        backend.start(SceneSpec.from_scene(pick))
        driver, result, _ = _shortening(pick, backend, seed=1, budget=60, until_solved=False)
        restarts = backend.stats.restarts
    assert result.lost >= 1 and restarts >= 1 and result.iterations == 60
    node = next(n for n in driver.tree if n.iteration == crash_at)
    assert node.status is EdgeStatus.FAILED and "exit code 70" in node.reason
    assert sorted(n.iteration for n in driver.tree)[1:] == list(range(1, len(driver.tree)))


def test_a_hung_shortening_leaves_its_edge_unshortened(pick, monkeypatch) -> None:
    """A worker that hangs on a shortening is killed at the timeout; the edge keeps
    its unshortened (valid) path and the search goes on."""
    import hcsp.parallel.jobs as jobs

    serial = pick.planner(seed=1)
    serial.run(budget=40, until_solved=False)
    moved = [n for n in serial.tree if n.trajectory is not None and n.trajectory.group == "arm"]
    assert moved  # arm paths are shortened elsewhere (base paths inline: se2 winding)
    monkeypatch.setenv(FAULT_ENV, f"hang-shorten@{moved[0].iteration}")
    assert jobs.FAULT_ENV == FAULT_ENV
    with LocalBackend(workers=2, timeout_s=5.0) as backend:
        backend.start(SceneSpec.from_scene(pick))
        driver, result, events = _shortening(pick, backend, seed=1, budget=40, until_solved=False)
    assert driver.tree.signature() == serial.tree.signature()
    assert result.shortening_lost == 1 and "timed out" in result.shortening_reasons[0]
    lost = [e for e in events if e.reason]
    assert [e.node_id for e in lost] == [moved[0].id] and lost[0].trajectory is None
    kept = driver.tree[moved[0].id].trajectory
    assert len(kept.waypoints) > len(moved[0].trajectory.waypoints)  # the unshortened path


def test_plan_cli_shortening_schedule_matches_the_serial_plan(
        tmp_path, pick_serial_plan) -> None:
    serial = pick_serial_plan
    parallel = plan_pick(tmp_path, "--workers", "2", "--parallel", "shortening")
    par = parallel["parallel"]
    assert par["mode"] == "shortening" and par["in_flight"] == 1
    assert par["shortened"] + par["kept_unshortened"] > 0 and par["unshortened"] == 0
    # the replayable solution record: the same waypoints, so the same shortened paths
    assert parallel["solution"] == serial["solution"]
    assert parallel["iterations"] == serial["iterations"]
    for extra, words in ((["--parallel", "shortening"], "--parallel needs --workers"),
                         (["--workers", "2", "--parallel", "shortening", "--in-flight", "2"],
                          "the shortening schedule keeps one iteration in flight")):
        assert_plan_usage_error(tmp_path, extra, words)


def test_bench_parallel_runs_the_shortening_schedule(tmp_path) -> None:
    res = run_hcsp("bench", "parallel", "--scene", SCENES / "pick_and_place.yaml", "--workers",
                   "1,2", "--backends", "local", "--trials", "2", "--seed", "1",
                   "--parallel", "shortening",
                   "--no-inprocess", "-q", "--json", tmp_path / "d.json", cwd=tmp_path)
    assert res.returncode == 0, res.stdout + res.stderr
    data = json.loads((tmp_path / "d.json").read_text())
    per = data["backends"]["local"]
    assert data["mode"] == "shortening" and per["2"]["solved"] == 2
    assert "speculated" in per["2"]["trials"]
    # the sequential tree either way: the same iterations trial by trial
    assert per["1"]["trials"]["iterations"] == per["2"]["trials"]["iterations"]
    assert "schedule shortening" in res.stdout
