"""The workbench without a browser: tree layout, colours, picking, inspector text, bad input.

Fast and deterministic: hand-made trees for the geometry and the markdown, and
in-process workbenches on free ports (gates_3, ~0.3 s each) for the rest.
"""

from __future__ import annotations

import argparse
import threading
import time
from collections.abc import Iterator
from pathlib import Path

import numpy as np
import pytest

from hcsp.cli import UserError
from hcsp.core.policy import Candidate, Policy, Selection
from hcsp.core.state import Attachment, State
from hcsp.core.trajectory import Trajectory
from hcsp.core.tree import EdgeStatus, TrajectoryTree
from hcsp_app.inspector import node_markdown, selection_markdown
from hcsp_app.serving import serve_command as serve
from hcsp_app.tree_layout import FAILED, Edges, Panel, TreeArrays, pick_nearest, project_to_screen
from hcsp_app.tree_layout import tidy_layout as layout_of
from hcsp_app.tree_view import (
    LAYER_COLORS,
    SOLUTION_COLOR,
    STATUS_COLORS,
    TreeView,
    assign_layers,
    node_colors,
    thinned,
)
from hcsp_app.workbench import Workbench

SCENES = Path(__file__).resolve().parents[2] / "scenes"
GATES = SCENES / "gates_3.yaml"

OK, BAD, WAIT = EdgeStatus.SUCCEEDED, EdgeStatus.FAILED, EdgeStatus.PENDING


def small_tree() -> TrajectoryTree:
    """0 ─┬─ 1 ─┬─ 3 (goal)          leaves in depth-first order: 3, 4, 5, 2
          │     ├─ 4 (failed)
          │     └─ 5 (pending)
          └─ 2 (failed)
    """
    tree = TrajectoryTree(State({"x": [0.0]}), options=(), is_goal=False)
    tree.add_child(0, state=State({"x": [1.0]}), status=OK, action_path=("root", "move"),
                   trajectory=Trajectory("x", [[0.0], [1.0]], duration_s=1.0), iteration=1)
    tree.add_child(0, state=State({"x": [-1.0]}), status=BAD, action_path=("root", "move"),
                   reason="x=-1 hits the wall", iteration=2)
    tree.add_child(1, state=State({"x": [2.0]}, {"At(goal)"}), status=OK, is_goal=True,
                   action_path=("root", "move"), iteration=3)
    tree.add_child(1, state=State({"x": [1.5]}), status=BAD, action_path=("root", "move"),
                   reason="blocked", iteration=4)
    tree.add_child(1, state=State({"x": [1.2]}), status=WAIT, action_path=("root", "move"),
                   iteration=5)
    return tree


def snapshot(tree: TrajectoryTree):
    arrays = TreeArrays()
    arrays.sync(tree)
    return arrays.snapshot()


# -- layout --------------------------------------------------------------------------------


def test_tidy_layout_puts_leaves_in_depth_first_slots_and_parents_over_them() -> None:
    snap = snapshot(small_tree())
    lay = layout_of(snap.parent, snap.depth)
    assert lay.leaves == 4 and lay.max_depth == 2
    assert list(lay.depth) == [0, 1, 1, 2, 2, 2]
    # leaves 3, 4, 5, 2 take slots 0..3 (centres 0.5 .. 3.5); parents centre over their leaves
    np.testing.assert_allclose(lay.order[[3, 4, 5, 2]], [0.5, 1.5, 2.5, 3.5])
    np.testing.assert_allclose(lay.order[1], 1.5)  # leaves 0..3 of node 1
    np.testing.assert_allclose(lay.order[0], 2.0)


def test_tree_arrays_copy_only_new_nodes_and_restart_on_a_new_tree() -> None:
    tree = small_tree()
    arrays = TreeArrays(capacity=2)
    assert arrays.sync(tree) and arrays.n == 6
    assert not arrays.sync(tree)
    tree.add_child(3, state=State({"x": [3.0]}), status=OK)
    assert arrays.sync(tree) and arrays.n == 7
    snap = arrays.snapshot()
    assert list(snap.parent) == [-1, 0, 0, 1, 1, 1, 3]
    assert list(snap.status == FAILED) == [False, False, True, False, True, False, False]
    arrays.sync(small_tree())
    assert arrays.n == 6


def test_layout_of_10000_nodes_is_fast() -> None:
    rng = np.random.default_rng(0)
    n = 10_000
    parent = np.r_[-1, [rng.integers(0, i) for i in range(1, n)]]
    depth = np.zeros(n, dtype=np.int64)
    for i in range(1, n):
        depth[i] = depth[parent[i]] + 1
    panel = Panel.beside(np.zeros(3), np.ones(3))
    t0 = time.perf_counter()
    for _ in range(5):
        lay = layout_of(parent, depth)
        Edges.of(lay, parent, panel)
    per_frame = (time.perf_counter() - t0) / 5
    assert lay.leaves == n - len(set(parent[1:].tolist()))
    assert per_frame < 0.05, per_frame


# -- colours and edges ---------------------------------------------------------------------


def test_colours_by_status_and_the_solution_path_in_green() -> None:
    tree = small_tree()
    snap = snapshot(tree)
    colors = node_colors(snap, tree.solution())
    assert tree.solution() == [0, 1, 3]
    for i in (0, 1, 3):
        assert tuple(colors[i]) == tuple(SOLUTION_COLOR)
    assert tuple(colors[2]) == tuple(colors[4]) == tuple(STATUS_COLORS[FAILED])  # red
    assert tuple(colors[5]) == tuple(STATUS_COLORS[2])  # pending grey
    unsolved = node_colors(snap, ())
    assert tuple(unsolved[1]) == tuple(STATUS_COLORS[0])  # succeeded dark grey
    assert tuple(unsolved[3]) == tuple(SOLUTION_COLOR)  # a goal stays green
    shaded = assign_layers(snap, (), np.array([0.0, 0.99, 0.5, 0.5, 0.2, np.nan]))
    assert shaded[2] == shaded[4] == FAILED and shaded[5] == 2  # failed stay red, no value: grey
    assert tuple(LAYER_COLORS[shaded[0]]) != tuple(LAYER_COLORS[shaded[1]])


def test_edges_have_a_bar_per_parent_and_a_connector_per_node() -> None:
    tree = small_tree()
    snap = snapshot(tree)
    lay = layout_of(snap.parent, snap.depth)
    panel = Panel.beside(np.zeros(3), np.ones(3))
    edges = Edges.of(lay, snap.parent, panel)
    pos = panel.positions(lay)
    assert edges.bars.shape == (2, 2, 3)  # parents 0 and 1
    conn = edges.connectors(np.arange(6))
    assert conn.shape == (6, 2, 3)  # the root's stem and one per child
    # each child's connector ends at it (a leaf) or at its bar (a parent: node 1)
    np.testing.assert_allclose(conn[2:, 1], pos[2:])
    down = lambda p: (p - panel.origin) @ panel.down  # noqa: E731
    np.testing.assert_allclose(down(edges.tops[[3, 4, 5]]), down(edges.bars[1, 0]))  # on bar 1
    assert down(edges.bars[1, 0]) < down(pos[3])  # the bar is above its children
    path = edges.path(tree.solution())
    assert path.shape == (6, 2, 3)  # three pieces per edge
    np.testing.assert_allclose(path[0, 0], pos[0])
    np.testing.assert_allclose(path[-1, 1], pos[3])
    np.testing.assert_allclose(path[1:, 0], path[:-1, 1])  # one connected polyline


def test_thinned_keeps_one_node_per_group_and_cell_near_every_node() -> None:
    rng = np.random.default_rng(1)
    across, down = rng.uniform(0, 1, 5000), rng.uniform(0, 0.3, 5000)
    group = rng.integers(0, 3, 5000)
    cell = 0.01
    keep = thinned(across, down, group, cell)
    assert 0 < keep.sum() < len(keep)
    for g in range(3):
        kept = np.stack([across[keep & (group == g)], down[keep & (group == g)]], axis=1)
        every = np.stack([across[group == g], down[group == g]], axis=1)
        gaps = np.linalg.norm(every[:, None] - kept[None], axis=2).min(axis=1)
        assert gaps.max() <= cell * np.sqrt(2)  # a dropped node is near a drawn one of its group
        cells = np.floor(kept / cell).astype(int)
        assert len(np.unique(cells, axis=0)) == len(kept)  # one per cell
    spread = thinned(np.arange(50) * 1.0, np.zeros(50), np.zeros(50, dtype=int), 0.5)
    assert spread.all()  # nodes a cell apart are all drawn


def test_a_big_tree_draws_fewer_points_and_picks_every_node() -> None:
    import viser

    from hcsp.scene import load_scene

    planner = load_scene(GATES).planner(seed=0)
    planner.run(budget=4000, until_solved=False)  # > 2,500 leaves: points overlap
    snap = snapshot(planner.tree)
    server = viser.ViserServer(host="127.0.0.1", port=0, verbose=False)

    def drawn(root: str) -> int:
        handles = (server.scene.get_handle_by_name(f"{root}/nodes_{i}")
                   for i in range(len(LAYER_COLORS)))
        return sum(len(h.points) for h in handles if h is not None and h.visible)

    try:
        full = TreeView(server, root="/full", thin_above=10**9)
        thin = TreeView(server, root="/thin", thin_above=50)
        for view in (full, thin):
            assert view.update(snap)
        assert drawn("/full") == len(snap) > 3000
        assert 0 < drawn("/thin") < len(snap)
        direction = np.array([0.0, 1.0, 0.0])
        for node in range(0, len(snap), 7):  # picking still sees the nodes left undrawn
            at = thin.node_position(node)
            assert thin.pick(at - 5.0 * direction, direction) is not None
            np.testing.assert_allclose(at, full.node_position(node))
    finally:
        server.stop()


# -- picking and projection ----------------------------------------------------------------


def test_a_ray_through_a_node_picks_it_and_a_ray_past_all_picks_none() -> None:
    snap = snapshot(small_tree())
    panel = Panel.beside(np.zeros(3), np.ones(3))
    pos = panel.positions(layout_of(snap.parent, snap.depth))
    eye = pos.mean(axis=0) + np.array([0.3, -5.0, 1.0])
    for i in range(len(pos)):
        assert pick_nearest(pos, eye, pos[i] - eye) == i
        slightly_off = pos[i] + 0.01 * panel.right - eye
        assert pick_nearest(pos, eye, slightly_off) == i
    assert pick_nearest(pos, eye, np.array([0.0, 0.0, 1.0])) is None
    assert pick_nearest(pos, eye, eye - pos[0]) is None  # behind the eye


def test_projection_matches_the_camera_convention() -> None:
    # camera at the origin looking along +y, +z up: OpenCV axes x right, y down, z forward
    R = np.array([[1.0, 0, 0], [0, 0, 1], [0, -1, 0]])  # columns: camera x, y, z in the world
    w = np.sqrt(1 + np.trace(R)) / 2
    wxyz = np.array([w, (R[2, 1] - R[1, 2]) / (4 * w), (R[0, 2] - R[2, 0]) / (4 * w),
                     (R[1, 0] - R[0, 1]) / (4 * w)])
    kw = dict(position=np.zeros(3), wxyz=wxyz, fov=np.pi / 2, width=800, height=600)
    assert project_to_screen(np.array([0.0, 5.0, 0.0]), **kw) == pytest.approx((400, 300))
    x, y = project_to_screen(np.array([1.0, 5.0, 1.0]), **kw)
    assert x > 400 and y < 300  # right and up on the screen
    assert x == pytest.approx(400 + 300 / 5)  # focal length = 300 px at 90° over 600 px
    assert project_to_screen(np.array([0.0, -5.0, 0.0]), **kw) is None  # behind
    assert project_to_screen(np.array([50.0, 5.0, 0.0]), **kw) is None  # off the canvas


# -- inspector -----------------------------------------------------------------------------


class _StatsPolicy(Policy):
    name = "stub"

    def select(self, tree: TrajectoryTree, iteration: int) -> Selection | None:
        return None

    def node_stats(self, node_id: int) -> dict[str, float]:
        return {"mu": 0.25, "sigma": 0.125, "visits": 3.0}


def test_inspector_markdown_shows_the_node_its_edge_state_and_statistics() -> None:
    tree = small_tree()
    held = State({"x": [2.0], "glass": [0.5, 0.25, 0.6, 0, 0, 0, 1]}, {"On(glass,table)"},
                 {"glass": Attachment("glass", "hand", np.eye(4))})
    tree.add_child(3, state=held, status=OK, action_path=("root", "pick", "grasp"),
                   trajectory=Trajectory.virtual_step("grasp"), planning_time_s=0.0125)
    text = node_markdown(tree, _StatsPolicy(), 6, solution=tree.solution(), objects=("glass",))
    for expected in ("### Node 6", "| depth | 3 |", "| status | succeeded |",
                     "`root` › `pick` › `grasp`", "| created at iteration | 0 |",
                     "virtual step", "12.5 ms", "`glass`", "xyz (0.500, 0.250, 0.600) m",
                     "`On(glass,table)`", "`glass` by `hand`", "| μ | 0.25 |",
                     "| σ | 0.125 |", "| visits | 3 |"):
        assert expected in text, (expected, text)
    failed = node_markdown(tree, _StatsPolicy(), 4)
    assert "| status | failed |" in failed and "failed — blocked" in failed
    goal = node_markdown(tree, _StatsPolicy(), 3, solution=tree.solution())
    assert "### Node 3 (goal, on the solution)" in goal
    assert "No node 99" in node_markdown(tree, _StatsPolicy(), 99)
    # the words the status text owns never appear with a colon
    for word in ("Iteration:", "Nodes:", "Failed:", "Solved:", "Updates:"):
        assert word not in text + failed + goal


def test_selection_markdown_groups_candidates_by_level_and_marks_the_chosen() -> None:
    tree = small_tree()
    weights = dict(alpha=1.5, beta=2.5, mu=0.375, sigma=0.2, score=0.9, prior=0.5, children=2)
    sel = Selection(1, "bayes-ucb2", (
        Candidate(1, weights, chosen=True),
        Candidate(0, {**weights, "score": 0.7}),
        Candidate(3, {**weights, "score": 0.1}),
    ))
    text = selection_markdown(tree, sel, iteration=7, policy_name="mcts")
    assert "chose node **1**" in text
    assert text.index("**Level 0**") < text.index("**Level 1**") < text.index("**Level 2**")
    assert "| α | β | μ | σ | Bayes-UCT2 |" in text
    assert "| ▶ **1** | 1.5 | 2.5 | 0.375 | 0.2 | 0.9 |" in text
    assert "| 0 | 1.5 | 2.5 |" in text
    other = selection_markdown(tree, Selection(0, "1/(1+selected)", (
        Candidate(0, {"probability": 0.5, "times_selected": 1.0}, chosen=True),)), iteration=2)
    assert "probability" in other and "times selected" in other
    assert "Step" in selection_markdown(tree, None, iteration=0)


# -- the workbench -------------------------------------------------------------------------


def _wait(check, timeout: float = 5.0) -> None:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if check():
            return
        time.sleep(0.01)
    raise AssertionError("timed out")


@pytest.fixture(scope="module")
def bench() -> Iterator[Workbench]:
    with Workbench(GATES, port=0, seed=7) as wb:
        yield wb


def test_workbench_starts_on_a_free_port_and_redraws_after_a_step(bench: Workbench) -> None:
    assert bench.url == f"http://127.0.0.1:{bench.port}" and bench.port > 0
    before = bench.render.updates
    bench.session.step(3)
    _wait(lambda: "Iteration: 3 " in bench.controls.status.content)
    status = bench.controls.status.content
    assert "Nodes: 4" in status and "Solved: no" in status and "State: paused" in status
    assert bench.render.updates > before and f"Updates: {bench.render.updates}" in status
    _wait(lambda: bench.tree_view.size == 4)
    assert "### Node 3" in bench.inspector_text()  # the newest node
    assert "Level 0" in bench.candidates.content
    bench.select_node(1)
    _wait(lambda: "### Node 1" in bench.inspector_text())
    assert bench.selected == 1
    np.testing.assert_allclose(bench.node_position(1), bench.tree_view.node_position(1))
    with pytest.raises(ValueError, match="no node 99"):
        bench.select_node(99)
    assert bench.node_screen_position(12345, 0) is None  # no such client


@pytest.mark.parametrize(
    ("change", "words"),
    [({"budget": -5}, "budget"), ({"budget": 0}, "budget"), ({"seed": -1}, "seed"),
     ({"strategy": "best"}, "strategy"), ({"seed": 1.5}, "seed")],
)
def test_bad_input_notifies_and_keeps_the_session(
    bench: Workbench, change: dict, words: str
) -> None:
    settings, planner = bench.session.settings, bench.session.planner
    error = bench.apply_settings(**change)
    assert error is not None and words in error and "\n" not in error
    assert bench.notices[-1] == error
    assert bench.session.settings == settings and bench.session.planner is planner
    assert bench.controls.budget.value == settings.budget
    assert bench.controls.seed.value == settings.seed


def test_a_broken_scene_file_notifies_and_keeps_the_session(
    bench: Workbench, tmp_path: Path
) -> None:
    broken = tmp_path / "broken.yaml"
    broken.write_text(GATES.read_text().replace("type: gate_move", "type: gate_jump"))
    scene = bench.session.scene
    error = bench.apply_settings(scene=broken)
    assert error is not None and "broken.yaml" in error and "gate_jump" in error
    assert bench.session.scene is scene
    assert bench.controls.scene.value == "gates_3.yaml"


def test_good_settings_reset_the_session(bench: Workbench) -> None:
    assert bench.apply_settings(strategy="random", seed=3, budget=50) is None
    s = bench.session.settings
    assert (s.strategy, s.seed, s.budget) == ("random", 3, 50)
    assert bench.session.iteration == 0 and bench.selected is None
    assert bench.controls.strategy.value == "random" and bench.controls.budget.value == 50


def test_closing_stops_every_thread() -> None:
    before = {t.name for t in threading.enumerate()}
    wb = Workbench(GATES, port=0)
    wb.session.run()
    time.sleep(0.2)
    wb.close()
    wb.close()  # twice is harmless
    assert not wb.render.alive and not wb.session._worker.is_alive()
    leftover = {t.name for t in threading.enumerate()} - before
    assert not {n for n in leftover if n.startswith("hcsp")}, leftover


def _args(**kw) -> argparse.Namespace:
    base = dict(scene=GATES, host="127.0.0.1", port=0, seed=None, strategy=None, scenes=None)
    return argparse.Namespace(**{**base, **kw})


def test_serve_turns_a_bad_scene_or_a_busy_port_into_one_line_errors(
    bench: Workbench, tmp_path: Path
) -> None:
    missing = tmp_path / "nope.yaml"
    with pytest.raises(UserError, match=r"nope\.yaml"):
        serve(_args(scene=missing))
    with pytest.raises(UserError, match=f"{bench.port}.*in use"):
        serve(_args(port=bench.port))


def test_the_session_tells_its_listener_of_every_change() -> None:
    from hcsp_app.session import PlanningSession

    calls: list[int] = []
    session = PlanningSession(GATES, seed=7, budget=5)
    session.on_change = lambda: calls.append(session.version)
    try:
        v = session.version
        session.run()
        _wait(lambda: not session.running)  # the budget of 5 is spent
        assert session.iteration == 5 and session.done
        assert session.version > v + 5  # run, five steps, and the stop
        assert calls == sorted(calls) and calls[-1] == session.version
        n = len(calls)
        session.pause()  # already paused: no change
        assert len(calls) == n
        session.reset(budget=10)
        assert len(calls) == n + 1 and session.iteration == 0
        session.step(2)
        _wait(lambda: session.iteration == 2 and not session.running)
        assert len(calls) >= n + 3
    finally:
        session.close()
