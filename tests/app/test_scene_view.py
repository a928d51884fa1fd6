"""The scene view and scrub frames without a browser: a viser server on a free port."""

from __future__ import annotations

import io
import time
from collections.abc import Iterator
from pathlib import Path

import numpy as np
import pytest
import trimesh
import viser

from hcsp.core.search import Planner
from hcsp.core.tree import EdgeStatus
from hcsp.domains.gates.geometry import gate_point
from hcsp.domains.manipulation.solution import SPEED, joint_values
from hcsp.domains.manipulation.transforms import invert, pose_to_matrix
from hcsp.domains.manipulation.urdf_models import load_urdf
from hcsp.scene import Scene, load_scene
from hcsp.scene.frames import GATE_STEP, Frame, path_frames
from hcsp_app.scene_view import SAMPLE_SIZE, WALL_LENGTH, SceneView, fresh_in_cells

SCENES = Path(__file__).resolve().parents[2] / "scenes"


@pytest.fixture(scope="module")
def server() -> Iterator[viser.ViserServer]:
    srv = viser.ViserServer(host="127.0.0.1", port=0, verbose=False)
    try:
        yield srv
    finally:
        srv.stop()


@pytest.fixture(scope="module")
def pick() -> Iterator[tuple[Scene, Planner]]:
    """scenes/pick_and_place.yaml planned to its first solution with seed 0."""
    scene = load_scene(SCENES / "pick_and_place.yaml")
    planner = scene.planner(seed=0)
    planner.run(budget=2000, until_solved=True)
    assert planner.tree.solved
    yield scene, planner
    scene.world.close()


@pytest.fixture(scope="module")
def gates() -> tuple[Scene, Planner]:
    scene = load_scene(SCENES / "gates_3.yaml")
    planner = scene.planner(seed=0)
    planner.run(budget=3000, until_solved=True)
    assert planner.tree.solved
    return scene, planner


@pytest.fixture(scope="module")
def pick_frames(pick: tuple[Scene, Planner]) -> list[Frame]:
    scene, planner = pick
    return path_frames(scene, planner.tree, planner.tree.solution())


# -- scrub frames -----------------------------------------------------------------------


def test_pick_frames_run_root_to_goal_through_every_waypoint(pick, pick_frames) -> None:
    scene, planner = pick
    tree, ids = planner.tree, planner.tree.solution()
    assert pick_frames[0].state == tree.root.state and pick_frames[0].node_id == 0
    assert pick_frames[-1].state == tree[ids[-1]].state and tree[ids[-1]].is_goal
    # the first waypoint of an edge is its source state; a virtual step is one frame
    expected = 1 + sum(
        1 if tree[i].trajectory.virtual else len(tree[i].trajectory.waypoints) - 1
        for i in ids[1:]
    )
    assert len(pick_frames) == expected
    q = np.array([list(joint_values(scene.world, f.state).values()) for f in pick_frames])
    steps = np.abs(np.diff(q, axis=0)).max(axis=1)
    assert steps.max() <= 0.05 + 1e-9
    dt = np.diff([f.t for f in pick_frames])
    np.testing.assert_allclose(dt, steps / SPEED, atol=1e-9)
    assert [f.node_id for f in pick_frames] == sorted(f.node_id for f in pick_frames)
    assert pick_frames[0].label == "start"
    assert all(f.label == tree[f.node_id].action_path[-1] for f in pick_frames[1:])


def test_held_glass_moves_with_the_hand(pick, pick_frames) -> None:
    world = pick[0].world
    held = [f for f in pick_frames if "glass" in f.state.attachments]
    free = [f for f in pick_frames if "glass" not in f.state.attachments]
    assert len(held) > 100 and free
    T_tool_glass = [invert(world.T_world_tool(f.state)) @ pose_to_matrix(f.state["glass"])
                    for f in held]
    for T in T_tool_glass[1:]:
        np.testing.assert_allclose(T, T_tool_glass[0], atol=1e-6)
    for f in held[::25]:  # the part is what the world computes for a held object
        np.testing.assert_allclose(f.state["glass"], world.object_pose(f.state, "glass"),
                                   atol=1e-9)
    carried = np.array([f.state["glass"][:3] for f in held])
    assert np.linalg.norm(carried[-1] - carried[0]) > 1.0  # from table_1 to table_2
    before = [f for f in free if f.node_id <= held[0].node_id]
    assert all(np.array_equal(f.state["glass"], before[0].state["glass"]) for f in before)


def test_gate_frames_are_continuous(gates) -> None:
    scene, planner = gates
    tree, ids = planner.tree, planner.tree.solution()
    frames = path_frames(scene, tree, ids)
    assert frames[-1].state == tree[ids[-1]].state
    assert frames[0].node_id == 0 and frames[0].state.scalar("wall") == 0
    xy = np.array([(f.state.scalar("wall"), f.state.scalar("p")) for f in frames])
    assert np.abs(np.diff(xy, axis=0)).max() <= GATE_STEP + 1e-9
    assert len(frames) >= (len(ids) - 1) / GATE_STEP
    assert np.all(np.diff([f.t for f in frames]) > 0)


def test_path_frames_of_a_failed_node_ends_at_its_sample(gates) -> None:
    scene, planner = gates
    tree = planner.tree
    failed = next(n for n in tree if n.failed and "p" in n.state.parts and n.depth > 1)
    frames = path_frames(scene, tree, tree.path_to(failed.id))
    assert frames[-1].state == failed.state and frames[-1].label.endswith("(failed)")
    xy = np.array([(f.state.scalar("wall"), f.state.scalar("p")) for f in frames])
    assert np.abs(np.diff(xy, axis=0)).max() <= GATE_STEP + 1e-9


def test_path_frames_rejects_a_broken_path(gates) -> None:
    scene, planner = gates
    ids = planner.tree.solution()
    with pytest.raises(ValueError, match="not a child"):
        path_frames(scene, planner.tree, [ids[0], ids[2]])
    assert path_frames(scene, planner.tree, []) == []


# -- the scene view ---------------------------------------------------------------------


def test_manipulation_view_shows_states(server, pick, pick_frames) -> None:
    scene, planner = pick
    view = SceneView(server, scene, root="/pick", sample_cell=1e-9)  # every sample drawn
    try:
        lo, hi = view.bounds()
        for table in ("table_1", "table_2"):  # the tables' tops are 1.5 x 1.0 m at 0.625 m
            x, y = scene.world.bodies[table].pose[:2]
            assert np.all(lo <= [x - 0.75, y - 0.5, 0.0])
            assert np.all(hi >= [x + 0.75, y + 0.5, 0.62])
        base_x = server.scene.get_handle_by_name("/pick/robot/visual/base_x_link")
        glass = server.scene.get_handle_by_name("/pick/bodies/glass")
        assert base_x is not None and glass is not None
        for f in pick_frames[::40]:
            view.show_frame(f)
            assert base_x.position[0] == pytest.approx(f.state["base"][0])
            pose = f.state["glass"]
            np.testing.assert_allclose(glass.position, pose[:3], atol=1e-6)
            np.testing.assert_allclose(glass.wxyz, [pose[6], *pose[3:6]], atol=1e-6)
        t0 = time.perf_counter()
        for f in pick_frames[:100]:
            view.show_frame(f)
        assert (time.perf_counter() - t0) / 100 < 0.02  # 20+ per second with room to spare
        view.set_samples(planner.tree)
        points = server.scene.get_handle_by_name("/pick/samples/points")
        failed = server.scene.get_handle_by_name("/pick/samples/failed")
        def bases(failed: bool) -> set[tuple[float, ...]]:  # one dot per distinct base (x, y)
            return {tuple(n.state["base"][:2]) for n in planner.tree.nodes[1:]
                    if (n.status is EdgeStatus.FAILED) == failed}

        assert points is not None and len(points.points) == len(bases(False)) > 1
        assert len(failed.points) == len(bases(True))
        assert server.scene.get_handle_by_name("/pick/samples/solution") is not None
        position, look_at = view.default_camera()
        assert position[2] > look_at[2] and np.all(lo <= look_at) and np.all(look_at <= hi)
    finally:
        view.remove()
    for name in ("/pick", "/pick/robot", "/pick/bodies/glass", "/pick/samples/points",
                 "/pick/ground"):
        assert server.scene.get_handle_by_name(name) is None
    view.show_state(scene.start_state)  # a removed view ignores calls
    view.remove()


def distinct_points(tree, *, failed: bool) -> int:
    """How many distinct gate points (wall, p) the tree's failed or reached samples have."""
    points = (gate_point(n.state) for n in tree.nodes[1:]
              if (n.status is EdgeStatus.FAILED) == failed)
    return len({tuple(p) for p in points if p is not None})


def test_gate_view_draws_walls_points_and_samples(server, gates) -> None:
    scene, planner = gates
    tree = planner.tree
    view = SceneView(server, scene, root="/gates", sample_cell=1e-9)  # every sample drawn
    try:
        lo, hi = view.bounds()
        np.testing.assert_allclose(lo[:2], [0, 0])
        np.testing.assert_allclose(hi[:2], [scene.world.n_walls, WALL_LENGTH])
        for name in ("walls", "openings", "start", "ground"):
            assert server.scene.get_handle_by_name(f"/gates/{name}") is not None
        point = server.scene.get_handle_by_name("/gates/point")
        assert point is not None and not point.visible  # the start set has no point
        frames = path_frames(scene, tree, tree.solution())
        view.show_frame(frames[len(frames) // 2])
        s = frames[len(frames) // 2].state
        assert point.visible
        np.testing.assert_allclose(point.position[:2], [s.scalar("wall"),
                                                        s.scalar("p") * WALL_LENGTH], atol=1e-6)
        view.set_samples(tree)
        cloud = server.scene.get_handle_by_name("/gates/samples/points")
        red = server.scene.get_handle_by_name("/gates/samples/failed")
        assert tree.failed_count > 0
        assert tree.failed_count > 0
        assert cloud is not None and len(cloud.points) == distinct_points(tree, failed=False)
        assert len(red.points) == distinct_points(tree, failed=True)
        assert np.all(red.colors == [214, 39, 40]) and np.all(cloud.colors != [214, 39, 40])
        solution = server.scene.get_handle_by_name("/gates/samples/solution")
        assert solution is not None and len(solution.points) == len(tree.solution()) - 1
        # the tree grows: only the new nodes are added; another tree starts over
        planner.run(budget=20, until_solved=False)
        view.set_samples(tree)
        assert len(cloud.points) == distinct_points(tree, failed=False)
        assert len(red.points) == distinct_points(tree, failed=True)
        fresh = scene.planner(seed=1)
        fresh.run(budget=5, until_solved=False)
        view.set_samples(fresh.tree)
        assert len(cloud.points) == distinct_points(fresh.tree, failed=False)
    finally:
        view.remove()
    assert server.scene.get_handle_by_name("/gates") is None
    assert server.scene.get_handle_by_name("/gates/samples/points") is None


def test_fresh_in_cells_keeps_one_point_per_cell_near_every_point() -> None:
    rng = np.random.default_rng(0)
    cell = 0.02
    occupied: set[tuple[int, ...]] = set()
    drawn = np.zeros((0, 3))
    for _ in range(5):  # batches arrive as the tree grows
        batch = rng.uniform(-0.3, 0.3, size=(400, 3)) * [1, 1, 0.05]
        keep = fresh_in_cells(batch, occupied, cell)
        drawn = np.concatenate([drawn, batch[keep]])
        gaps = np.linalg.norm(batch[:, None, :] - drawn[None, :, :], axis=2).min(axis=1)
        assert gaps.max() <= cell * np.sqrt(3)  # each left-out point is near a drawn one
    cells = np.floor(drawn / cell).astype(np.int64)
    assert len(np.unique(cells, axis=0)) == len(drawn) == len(occupied)  # one per cell
    assert len(drawn) < 2000
    assert len(fresh_in_cells(drawn, occupied, cell)) == 0  # nothing drawn twice
    assert len(fresh_in_cells(np.zeros((0, 3)), occupied, cell)) == 0


def test_world_samples_are_thinned_by_default(server, gates) -> None:
    scene, planner = gates
    every = SceneView(server, scene, root="/every", sample_cell=1e-9)
    thin = SceneView(server, scene, root="/thin")
    try:
        for view in (every, thin):
            view.set_samples(planner.tree)
        for layer in ("points", "failed"):
            full = server.scene.get_handle_by_name(f"/every/samples/{layer}").points
            few = server.scene.get_handle_by_name(f"/thin/samples/{layer}").points
            assert 0 < len(few) <= len(full)
            gaps = np.linalg.norm(full[:, None, :] - few[None, :, :], axis=2).min(axis=1)
            assert gaps.max() <= SAMPLE_SIZE / 2 * np.sqrt(3) + 1e-6
    finally:
        every.remove()
        thin.remove()


def test_load_urdf_scales_the_whole_model(pick) -> None:
    table = pick[0].world.bodies["table_1"].urdf
    one = load_urdf(table).scene.bounds
    two = load_urdf(table, scale=2.0).scene.bounds
    np.testing.assert_allclose(two, 2 * one, atol=1e-6)
    np.testing.assert_allclose(one, [[-0.75, -0.5, 0.0], [0.75, 0.5, 0.625]], atol=1e-6)


@pytest.mark.slow
def test_a_fixed_base_robot_with_mimic_fingers_is_drawn(server) -> None:
    """The xArm 6 scene: its links are drawn, its fingers close with the drive (the
    followers through their URDF mimic tags), samples sit at the tool's x, y."""
    scene = load_scene(SCENES / "pick_and_place_xarm.yaml")
    planner = scene.planner(seed=0)
    planner.run(budget=200, until_solved=True)
    assert planner.tree.solved
    view = SceneView(server, scene, root="/xarm")
    try:
        chain = "world/link_base/link1/link2/link3/link4/link5/link6/xarm_gripper_base_link"
        finger = server.scene.get_handle_by_name(
            f"/xarm/robot/visual/{chain}/left_outer_knuckle/left_finger")
        assert finger is not None
        start = scene.start_state
        view.show_state(start)
        open_wxyz = np.array(finger.wxyz)
        view.show_state(start.with_parts(gripper=np.array([0.85])))
        # the finger's frame turns by its mimic joint's 0.85 rad about its axis
        turned = 2 * np.arccos(min(1.0, abs(float(np.dot(open_wxyz, finger.wxyz)))))
        assert turned == pytest.approx(0.85, abs=1e-3)
        view.set_samples(planner.tree)
        points = server.scene.get_handle_by_name("/xarm/samples/points")
        tool_xy = [scene.world.T_world_tool(planner.tree[i].state)[:2, 3]
                   for i in planner.tree.solution()[1:]]
        for xy in tool_xy:
            assert np.min(np.linalg.norm(points.points[:, :2] - xy, axis=1)) < 1e-4
    finally:
        view.remove()
        scene.world.close()


def test_primitive_and_mesh_bodies_are_drawn(server) -> None:
    """scenes/pick_and_place_primitives.yaml: box tables, a cylinder, two meshes."""
    scene = load_scene(SCENES / "pick_and_place_primitives.yaml")
    view = SceneView(server, scene, root="/prims")
    try:
        lo, hi = view.bounds()
        for table in ("table_1", "table_2"):  # 1.5 x 1.0 m boxes, 0.625 m high
            x, y = scene.world.bodies[table].pose[:2]
            assert np.all(lo <= [x - 0.75, y - 0.5, 0.0])
            assert np.all(hi >= [x + 0.75, y + 0.5, 0.62])
        for name, spec in scene.world.bodies.items():
            mesh = server.scene.get_handle_by_name(f"/prims/bodies/{name}/visual/geometry_0")
            assert mesh is not None, name
            glb = trimesh.load(io.BytesIO(mesh.glb_data), file_type="glb", force="mesh")
            assert len(glb.faces) > 0
            visual = glb.visual
            colour = (visual.to_color() if visual.kind == "texture" else visual).vertex_colors[0]
            np.testing.assert_allclose(colour, np.array(spec.shape.rgba) * 255, atol=1.5)
        glass = server.scene.get_handle_by_name("/prims/bodies/glass")
        np.testing.assert_allclose(glass.position, [0.5, 0.25, 0.626], atol=1e-9)
    finally:
        view.remove()
        scene.world.close()
