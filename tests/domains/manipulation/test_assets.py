"""Object models made by code: committed files reproduce, load, and have the stated shapes."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pybullet as pb
import pybullet_data
import pytest
import trimesh
import yourdfpy

from hcsp.domains.manipulation.assets import (
    ASSET_NAMES,
    ASSETS_DIR,
    REPO_ROOT,
    asset_urdf,
    resolve_urdf,
    urdf_mesh_files,
    write_assets,
)

# name -> (xy half-extents, height) of the collision model in its own frame (m)
EXPECTED = {
    "glass": ((0.03, 0.03), 0.12),
    "plate": ((0.11, 0.11), 0.02),
    "block": ((0.025, 0.025), 0.05),
    "bin": ((0.20, 0.15), 0.25),
}


@pytest.fixture
def client():
    cid = pb.connect(pb.DIRECT)
    yield cid
    pb.disconnect(physicsClientId=cid)


def test_committed_assets_are_exactly_what_the_code_writes(tmp_path: Path) -> None:
    written = write_assets(tmp_path)
    assert [p.relative_to(tmp_path) for p in written] == sorted(
        Path(n) / f"{n}.{ext}" for n in ASSET_NAMES for ext in ("obj", "urdf")
    )
    committed = sorted(p.relative_to(ASSETS_DIR) for p in ASSETS_DIR.rglob("*") if p.is_file())
    assert committed == [p.relative_to(tmp_path) for p in written]
    for path in written:
        rel = path.relative_to(tmp_path)
        assert path.read_bytes() == (ASSETS_DIR / rel).read_bytes(), f"{rel} differs"


def test_writing_twice_gives_the_same_bytes(tmp_path: Path) -> None:
    a = write_assets(tmp_path / "a")
    b = write_assets(tmp_path / "b")
    assert [p.read_bytes() for p in a] == [p.read_bytes() for p in b]


@pytest.mark.parametrize("name", ASSET_NAMES)
def test_model_origin_is_the_bottom_centre(client: int, name: str) -> None:
    (hx, hy), h = EXPECTED[name]
    body = pb.loadURDF(
        asset_urdf(name), [1.0, 2.0, 0.5], useFixedBase=False, physicsClientId=client
    )
    boxes = [
        pb.getAABB(body, li, physicsClientId=client)
        for li in range(-1, pb.getNumJoints(body, physicsClientId=client))
    ]
    lo = np.min([b[0] for b in boxes], axis=0) - [1.0, 2.0, 0.5]
    hi = np.max([b[1] for b in boxes], axis=0) - [1.0, 2.0, 0.5]
    margin = 0.005  # bullet's collision margin around primitives
    np.testing.assert_allclose(lo, [-hx, -hy, 0.0], atol=margin)
    np.testing.assert_allclose(hi, [hx, hy, h], atol=margin)
    mass = pb.getDynamicsInfo(body, -1, physicsClientId=client)[0]
    assert 0.05 < mass < 2.0


@pytest.mark.parametrize("name", ASSET_NAMES)
def test_visual_mesh_matches_the_collision_extent_and_inertia_is_physical(name: str) -> None:
    (hx, hy), h = EXPECTED[name]
    mesh = trimesh.load(ASSETS_DIR / name / f"{name}.obj", force="mesh", process=False)
    np.testing.assert_allclose(mesh.bounds, [[-hx, -hy, 0.0], [hx, hy, h]], atol=1e-6)
    assert mesh.is_watertight
    urdf = yourdfpy.URDF.load(asset_urdf(name), filename_handler=lambda fname: fname)
    inertial = urdf.link_map["base_link"].inertial
    eig = np.linalg.eigvalsh(inertial.inertia)
    assert (eig > 0).all()
    assert eig[0] + eig[1] >= eig[2] - 1e-12  # triangle inequality of principal moments
    assert 0 < inertial.origin[2, 3] < h  # centre of mass inside the height


def test_glass_is_a_hollow_open_tumbler() -> None:
    mesh = trimesh.load(ASSETS_DIR / "glass" / "glass.obj", force="mesh", process=False)
    solid = math.pi * 0.03**2 * 0.12
    assert 0.1 * solid < mesh.volume < 0.4 * solid  # a thin wall, not a solid cylinder
    # a ray down the axis from above enters only at the inner bottom (open top)
    hits, _, _ = mesh.ray.intersects_location([[0, 0, 0.5]], [[0, 0, -1]])
    assert sorted(np.round(hits[:, 2], 4)) == [0.0, 0.008]


def test_bin_has_five_collision_boxes_and_room_inside(client: int) -> None:
    shapes = pb.getCollisionShapeData(
        pb.loadURDF(asset_urdf("bin"), useFixedBase=True, physicsClientId=client),
        -1,
        physicsClientId=client,
    )
    assert len(shapes) == 5 and all(s[2] == pb.GEOM_BOX for s in shapes)
    block = pb.loadURDF(
        asset_urdf("block"), [0.0, 0.0, 0.02], useFixedBase=False, physicsClientId=client
    )
    pb.performCollisionDetection(physicsClientId=client)
    assert not [c for c in pb.getContactPoints(block, physicsClientId=client) if c[8] < -1e-3]
    pb.resetBasePositionAndOrientation(
        block, [0.19, 0.0, 0.05], [0, 0, 0, 1], physicsClientId=client
    )
    pb.performCollisionDetection(physicsClientId=client)
    assert [c for c in pb.getContactPoints(block, physicsClientId=client) if c[8] < -1e-3]


def test_yourdfpy_loads_every_asset_with_its_mesh() -> None:
    for name in ASSET_NAMES:
        urdf = yourdfpy.URDF.load(asset_urdf(name))
        assert len(urdf.scene.geometry) == 1, name


# -- references -------------------------------------------------------------------


def test_resolve_urdf_forms(tmp_path: Path) -> None:
    table = resolve_urdf("pybullet_data:table/table.urdf", repo_root=REPO_ROOT)
    assert Path(table) == (Path(pybullet_data.getDataPath()) / "table/table.urdf").resolve()
    assert resolve_urdf("assets:glass", repo_root=REPO_ROOT) == asset_urdf("glass")
    assert resolve_urdf("assets/objects/bin/bin.urdf", repo_root=REPO_ROOT) == asset_urdf("bin")
    (tmp_path / "m.urdf").write_text("<robot name='m'/>")
    assert resolve_urdf("m.urdf", repo_root=tmp_path) == str((tmp_path / "m.urdf").resolve())
    for path in (table, asset_urdf("glass")):
        assert Path(path).is_absolute()


@pytest.mark.parametrize(
    "ref", ["assets:teapot", "pybullet_data:nothing/here.urdf", "scenes/missing.urdf"]
)
def test_resolve_urdf_names_a_missing_reference(ref: str) -> None:
    with pytest.raises(FileNotFoundError) as info:
        resolve_urdf(ref, repo_root=REPO_ROOT)
    message = str(info.value)
    assert repr(ref) in message and "\n" not in message


def test_asset_urdf_rejects_unknown_names() -> None:
    with pytest.raises(ValueError, match="teapot"):
        asset_urdf("teapot")


def test_urdf_mesh_files_finds_and_checks_meshes(tmp_path: Path) -> None:
    assert urdf_mesh_files(asset_urdf("glass")) == [ASSETS_DIR / "glass" / "glass.obj"]
    table = Path(pybullet_data.getDataPath()) / "table" / "table.urdf"
    assert {p.name for p in urdf_mesh_files(table)} == {"table.obj"}
    bad = tmp_path / "bad.urdf"
    bad.write_text(
        "<robot name='b'><link name='l'><visual><geometry>"
        "<mesh filename='package://meshes/nope.obj'/></geometry></visual></link></robot>"
    )
    with pytest.raises(FileNotFoundError, match=r"nope\.obj"):
        urdf_mesh_files(bad)
    with pytest.raises(FileNotFoundError, match=r"absent\.urdf"):
        urdf_mesh_files(tmp_path / "absent.urdf")
