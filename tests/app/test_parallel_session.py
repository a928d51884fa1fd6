"""The workbench with worker processes (``hcsp app --workers N``): expansions in
flight are counted, drawn as orange dashed placeholders, never picked, and the
session steps, pauses, resets and closes as without workers.

Real spawned workers (:class:`hcsp.parallel.LocalBackend`) on gates_3 (each
expansion is microseconds: the workers' pipes are what is exercised).
"""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np
import pytest
import yaml

from hcsp.core.events import NodeAdded
from hcsp.core.state import State
from hcsp.core.tree import EdgeStatus, TrajectoryTree
from hcsp.parallel import ExpansionDispatched, Schedule
from hcsp.scene import load_scene
from hcsp_app.session import PlanningSession
from hcsp_app.tree_layout import IN_FLIGHT, TreeArrays
from hcsp_app.tree_view import LAYER_COLORS, STATUS_COLORS, TreeView, assign_layers, dashed
from hcsp_app.workbench import Workbench

SCENES = Path(__file__).resolve().parents[2] / "scenes"
GATES = SCENES / "gates_3.yaml"


def _wait(check, timeout: float = 30.0) -> None:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if check():
            return
        time.sleep(0.01)
    raise AssertionError("timed out")


def _tree() -> TrajectoryTree:
    tree = TrajectoryTree(State({"x": [0.0]}), options=(), is_goal=False)
    tree.add_child(0, state=State({"x": [1.0]}), status=EdgeStatus.SUCCEEDED)
    tree.add_child(0, state=State({"x": [2.0]}), status=EdgeStatus.FAILED)
    return tree


def test_placeholders_follow_the_tree_as_children_of_their_sources() -> None:
    arrays = TreeArrays()
    arrays.sync(_tree())
    snap = arrays.snapshot().with_in_flight([1, 0, 1])
    assert len(snap) == 6
    assert list(snap.parent[3:]) == [1, 0, 1] and list(snap.depth[3:]) == [2, 1, 2]
    assert list(snap.status[3:]) == [IN_FLIGHT] * 3 and not snap.goal[3:].any()
    assert arrays.snapshot().with_in_flight([]) is not None
    layers = assign_layers(snap, solution=(), shade=np.full(3, 0.5))  # shade: tree only
    assert list(layers[3:]) == [IN_FLIGHT] * 3
    assert tuple(LAYER_COLORS[IN_FLIGHT]) == tuple(STATUS_COLORS[IN_FLIGHT]) == (250, 140, 0)


def test_dashes_lie_on_their_segment_with_gaps_between() -> None:
    seg = np.array([[[0.0, 0.0, 1.0], [0.0, 0.0, 0.0]]])
    d = dashed(seg, 5)
    assert d.shape == (5, 2, 3)
    np.testing.assert_allclose(d[:, :, :2], 0.0)
    np.testing.assert_allclose(d[0, 0], seg[0, 0])
    z0, z1 = d[:, 0, 2], d[:, 1, 2]
    np.testing.assert_allclose(z0 - z1, 0.12)  # 60 % of a fifth of the length
    assert np.all(z1[:-1] > z0[1:] + 1e-9)  # a gap before the next dash
    assert dashed(np.zeros((0, 2, 3)), 5).shape == (0, 2, 3)


def test_the_view_draws_placeholders_and_never_picks_one() -> None:
    import viser

    server = viser.ViserServer(host="127.0.0.1", port=0, verbose=False)
    try:
        view = TreeView(server)
        arrays = TreeArrays()
        arrays.sync(_tree())
        assert view.update(arrays.snapshot(), in_flight=(1, 1))
        assert view.size == 3 and view.in_flight == 2
        assert view._handles["edges_in_flight"].count == 2 * 5  # two dashed connectors
        assert view._handles[f"nodes_{IN_FLIGHT}"].count == 2
        ghost = view._positions[3]
        assert view.pick(ghost + np.array([0.0, -5.0, 0.0]), np.array([0.0, 1.0, 0.0])) != 3
        assert not view.update(arrays.snapshot(), in_flight=(1, 1))  # nothing changed
        assert view.update(arrays.snapshot(), in_flight=())
        assert view.in_flight == 0 and view._handles["edges_in_flight"].count == 0
    finally:
        server.stop()


def test_a_session_with_two_workers_keeps_two_in_flight_and_solves() -> None:
    session = PlanningSession(GATES, seed=7, budget=400, strategy="mcts", workers=2)
    seen: list[int] = []
    added: list[int] = []

    def watch(event) -> None:
        if isinstance(event, ExpansionDispatched):
            seen.append(len(session.in_flight))
        elif isinstance(event, NodeAdded):
            added.append(event.node.id)

    session.watchers.append(watch)
    try:
        assert session.workers == 2
        backend = session._parallel.backend
        assert backend is not None and backend.live_workers == 2
        session.run()
        _wait(lambda: not session.running)
        with session.lock:
            assert session.solved and session.done
            assert session.in_flight == ()  # the rest abandoned once solved
            tree = session.planner.tree
            assert added == list(range(1, len(tree)))  # every fold was one new node
            assert len(session.history) == len(tree) - 1
        assert max(seen) == 2  # a dispatch while the other expansion was out
    finally:
        session.close()
    assert backend.live_workers == 0


def _same_trajectories(a: TrajectoryTree, b: TrajectoryTree) -> bool:
    return all((x.trajectory is None) == (y.trajectory is None) and (
        x.trajectory is None or np.array_equal(x.trajectory.waypoints, y.trajectory.waypoints))
        for x, y in zip(a, b, strict=True))


@pytest.mark.slow
def test_each_scene_gets_the_schedule_hcsp_plan_picks() -> None:
    """``hcsp app --workers 2`` runs the schedule ``hcsp plan --workers 2`` picks:
    shortening for table clearing, tree where the scene names it (pick and place)."""
    for name, want in (("table_clearing.yaml", "shortening"), ("pick_and_place.yaml", "tree")):
        session = PlanningSession(SCENES / name, seed=1, budget=10, workers=2)
        try:
            assert session.schedule == want, name
        finally:
            session.close()


@pytest.mark.slow
def test_the_shortening_schedule_grows_the_sequential_tree() -> None:
    """With the shortening schedule (table clearing's default; named here for pick and
    place, whose search is shorter): the sequential tree, its expansions in flight one
    (or two, speculating) at a time, the trajectories shortened on the other worker —
    also while paused after a step."""
    pick = SCENES / "pick_and_place.yaml"
    serial = load_scene(pick).planner(seed=1)
    serial.run(budget=400)
    session = PlanningSession(pick, seed=1, budget=400, strategy="mcts", workers=2,
                              schedule=Schedule("shortening"))
    seen: list[int] = []
    session.watchers.append(
        lambda e: seen.append(len(session.in_flight)) if isinstance(e, ExpansionDispatched)
        else None)
    try:
        assert session.schedule == "shortening"
        session.step(3)  # exactly three iterations, then their shortenings while paused
        _wait(lambda: not session.running, timeout=120)
        with session.lock:
            assert session.iteration == 3 and len(session.planner.tree) == 4
        _wait(lambda: session._parallel.background == 0, timeout=120)
        session.run()
        _wait(lambda: not session.running, timeout=300)
        with session.lock:
            tree = session.planner.tree
            assert session.solved and session.done and session.in_flight == ()
            assert session._parallel.background == 0  # every shortening folded back
            assert tree.signature() == serial.tree.signature()
            assert _same_trajectories(tree, serial.tree)
        assert seen and min(seen) >= 1 and max(seen) <= 2
    finally:
        session.close()


def test_steps_fold_exactly_that_many_and_pause_leaves_none_out() -> None:
    session = PlanningSession(GATES, seed=7, budget=400, strategy="mcts", workers=2)
    try:
        session.step(3)
        _wait(lambda: not session.running)
        with session.lock:
            assert len(session.planner.tree) == 4 and session.iteration == 3
            assert session.in_flight == ()
        backend = session._parallel.backend
        session.reset(seed=8)  # the same scene: the same workers
        assert session._parallel.backend is backend and session.iteration == 0
        session.reset(scene_path=SCENES / "gates_8.yaml")  # another scene: new workers
        assert session._parallel.backend is not backend and backend.live_workers == 0
        session.step(1)
        _wait(lambda: not session.running)
        assert len(session.planner.tree) == 2
    finally:
        session.close()


def test_paused_expansions_stay_drawn_in_flight_until_a_step_folds_one(tmp_path: Path) -> None:
    data = yaml.safe_load((SCENES / "gates_8.yaml").read_text())
    data["domain"]["params"]["gate_fraction"] = 1e-6  # never solved: pauses catch it growing
    unsolvable = tmp_path / "gates_closed.yaml"
    unsolvable.write_text(yaml.safe_dump(data))
    with Workbench(unsolvable, port=0, seed=7, strategy="mcts", workers=2) as wb:
        session, status = wb.session, wb.controls.status
        _wait(lambda: "In flight: 0 on 2 workers" in status.content)
        for _ in range(50):  # pause until a pause catches expansions out
            session.run()
            time.sleep(0.05)
            session.pause()
            _wait(lambda: not session.running)
            with session.lock:
                out = session.in_flight
            if out:
                break
        assert out and not session.solved
        k = len(out)
        with session.lock:
            n = len(session.planner.tree)
        # the view catches up with the paused tree (an earlier pause may have left the same
        # count in flight on a smaller tree drawn)
        _wait(lambda: wb.tree_view.in_flight == k and wb.tree_view.size == n
              and f"In flight: {k} on" in status.content)
        assert wb.tree_view._handles[f"nodes_{IN_FLIGHT}"].count == k
        assert wb.tree_view._handles["edges_in_flight"].count == 5 * k
        session.step(1)  # folds one of them and sends nothing new
        _wait(lambda: len(session.planner.tree) == n + 1 and not session.running)
        assert len(session.in_flight) == k - 1
        _wait(lambda: wb.tree_view.in_flight == k - 1)
    with pytest.raises(ValueError, match="workers"):
        PlanningSession(GATES, workers=-1)


@pytest.mark.ray
def test_the_workbench_on_ray_actors_solves_switches_scene_and_stops_its_ray() -> None:
    import ray

    assert not ray.is_initialized()
    with Workbench(GATES, port=0, seed=7, strategy="mcts", workers=2, ray="") as wb:
        session, status = wb.session, wb.controls.status
        assert ray.is_initialized() and ray.cluster_resources()["CPU"] == 4  # room for two sets
        assert session.workers == 2 and session.backend_name == "ray"
        backend = session._parallel.backend
        assert backend is not None and backend.name == "ray" and backend.live_workers == 2
        _wait(lambda: "In flight: 0 on 2 Ray actors" in status.content)
        seen: list[int] = []
        session.watchers.append(
            lambda e: seen.append(len(session.in_flight)) if isinstance(e, ExpansionDispatched)
            else None)
        session.run()
        _wait(lambda: not session.running, timeout=60)
        with session.lock:
            assert session.solved and session.in_flight == ()
        assert max(seen) == 2
        session.reset(scene_path=SCENES / "gates_8.yaml")  # new actors, the old ones stopped
        assert session._parallel.backend is not backend and backend.live_workers == 0
        session.step(2)
        _wait(lambda: not session.running, timeout=60)
        assert len(session.planner.tree) == 3
    assert not ray.is_initialized()  # the Ray the workbench started is shut down


def test_the_status_names_ray_actors() -> None:
    from hcsp_app.controls import StatusLine

    line = StatusLine(True, 3, 4, 0, False, False, 1, 10, in_flight=2, workers=2, backend="ray")
    assert "In flight: 2 on 2 Ray actors" in line.markdown()
    assert "In flight: 1 on 2 workers" in StatusLine(
        True, 3, 4, 0, False, False, 1, 10, in_flight=1, workers=2).markdown()
    assert "In flight: 1 on 2 workers · Schedule: shortening" in StatusLine(
        True, 3, 4, 0, False, False, 1, 10, in_flight=1, workers=2,
        schedule="shortening").markdown()


@pytest.mark.ray
def test_an_unreachable_ray_cluster_is_one_line_and_exit_2() -> None:
    import subprocess
    import sys

    proc = subprocess.run([sys.executable, "-m", "hcsp", "app", "--port", "0", "--ray",
                           "127.0.0.1:1", str(GATES)], capture_output=True, text=True,
                          cwd=SCENES.parent, timeout=120)
    assert proc.returncode == 2
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and "--ray 127.0.0.1:1: no Ray cluster reachable" in lines[0], lines
