"""Primitive and mesh bodies: their generated URDFs and collision meshes in pybullet,
their colours through yourdfpy (the workbench's and the recorder's loader), mesh lookup."""

from __future__ import annotations

import math
import os
from collections.abc import Iterator
from pathlib import Path

import numpy as np
import pytest
import trimesh

from hcsp.domains.manipulation.assets import ASSETS_DIR, REPO_ROOT
from hcsp.domains.manipulation.bodies import DEFAULT_DENSITY, ShapeSpec, resolve_mesh
from hcsp.domains.manipulation.body_urdf import write_body_urdf
from hcsp.domains.manipulation.quiet_pybullet import pb
from hcsp.domains.manipulation.urdf_models import load_urdf
from hcsp.record.world3d import _mesh_of

BIN_OBJ = ASSETS_DIR / "bin" / "bin.obj"  # an open box 0.40 x 0.30 x 0.25 m: concave
PLATE_OBJ = ASSETS_DIR / "plate" / "plate.obj"


@pytest.fixture()
def client(cache: Path) -> Iterator[int]:
    """A fresh pybullet client (pybullet caches mesh shapes per client and file name)."""
    cid = pb.connect(pb.DIRECT)
    try:
        yield cid
    finally:
        pb.disconnect(physicsClientId=cid)


def _aabb(cid: int, urdf: str, *, fixed: bool = True) -> tuple[int, np.ndarray, np.ndarray]:
    body = pb.loadURDF(urdf, [0, 0, 0], [0, 0, 0, 1], useFixedBase=fixed, physicsClientId=cid)
    lo, hi = pb.getAABB(body, -1, physicsClientId=cid)
    return body, np.array(lo), np.array(hi)


def _mesh_shape(path: Path, collision: str, scale=(1.0, 1.0, 1.0), mass=0.0) -> ShapeSpec:
    return ShapeSpec("mesh", (), (0.3, 0.45, 0.65, 1.0), mass, collision, str(path), path.name,
                     tuple(scale))


def _sphere_contacts(cid: int, body: int, centre: list[float], radius: float = 0.03) -> int:
    """Penetrating contacts (> 1 mm) of a free test sphere at ``centre`` with ``body``."""
    shape = pb.createCollisionShape(pb.GEOM_SPHERE, radius=radius, physicsClientId=cid)
    ball = pb.createMultiBody(0.1, shape, basePosition=centre, physicsClientId=cid)
    pb.performCollisionDetection(physicsClientId=cid)
    n = sum(c[8] < -1e-3 for c in pb.getContactPoints(body, ball, physicsClientId=cid))
    pb.removeBody(ball, physicsClientId=cid)
    return n


@pytest.mark.parametrize(
    ("shape", "lo", "hi"),
    [
        (ShapeSpec("box", (0.4, 0.2, 0.1), mass=1.0), [-0.2, -0.1, 0.0], [0.2, 0.1, 0.1]),
        (ShapeSpec("cylinder", (0.03, 0.12), mass=0.3), [-0.03, -0.03, 0.0], [0.03, 0.03, 0.12]),
        (ShapeSpec("sphere", (0.05,), mass=0.2), [-0.05, -0.05, 0.0], [0.05, 0.05, 0.1]),
    ],
    ids=["box", "cylinder", "sphere"],
)
def test_primitive_urdfs_load_with_their_origin_at_the_bottom_centre(
    client: int, shape: ShapeSpec, lo: list[float], hi: list[float]
) -> None:
    urdf, done = write_body_urdf("thing", shape)
    assert done == shape and Path(urdf).parent.name == "bodies"
    body, got_lo, got_hi = _aabb(client, urdf, fixed=False)
    # pybullet's AABBs include its collision margin (up to 2 mm here)
    np.testing.assert_allclose(got_lo, lo, atol=2.5e-3)
    np.testing.assert_allclose(got_hi, hi, atol=2.5e-3)
    mass, _, inertia, com = pb.getDynamicsInfo(body, -1, physicsClientId=client)[:4]
    assert mass == pytest.approx(shape.mass)
    assert all(v > 0 for v in inertia)
    np.testing.assert_allclose(com, [0, 0, hi[2] / 2], atol=1e-9)  # the solid's centre


def test_default_masses_come_from_the_volume() -> None:
    from hcsp.domains.manipulation.bodies import shape_from_entry

    entry = {"name": "g", "cylinder": {"radius": 0.03, "length": 0.12}, "movable": True,
             "color": None, "mass": None, "collision": None, "scale": 1.0}
    shape = shape_from_entry(entry, "bodies[0]", "cylinder")
    assert shape.mass == pytest.approx(DEFAULT_DENSITY * math.pi * 0.03**2 * 0.12)
    assert shape_from_entry({**entry, "movable": False}, "bodies[0]", "cylinder").mass == 0.0
    mesh = {**entry, "cylinder": None, "mesh": str(PLATE_OBJ)}
    _, done = write_body_urdf("plate", shape_from_entry(mesh, "bodies[0]", "mesh"))
    plate = trimesh.load(PLATE_OBJ, force="mesh")  # watertight: its own volume
    assert plate.is_watertight
    assert done.mass == pytest.approx(DEFAULT_DENSITY * plate.volume, rel=1e-6)
    hull = trimesh.load(done.collision_file, force="mesh")
    assert hull.volume > plate.volume


def test_generated_files_are_content_keyed_and_written_once(cache: Path) -> None:
    shape = ShapeSpec("box", (0.1, 0.1, 0.1), (1.0, 0.0, 0.0, 1.0), 0.5)
    first, _ = write_body_urdf("cube", shape)
    stamp = os.stat(first).st_mtime_ns
    again, _ = write_body_urdf("cube", shape)
    assert again == first and os.stat(first).st_mtime_ns == stamp
    other, _ = write_body_urdf("cube", ShapeSpec("box", (0.1, 0.1, 0.2), shape.rgba, 0.5))
    blue, _ = write_body_urdf("cube", ShapeSpec("box", shape.size, (0.0, 0.0, 1.0, 1.0), 0.5))
    assert len({first, other, blue}) == 3
    assert str(cache) in first
    assert not list(Path(first).parent.glob("*.tmp"))


def test_the_hull_of_a_concave_mesh_is_convex_and_the_static_mesh_keeps_its_hollow(
    client: int,
) -> None:
    urdf_hull, hull = write_body_urdf("bin", _mesh_shape(BIN_OBJ, "hull", mass=1.0))
    urdf_mesh, mesh = write_body_urdf("bin", _mesh_shape(BIN_OBJ, "mesh"))
    assert hull.collision_file != mesh.collision_file
    hull_mesh = trimesh.load(hull.collision_file, force="mesh")
    source = trimesh.load(BIN_OBJ, force="mesh")
    assert hull_mesh.is_convex and not source.is_convex
    np.testing.assert_allclose(hull_mesh.bounds, source.bounds, atol=1e-6)
    assert 'concave="yes"' in Path(urdf_mesh).read_text()
    assert 'concave="yes"' not in Path(urdf_hull).read_text()
    inside = [0.0, 0.0, 0.12]  # a ball in the bin, clear of its walls and bottom
    static_hull = pb.loadURDF(urdf_hull, useFixedBase=True, physicsClientId=client)
    assert _sphere_contacts(client, static_hull, inside) >= 1
    pb.removeBody(static_hull, physicsClientId=client)
    static_mesh = pb.loadURDF(urdf_mesh, useFixedBase=True, physicsClientId=client)
    assert _sphere_contacts(client, static_mesh, inside) == 0
    assert _sphere_contacts(client, static_mesh, [0.0, 0.0, 0.01]) >= 1  # through the bottom


def test_a_decomposition_is_convex_parts_that_keep_the_hollow(client: int) -> None:
    urdf, shape = write_body_urdf("bin", _mesh_shape(BIN_OBJ, "decomposition", mass=1.0))
    text = Path(shape.collision_file).read_text()
    assert text.count("\no ") + text.startswith("o ") > 1  # several convex parts
    body, lo, hi = _aabb(client, urdf, fixed=False)
    np.testing.assert_allclose(lo, [-0.2, -0.15, 0.0], atol=0.01)
    np.testing.assert_allclose(hi, [0.2, 0.15, 0.25], atol=0.01)
    assert _sphere_contacts(client, body, [0.0, 0.0, 0.12]) == 0
    assert _sphere_contacts(client, body, [0.0, 0.0, 0.01]) >= 1
    again, _ = write_body_urdf("bin", _mesh_shape(BIN_OBJ, "decomposition", mass=1.0))
    assert again == urdf  # cached: computed once


def test_a_mesh_is_scaled_per_axis(client: int) -> None:
    urdf, _ = write_body_urdf("plate", _mesh_shape(PLATE_OBJ, "hull", (2.0, 1.0, 0.5), 0.3))
    _, lo, hi = _aabb(client, urdf, fixed=False)
    # radius 0.11, 0.02 high; a convex hull's AABB carries pybullet's margin (4 mm here)
    np.testing.assert_allclose(hi, [0.22, 0.11, 0.01], atol=5e-3)
    np.testing.assert_allclose(lo, [-0.22, -0.11, 0.0], atol=5e-3)
    visual = load_urdf(urdf)
    np.testing.assert_allclose(visual.scene.bounds, [[-0.22, -0.11, 0], [0.22, 0.11, 0.01]],
                               atol=1e-3)


@pytest.mark.parametrize("suffix", [".stl", ".dae"])
def test_stl_and_collada_meshes_are_read(client: int, tmp_path: Path, suffix: str) -> None:
    path = tmp_path / f"bin{suffix}"
    trimesh.load(BIN_OBJ, force="mesh").export(path)
    urdf, shape = write_body_urdf("bin", _mesh_shape(path, "mesh"))
    assert shape.collision_file.endswith(".obj")  # pybullet's concave meshes are OBJ only
    _, lo, hi = _aabb(client, urdf)
    np.testing.assert_allclose(hi - lo, [0.4, 0.3, 0.25], atol=3e-3)


@pytest.mark.parametrize(
    ("shape", "rgba"),
    [
        (ShapeSpec("box", (0.3, 0.2, 0.1), (0.9, 0.1, 0.2, 1.0)), (0.9, 0.1, 0.2, 1.0)),
        (ShapeSpec("cylinder", (0.03, 0.12), (0.2, 0.6, 0.9, 0.5)), (0.2, 0.6, 0.9, 0.5)),
        (_mesh_shape(PLATE_OBJ, "hull", mass=0.3), (0.3, 0.45, 0.65, 1.0)),
    ],
    ids=["box", "cylinder", "mesh"],
)
def test_the_workbench_and_recorder_loader_draws_them_in_their_colour(
    cache: Path, shape: ShapeSpec, rgba: tuple[float, ...]
) -> None:
    urdf, _ = write_body_urdf("thing", shape)
    model = load_urdf(urdf)
    (geometry,) = model.scene.geometry.values()
    assert len(geometry.faces) > 0
    want = np.round(np.array(rgba) * 255)
    np.testing.assert_allclose(geometry.visual.face_colors[0], want, atol=1)
    colours = _mesh_of(geometry).vertex_colors.as_arrow_array().to_numpy(zero_copy_only=False)
    r, g, b, a = (int(colours[0]) >> s & 0xFF for s in (24, 16, 8, 0))
    np.testing.assert_allclose([r, g, b, a], want, atol=1)
    if shape.kind != "mesh":  # the primitive stands on its origin
        assert model.scene.bounds[0][2] == pytest.approx(0.0, abs=1e-9)


def test_mesh_paths_resolve_beside_the_scene_then_in_the_repository(tmp_path: Path) -> None:
    scene = tmp_path / "scene.yaml"
    scene.write_text("name: x\n")
    (tmp_path / "here.obj").write_text("v 0 0 0\n")
    assert resolve_mesh("here.obj", source=str(scene)) == (tmp_path / "here.obj").resolve()
    assert resolve_mesh("assets/objects/bin/bin.obj", source=str(scene)) == BIN_OBJ.resolve()
    assert resolve_mesh("assets:plate") == PLATE_OBJ.resolve()
    assert resolve_mesh("pybullet_data:duck.obj").name == "duck.obj"
    with pytest.raises(FileNotFoundError, match=r"no such file .*nothing\.obj or "):
        resolve_mesh("nothing.obj", source=str(scene))
    with pytest.raises(ValueError, match=r"unsupported mesh format '\.png'"):
        resolve_mesh("table/table.png", source=str(scene), repo_root=REPO_ROOT)
