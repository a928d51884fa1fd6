"""Execute while planning, without a browser: the session-side driver and the workbench's markers.

Deterministic where it can be: gates_3 with seed 7 (MCTS solves it in 58
iterations) and a modelled iteration time, so the robot's walk can be compared
move for move with :func:`hcsp.execution.interleave.run_interleaved`; a fake
wall clock drives the real-time run to the goal.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Iterator
from pathlib import Path

import numpy as np
import pytest

from hcsp.core.state import State
from hcsp.core.tree import EdgeStatus, TrajectoryTree
from hcsp.execution import Greedy, MinExpectedTraversals
from hcsp.execution.interleave import run_interleaved
from hcsp.scene import load_scene
from hcsp.scene.frames import Frame
from hcsp_app.executing import POLICIES, ExecutionDriver, RobotPosition, frame_at, make_policy
from hcsp_app.execution_view import ROBOT_RGB, along
from hcsp_app.session import PlanningSession
from hcsp_app.workbench import Workbench

SCENES = Path(__file__).resolve().parents[2] / "scenes"
GATES = SCENES / "gates_3.yaml"
SEED = 7  # MCTS solves gates_3 in 58 iterations with this seed


def wait_until(check: Callable[[], bool], *, timeout: float = 30.0, what: str = "it") -> None:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if check():
            return
        time.sleep(0.01)
    raise AssertionError(f"timed out after {timeout} s waiting for {what}")


class FakeClock:
    """A wall clock the test moves by hand (s)."""

    def __init__(self) -> None:
        self.now = 100.0

    def __call__(self) -> float:
        return self.now


@pytest.fixture
def session() -> Iterator[PlanningSession]:
    s = PlanningSession(GATES, seed=SEED)
    try:
        yield s
    finally:
        s.close()


def plan_until_done(session: PlanningSession) -> None:
    session.run()
    wait_until(lambda: session.done and not session.running, what="planning to stop")


def run_to_goal(driver: ExecutionDriver, clock: FakeClock, *, dt: float = 0.1) -> int:
    """Tick the fake clock until the robot stands at the goal; the number of ticks."""
    for ticks in range(1, 100_000):
        clock.now += dt
        driver.tick()
        if not driver.moving:
            return ticks
    raise AssertionError("the robot never reached the goal")


def assert_walk(tree: TrajectoryTree, moves: list) -> None:
    """Moves chain from the root, each along one succeeded edge, in time order."""
    at, t = 0, 0.0
    for m in moves:
        assert m.a == at, f"a move starts at {m.a}, the robot was at {at}"
        child = m.b if tree[m.b].parent == m.a else m.a
        assert tree[child].parent in (m.a, m.b) and child != 0, f"{m.a}-{m.b} is not an edge"
        assert tree[child].status is EdgeStatus.SUCCEEDED, f"edge into {child} did not succeed"
        assert m.t >= t
        at, t = m.b, m.t


# -- the pure pieces -------------------------------------------------------------------------


def test_make_policy_names_every_policy_and_rejects_bad_ones() -> None:
    assert POLICIES == ("conservative", "greedy", "dynamic b", "fixed b")
    assert [make_policy(name, 3.0).name for name in POLICIES] == [
        "conservative", "greedy", "dynamic", "b=3"]
    assert make_policy("dynamic b").b is None  # type: ignore[attr-defined]
    with pytest.raises(ValueError, match="b must be >= 1"):
        make_policy("fixed b", 0.5)
    with pytest.raises(ValueError, match="unknown traversal policy 'teleport'"):
        make_policy("teleport")


def test_along_interpolates_a_polyline_by_length() -> None:
    pts = np.array([[0.0, 0, 0], [0, -1, 0], [3, -1, 0], [3, -2, 0]])  # lengths 1, 3, 1
    np.testing.assert_allclose(along(pts, 0.0), [0, 0, 0])
    np.testing.assert_allclose(along(pts, 0.1), [0, -0.5, 0])
    np.testing.assert_allclose(along(pts, 0.5), [1.5, -1, 0])
    np.testing.assert_allclose(along(pts, 1.0), [3, -2, 0])
    np.testing.assert_allclose(along(pts[[0, 0]], 0.7), [0, 0, 0])


def test_frame_at_takes_the_last_frame_at_or_before_the_fraction() -> None:
    frames = [Frame(t, State({"x": [t]}), 1, "move") for t in (0.0, 0.5, 2.0, 4.0)]
    assert [frame_at(frames, f).t for f in (0.0, 0.1, 0.125, 0.49, 0.5, 0.99, 1.0)] == [
        0.0, 0.0, 0.5, 0.5, 2.0, 2.0, 4.0]
    flat = [Frame(0.0, State({"x": [i]}), 1, "grasp") for i in range(2)]
    assert frame_at(flat, 0.2) is flat[0] and frame_at(flat, 0.9) is flat[1]


def test_robot_position_text() -> None:
    standing = RobotPosition(3, None, 0.0, 1.5, 2, "greedy", "planning")
    assert standing.markdown() == (
        "Robot: at node 3 · Phase: planning  \nPolicy: greedy · Clock: 1.500 s · Traversed: 2")
    walking = RobotPosition(3, 7, 0.424, 2.0, 4, "dynamic", "executing")
    assert walking.where == "on edge 3 → 7 (42 %)"


# -- the driver on a real session -------------------------------------------------------------


@pytest.mark.parametrize("name", ["conservative", "greedy", "dynamic b", "fixed b"])
def test_driver_walks_as_run_interleaved_does(session: PlanningSession, name: str) -> None:
    """Same scene, seed and modelled iteration time: the same moves at the same times."""
    clock = FakeClock()
    driver = ExecutionDriver(session, clock=clock, iteration_time_s=0.05)
    driver.enable(make_policy(name, 1.2))
    plan_until_done(session)
    assert session.solved and session.iteration == 58
    planning = driver.position()
    assert planning is not None and planning.phase == "executing"
    assert planning.clock_s == pytest.approx(58 * 0.05)
    ticks = run_to_goal(driver, clock)
    final = driver.position()
    assert final is not None and final.phase == "at goal" and final.toward is None
    tree = session.planner.tree
    assert final.at == tree.goal_ids[0]

    expected = run_interleaved(load_scene(GATES), make_policy(name, 1.2), seed=SEED,
                               iteration_time_s=0.05)
    ex = driver.executor
    assert ex is not None
    assert [(m.a, m.b) for m in ex.moves] == [(m.a, m.b) for m in expected.moves]
    np.testing.assert_allclose([m.t for m in ex.moves], [m.t for m in expected.moves],
                               atol=1e-9)
    assert final.clock_s == pytest.approx(expected.planning_s + expected.execution_after_s)
    assert final.traversed == len(expected.moves) and ticks > 1  # it took real time steps
    assert_walk(tree, ex.moves)
    # the clock stops at the goal
    clock.now += 5.0
    assert not driver.tick() and driver.position() == final


def test_greedy_moves_while_planning_and_knows_only_finished_iterations(
    session: PlanningSession,
) -> None:
    driver = ExecutionDriver(session, speed=1.0, iteration_time_s=0.4)
    driver.enable(Greedy())
    session.step(20)
    wait_until(lambda: session.iteration == 20 and not session.running, what="20 iterations")
    pos = driver.position()
    assert pos is not None and pos.phase == "planning"
    assert pos.clock_s == pytest.approx(20 * 0.4)
    assert pos.traversed >= 1 or pos.toward is not None, "greedy never left the root"
    tree = session.planner.tree
    ex = driver.executor
    assert ex is not None
    assert_walk(tree, ex.moves)
    # every node the robot headed for was made before the iteration it set out in
    for m in ex.moves:
        set_out = m.t - ex.edge_duration(m.a, m.b)
        finished = math.floor(set_out / 0.4 + 1e-9)  # iterations finished when it set out
        assert tree[m.b].iteration <= finished, (m, tree[m.b].iteration, finished)


def test_policy_change_keeps_the_robot_and_reset_starts_it_over(
    session: PlanningSession,
) -> None:
    driver = ExecutionDriver(session, iteration_time_s=0.4)
    driver.enable(Greedy())
    session.step(20)
    wait_until(lambda: session.iteration == 20 and not session.running, what="20 iterations")
    before = driver.position()
    assert before is not None and (before.traversed or before.toward is not None)
    driver.set_policy(MinExpectedTraversals(b=None))
    after = driver.position()
    assert after is not None and after.policy == "dynamic"
    assert (after.at, after.toward, after.clock_s) == (before.at, before.toward, before.clock_s)

    session.reset()
    assert driver.position() == RobotPosition(0, None, 0.0, 0.0, 0, "dynamic", "planning")
    assert driver.executor is not None and driver.executor.tree is session.planner.tree
    driver.disable()
    assert driver.position() is None and driver.robot_state() is None
    session.step(3)
    wait_until(lambda: session.iteration == 3 and not session.running, what="3 iterations")
    assert driver.position() is None  # detached: the planner's events no longer move it
    with pytest.raises(ValueError, match="speed must be > 0"):
        driver.set_speed(0.0)


# -- the workbench's markers --------------------------------------------------------------------


def test_markers_follow_the_executor_and_hide_when_off() -> None:
    with Workbench(GATES, port=0, seed=SEED) as bench:
        view = bench.execution
        driver = view.driver
        driver.iteration_time_s = 0.35  # modelled: the walk does not depend on this machine
        view.policy.value = "greedy"
        view.toggle.value = True
        assert driver.enabled and isinstance(driver.policy, Greedy)
        wait_until(lambda: view.status.content.startswith("Robot: at node 0"), what="the text")

        positions: set[tuple[float, ...]] = set()
        on_edge = 0
        for _ in range(6):
            bench.session.step(3)
            wait_until(lambda: not bench.session.running, what="the steps")
            pos = driver.position()
            assert pos is not None
            # the render loop draws this position: its text, the marker, the ghost
            wait_until(lambda p=pos: view.status.content == p.markdown()
                       and view.marker_position is not None
                       and bench.tree_view.size == len(bench.session.planner.tree),
                       what=f"the page to show {pos.where}")
            bench.render.wake()
            time.sleep(0.15)  # one more frame, with the tree drawn
            marker = view.marker_position
            assert marker is not None
            np.testing.assert_allclose(view._marker.position, marker, atol=1e-6)  # the handle
            tree = bench.session.planner.tree
            if pos.toward is None:
                np.testing.assert_allclose(marker, bench.node_position(pos.at), atol=1e-6)
            else:
                on_edge += 1
                down = tree[pos.toward].parent == pos.at
                parent, child = (pos.at, pos.toward) if down else (pos.toward, pos.at)
                pts = bench.tree_view.edge_points(parent, child)
                f = pos.fraction if down else 1.0 - pos.fraction
                np.testing.assert_allclose(marker, along(pts, f), atol=1e-6)
                # the ghost point is part-way along the edge's move (x = wall index)
                ghost = view.ghost.point
                assert ghost is not None and ghost.visible
                x0 = tree[child].state.scalar("wall") - 1.0
                assert ghost.position[0] == pytest.approx(x0 + f, abs=0.06)
            positions.add(tuple(np.round(marker, 6)))
        assert len(positions) >= 3 and on_edge >= 1, (positions, on_edge)
        assert tuple(view._marker.color) == ROBOT_RGB

        view.toggle.value = False
        wait_until(lambda: view.status.content == "Robot: off", what="Robot: off")
        assert not driver.enabled and view.marker_position is None
        assert not view._marker.visible and not view.ghost.frame.visible

        view.policy.value = "fixed b"
        assert driver.policy.name == "b=1.5"
        view.fixed_b.value = 0.5  # a bad b: a notification, the policy in use stays
        assert bench.notices[-1] == "the branching factor b must be >= 1, got 0.5"
        assert driver.policy.name == "b=1.5"
        view.fixed_b.value = 4.0
        assert driver.policy.name == "b=4"

        view.toggle.value = True  # on again: a fresh robot at the root of the tree as it is
        pos = driver.position()
        assert pos is not None and (pos.at, pos.clock_s, pos.traversed) == (0, 0.0, 0)
        assert pos.policy == "b=4"
        wait_until(lambda: view.marker_position is not None and view._marker.visible,
                   what="the marker again")
        np.testing.assert_allclose(view.marker_position, bench.node_position(0), atol=1e-6)
