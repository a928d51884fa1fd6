"""A recorded run reads back as the tree the planner grew, iteration by iteration."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from hcsp.core.events import StepFinished
from hcsp.record import load_run
from hcsp.record.recorder import RunInfo, RunRecorder
from hcsp.scene import load_scene

REPO = Path(__file__).resolve().parents[2]


def _record(tmp_path: Path, strategy: str, iterations: int, *, flush_every_s: float = 0.0):
    """Record ``iterations`` iterations of gates_3; keep the live tree's signature and the
    policy's statistics after every iteration."""
    scene = load_scene(REPO / "scenes" / "gates_3.yaml")
    planner = scene.planner(strategy=strategy, seed=4)
    path = tmp_path / f"{strategy}.rrd"
    recorder = RunRecorder(path, scene, RunInfo(strategy, 4, iterations, None, False),
                           flush_every_s=flush_every_s)
    recorder.attach(planner)
    live: dict[int, dict] = {}

    def snapshot(event) -> None:
        if isinstance(event, StepFinished):
            tree = planner.tree
            stats = {i: planner.policy.node_stats(i) for i in range(len(tree))}
            live[event.iteration] = {
                "signature": tree.signature(),
                "stats": stats,
                "visits": [n.times_selected for n in tree],
            }

    planner.subscribe(snapshot)
    result = planner.run(budget=iterations, until_solved=False)
    recorder.close(result)
    return planner, result, load_run(path), live


@pytest.mark.parametrize("flush_every_s", [0.0, 10.0])
def test_tree_at_every_iteration_matches_the_live_tree(tmp_path: Path,
                                                       flush_every_s: float) -> None:
    planner, result, run, live = _record(tmp_path, "mcts", 120, flush_every_s=flush_every_s)
    assert run.complete and run.committed == 120
    assert run.result is not None and run.result["iterations"] == result.iterations
    assert run.signature() == planner.tree.signature()
    for it in (1, 7, 30, 77, 120):
        tree = run.tree_at(it)
        assert tree.signature() == live[it]["signature"]
        assert [n.times_selected for n in tree] == live[it]["visits"]
    assert run.meta["seed"] == 4 and run.meta["strategy"] == "mcts"
    assert "walls: 3" in run.meta["scene_text"]


def test_mcts_statistics_as_of_each_iteration(tmp_path: Path) -> None:
    planner, _, run, live = _record(tmp_path, "mcts", 80)
    for it in (5, 40, 80):
        stats = run.stats_at(it)
        want = live[it]["stats"]
        n = len(live[it]["signature"])
        for i in range(n):
            w = want[i]
            assert stats["mu"][i] == pytest.approx(w["mu"], rel=1e-6, abs=1e-7)
            assert stats["sigma"][i] == pytest.approx(w["sigma"], rel=1e-5, abs=1e-7)
            assert stats["alpha"][i] == pytest.approx(w["alpha"], rel=1e-5, abs=1e-6)
            assert stats["beta"][i] == pytest.approx(w["beta"], rel=1e-5, abs=1e-6)
            assert stats["visits"][i] == w["visits"]
            if math.isinf(w["score"]):
                assert math.isinf(stats["score"][i])
    # the state of a node reads back exactly, trajectories too
    node = planner.tree[len(planner.tree) - 1]
    rec = run.nodes[node.id]
    assert rec.state().digest() == node.state.digest()
    if node.trajectory is not None:
        assert rec.trajectory() == node.trajectory


def test_policy_without_values_records_visits(tmp_path: Path) -> None:
    planner, _, run, _ = _record(tmp_path, "normalized", 60)
    stats = run.stats_at()
    visits = np.array([n.times_selected for n in planner.tree], dtype=float)
    np.testing.assert_array_equal(np.nan_to_num(stats["visits"], nan=0.0), visits)
    assert np.isnan(stats["mu"]).all()
    assert run.signature() == planner.tree.signature()


def test_checkpoint_locks_round_trip(tmp_path: Path) -> None:
    from hcsp.scene import scene_from_dict

    data = {
        "name": "locked_gates",
        "domain": {"type": "gates", "params": {"walls": 3}},
        "hierarchy": {"type": "repetition", "params": {"until": "passed_all_walls"},
                      "child": {"type": "checkpoint", "child": {"type": "gate_move"}}},
    }
    scene = scene_from_dict(data, source="locked.yaml")
    planner = scene.planner(strategy="mcts", seed=1)
    recorder = RunRecorder(tmp_path / "l.rrd", scene, RunInfo("mcts", 1, 200),
                           flush_every_s=0.0).attach(planner)
    result = planner.run(budget=200)
    recorder.close(result)
    run = load_run(tmp_path / "l.rrd")
    locked = [n.id for n in planner.tree if n.locked]
    assert locked, "the checkpoint should have frozen some nodes"
    assert [n.id for n in run.tree_at() if n.locked] == locked
    # before the first lock nothing is frozen
    first = min(it for it, _ in run.locks)
    assert not any(n.locked for n in run.tree_at(first - 1))
