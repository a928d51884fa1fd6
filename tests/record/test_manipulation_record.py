"""A pick-and-place run recorded, read back, re-checked; its 3-D scene is in the file."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

from tests.cli_runner import REPO, run_hcsp

pytestmark = pytest.mark.slow


@pytest.fixture(scope="module")
def pick_run(tmp_path_factory) -> Path:
    path = tmp_path_factory.mktemp("pick") / "pick.rrd"
    proc = run_hcsp("plan", REPO / "scenes" / "pick_and_place.yaml", "--seed", "1",
                    "--record", path)
    assert proc.returncode == 0, proc.stderr
    return path


def test_replay_check_is_identical(pick_run: Path) -> None:
    proc = run_hcsp("replay", pick_run, "--check")
    assert proc.returncode == 0, proc.stdout + proc.stderr
    assert "solved      yes, 9 steps" in proc.stdout
    assert "identical: re-planned" in proc.stdout


def test_rerun_verifies_it(pick_run: Path) -> None:
    rerun = Path(sys.executable).with_name("rerun")
    proc = subprocess.run([str(rerun), "rrd", "verify", str(pick_run)], capture_output=True,
                          text=True, env={**os.environ, "RERUN_ANALYTICS": "false"},
                          timeout=120)
    assert proc.returncode == 0, proc.stdout + proc.stderr


def test_the_robot_moves_in_the_recorded_scene(pick_run: Path) -> None:
    """Meshes are static children of their links; each reached node and each solution
    frame moves the links."""
    import pyarrow as pa
    import rerun.chunk as rrc

    from hcsp.record import load_run

    run = load_run(pick_run)
    reached = [r for r in run.nodes if r.status == "succeeded"]
    meshes, moves = set(), {}
    hand = None
    for chunk in rrc.RrdReader(pick_run).stream():
        entity = chunk.entity_path.lstrip("/")
        if not entity.startswith("world/robot/"):
            continue
        batch = chunk.to_record_batch()
        names = batch.schema.names
        if chunk.is_static and any(n.startswith("Mesh3D:vertex_positions") for n in names):
            meshes.add(entity)
        if "Transform3D:translation" in names and not chunk.is_static:
            timeline = "iteration" if "iteration" in names else "solution_time"
            moves.setdefault((entity, timeline), 0)
            moves[(entity, timeline)] += batch.num_rows
            if "hand" in entity and timeline == "solution_time":
                hand = pa.concat_arrays([batch.column("Transform3D:translation")])
    assert len(meshes) >= 10  # base, arm links, hand, fingers
    links = {mesh.rpartition("/")[0] for mesh in meshes}
    assert len(links) >= 10 and all(link.count("/") == 2 for link in links)
    assert {entity for entity, _ in moves} == links  # only links move, each with its meshes
    for link in links:
        assert moves.get((link, "iteration"), 0) == len(reached)
        assert moves.get((link, "solution_time"), 0) > 20
    assert hand is not None
    xs = [row[0][0] for row in hand.to_pylist()]
    assert max(xs) - min(xs) > 1.0  # the hand travelled with the base


def test_recorded_link_poses_are_the_robot_forward_kinematics(pick_run: Path) -> None:
    """Translation and rotation (a quaternion) of the hand link at each reached node,
    composed with a hand mesh's static pose in it, equal yourdfpy's forward kinematics of
    that mesh at that node's state."""
    import numpy as np
    import rerun.chunk as rrc

    from hcsp.domains.manipulation.solution import joint_values
    from hcsp.domains.manipulation.transforms import quat_to_matrix
    from hcsp.domains.manipulation.urdf_models import load_urdf
    from hcsp.record import load_run
    from hcsp.scene import load_scene

    run = load_run(pick_run)
    scene = load_scene(REPO / "scenes" / "pick_and_place.yaml")
    urdf = load_urdf(scene.world.robot.urdf_path, max_texture_px=16)
    names = list(urdf.actuated_joint_names)
    node = next(n for n in urdf.scene.graph.nodes_geometry if n.startswith("hand"))
    entity = f"world/robot/{urdf.scene.graph.transforms.parents[node]}"
    rows, T_link_mesh = [], None
    for chunk in rrc.RrdReader(pick_run).stream():
        batch = chunk.to_record_batch()
        if chunk.entity_path.lstrip("/") == f"{entity}/{node}" and chunk.is_static and (
                "Transform3D:mat3x3" in batch.schema.names):
            T_link_mesh = np.eye(4)
            T_link_mesh[:3, 3] = batch.column("Transform3D:translation").to_pylist()[0][0]
            # rerun's Mat3x3 is column-major
            T_link_mesh[:3, :3] = np.reshape(
                batch.column("Transform3D:mat3x3").to_pylist()[0][0], (3, 3)).T
        if chunk.entity_path.lstrip("/") != entity or chunk.is_static:
            continue
        if "iteration" not in batch.schema.names:
            continue
        for it, t, m in zip(batch.column("iteration").to_pylist(),
                            batch.column("Transform3D:translation").to_pylist(),
                            batch.column("Transform3D:quaternion").to_pylist(), strict=True):
            rows.append((it, np.array(t[0]), quat_to_matrix(m[0])))
    reached = {r.iteration: r for r in run.nodes if r.status == "succeeded"}
    assert len(rows) == len(reached) and T_link_mesh is not None
    for it, t, R in rows:
        values = joint_values(scene.world, reached[it].state())
        urdf.update_cfg(np.array([values.get(n, 0.0) for n in names]))
        T = urdf.scene.graph.get(node)[0]
        T_world_link = np.eye(4)
        T_world_link[:3, :3], T_world_link[:3, 3] = R, t
        T_recorded = T_world_link @ T_link_mesh
        np.testing.assert_allclose(T_recorded[:3, 3], T[:3, 3], atol=1e-5)
        np.testing.assert_allclose(T_recorded[:3, :3], T[:3, :3], atol=1e-5)


def test_batched_joint_values_are_joint_values(pick_run: Path) -> None:
    """The world logger's joint values of many states at once are, bit for bit, those
    of each state on its own (reached nodes and the solution's frames)."""
    import numpy as np

    from hcsp.domains.manipulation.solution import joint_value_columns, joint_values
    from hcsp.record import load_run
    from hcsp.scene import load_scene
    from hcsp.scene.frames import path_frames

    run = load_run(pick_run)
    scene = load_scene(REPO / "scenes" / "pick_and_place.yaml")
    tree = run.tree_at()
    states = [r.state() for r in run.nodes]
    states += [f.state for f in path_frames(scene, tree, list(run.result["solution"]))]
    columns = joint_value_columns(scene.world, states)
    for k, state in enumerate(states):
        one = joint_values(scene.world, state)
        assert list(one) == list(columns)
        assert all(np.float64(v).tobytes() == columns[name][k].tobytes()
                   for name, v in one.items())


@pytest.mark.slow
def test_another_robot_is_recorded_and_replays_identically(tmp_path: Path) -> None:
    """The fixed-base xArm 6: its own links are the recorded meshes; the check re-plans
    node for node."""
    import rerun.chunk as rrc

    path = tmp_path / "xarm.rrd"
    proc = run_hcsp("plan", REPO / "scenes" / "pick_and_place_xarm.yaml", "--seed", "2",
                    "--record", path)
    assert proc.returncode == 0, proc.stderr
    check = run_hcsp("replay", path, "--check")
    assert check.returncode == 0 and "identical: re-planned" in check.stdout, check.stdout
    meshes = set()
    for chunk in rrc.RrdReader(path).stream():
        entity = chunk.entity_path.lstrip("/")
        names = chunk.to_record_batch().schema.names
        if entity.startswith("world/robot/") and any(
                n.startswith("Mesh3D:vertex_positions") for n in names):
            meshes.add(entity)
    assert any("link6" in m for m in meshes) and any("finger" in m for m in meshes), meshes
    assert not any("panda" in m for m in meshes)


def test_primitive_and_mesh_bodies_are_recorded_in_their_colours(tmp_path: Path) -> None:
    """scenes/pick_and_place_primitives.yaml: every body's static mesh, coloured."""
    import rerun.chunk as rrc

    path = tmp_path / "primitives.rrd"
    proc = run_hcsp("plan", REPO / "scenes" / "pick_and_place_primitives.yaml", "--seed", "0",
                    "--record", path)
    assert proc.returncode == 0, proc.stderr
    colours: dict[str, int] = {}
    for chunk in rrc.RrdReader(path).stream():
        entity = chunk.entity_path.lstrip("/")
        batch = chunk.to_record_batch()
        if entity.startswith("world/bodies/") and chunk.is_static and (
                "Mesh3D:vertex_colors" in batch.schema.names):
            body = entity.split("/")[2]
            colours[body] = batch.column("Mesh3D:vertex_colors").to_pylist()[0][0]
    assert sorted(colours) == ["bin", "glass", "plate", "table_1", "table_2"]
    rgba = {name: tuple(c >> s & 0xFF for s in (24, 16, 8, 0)) for name, c in colours.items()}
    def near(got: tuple[int, ...], want: tuple[float, ...]) -> bool:
        return all(abs(g - 255 * w) <= 1 for g, w in zip(got, want, strict=True))

    assert near(rgba["table_1"], (0.62, 0.45, 0.30, 1.0))
    assert near(rgba["glass"][:3], (0.70, 0.85, 0.95))
    assert near(rgba["bin"], (0.30, 0.45, 0.65, 1.0))
    assert near(rgba["plate"], (0.95, 0.95, 0.92, 1.0))
