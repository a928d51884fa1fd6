"""The mobile Panda composed from pybullet_data: URDF, kinematics, named configurations."""

from __future__ import annotations

import math
import os
import xml.etree.ElementTree as ET
from collections.abc import Iterator
from pathlib import Path

import numpy as np
import pybullet as pb
import pybullet_data
import pytest
import yourdfpy

from hcsp.core.state import State
from hcsp.domains.manipulation.robot import RobotModel, mobile_panda
from hcsp.domains.manipulation.transforms import invert, se2_to_matrix
from hcsp.domains.manipulation.world import PybulletWorld


@pytest.fixture(scope="module")
def world(robot: RobotModel) -> Iterator[PybulletWorld]:
    with PybulletWorld(robot, [], acm_samples=300) as w:
        yield w


def full_state(robot: RobotModel, *, base=(0.0, 0.0, 0.0), arm=None, gripper=0.04) -> State:
    arm = robot.ready_arm if arm is None else arm
    return State({"base": base, "arm": arm, "gripper": [gripper]})


# -- the URDF file ------------------------------------------------------------------


def test_urdf_is_written_to_the_cache_and_only_rewritten_when_it_differs(
    robot: RobotModel, cache: Path
) -> None:
    path = Path(robot.urdf_path)
    assert path == (cache / "robots" / "mobile_panda.urdf").resolve()
    assert path.is_absolute()
    before = path.stat().st_mtime_ns
    os.utime(path, ns=(before - 10**9, before - 10**9))  # a rewrite would change mtime
    assert mobile_panda().urdf_path == str(path)
    assert path.stat().st_mtime_ns == before - 10**9
    good = path.read_text()
    path.write_text("garbage")
    assert mobile_panda().urdf_path == str(path)
    assert path.read_text() == good
    assert not [p for p in path.parent.iterdir() if p.name.endswith(".tmp")]


def test_meshes_point_into_pybullet_data(robot: RobotModel) -> None:
    root = ET.parse(robot.urdf_path).getroot()
    panda_dir = Path(pybullet_data.getDataPath()) / "franka_panda"
    meshes = [m.get("filename", "") for m in root.iter("mesh")]
    assert len(meshes) >= 20
    for fname in meshes:
        path = Path(fname)
        assert path.is_absolute() and path.is_file(), fname
        assert panda_dir.resolve() in path.parents
    # every Panda link and joint is kept
    panda = ET.parse(panda_dir / "panda.urdf").getroot()
    ours_links = {link.get("name") for link in root.iter("link")}
    ours_joints = {j.get("name"): j for j in root.iter("joint")}
    assert {link.get("name") for link in panda.iter("link")} <= ours_links
    for joint in panda.iter("joint"):
        mine = ours_joints[joint.get("name")]
        assert mine.get("type") == joint.get("type")
        assert mine.find("origin").attrib == joint.find("origin").attrib


def test_base_chain_and_joint_types(robot: RobotModel) -> None:
    root = ET.parse(robot.urdf_path).getroot()
    joints = {j.get("name"): j for j in root.iter("joint")}
    kinds = [joints[n].get("type") for n in robot.base_joints]
    assert kinds == ["prismatic", "prismatic", "continuous"]
    assert joints["base_x"].find("parent").get("link") == "world"
    assert joints["base_to_arm"].get("type") == "fixed"
    assert joints["base_to_arm"].find("child").get("link") == "panda_link0"
    assert robot.joint_limits["base_x"] == (-10.0, 10.0)
    assert robot.joint_limits["base_theta"] == (-math.inf, math.inf)
    assert robot.joint_limits["panda_joint4"] == (-3.1416, 0.0)
    assert robot.joint_limits["panda_finger_joint2"] == (0.0, robot.gripper_range[1])
    assert len(robot.arm_joints) == 7


def test_loads_in_pybullet_with_the_base_joints(robot: RobotModel) -> None:
    cid = pb.connect(pb.DIRECT)
    try:
        body = pb.loadURDF(robot.urdf_path, useFixedBase=True, physicsClientId=cid)
        info = {
            pb.getJointInfo(body, j, physicsClientId=cid)[1].decode(): pb.getJointInfo(
                body, j, physicsClientId=cid
            )
            for j in range(pb.getNumJoints(body, physicsClientId=cid))
        }
        assert [info[n][2] for n in robot.base_joints] == [
            pb.JOINT_PRISMATIC,
            pb.JOINT_PRISMATIC,
            pb.JOINT_REVOLUTE,
        ]
        assert info["base_theta"][8] > info["base_theta"][9]  # pybullet: no limit
        for name in robot.arm_joints + robot.gripper_joints:
            assert name in info
        assert info["hcsp_tool_joint"][12].decode() == "hcsp_tool"
    finally:
        pb.disconnect(physicsClientId=cid)


def test_yourdfpy_loads_the_same_file_and_agrees_on_kinematics(
    robot: RobotModel, world: PybulletWorld
) -> None:
    urdf = yourdfpy.URDF.load(robot.urdf_path, filename_handler=lambda fname: fname)
    assert len(urdf.scene.geometry) >= 12  # the meshes really loaded
    cfg = {"base_x": 0.4, "base_y": -0.2, "base_theta": 0.7}
    cfg.update(zip(robot.arm_joints, (0.3, -0.5, 0.2, -2.0, 0.1, 1.8, 0.4), strict=True))
    cfg.update(dict.fromkeys(robot.gripper_joints, 0.02))
    urdf.update_cfg(cfg)
    world.set_joints(cfg)
    for link in ("base_link", "panda_link0", "panda_hand", "hcsp_tool", "panda_leftfinger"):
        T_yourdfpy = urdf.get_transform(link, "world")
        np.testing.assert_allclose(world.link_transform(link), T_yourdfpy, atol=1e-6)


def test_arm_only_urdf_matches_the_mobile_arm(robot: RobotModel, world: PybulletWorld) -> None:
    urdf = yourdfpy.URDF.load(robot.arm_urdf, filename_handler=lambda fname: fname)
    assert urdf.base_link == "panda_link0"
    q = (0.3, -0.5, 0.2, -2.0, 0.1, 1.8, 0.4)
    urdf.update_cfg(dict(zip(robot.arm_joints, q, strict=True)))
    world.apply(full_state(robot, base=(1.0, 2.0, -0.5), arm=q))
    T = invert(world.link_transform("panda_link0")) @ world.link_transform("hcsp_tool")
    np.testing.assert_allclose(urdf.get_transform("hcsp_tool", "panda_link0"), T, atol=1e-6)


# -- kinematics ----------------------------------------------------------------------


def test_base_x_moves_the_hand_by_the_same_amount(robot: RobotModel, world: PybulletWorld) -> None:
    world.apply(full_state(robot))
    before = world.link_transform("panda_hand")
    world.apply(full_state(robot, base=(1.0, 0.0, 0.0)))
    after = world.link_transform("panda_hand")
    np.testing.assert_allclose(after[:3, 3] - before[:3, 3], [1.0, 0.0, 0.0], atol=1e-6)
    np.testing.assert_allclose(after[:3, :3], before[:3, :3], atol=1e-6)


def test_yaw_rotates_the_arm_about_the_base(robot: RobotModel, world: PybulletWorld) -> None:
    world.apply(full_state(robot, base=(0.5, -0.3, 0.0)))
    T0 = {n: world.link_transform(n) for n in ("panda_link0", "panda_hand", "hcsp_tool")}
    theta = 1.1
    world.apply(full_state(robot, base=(0.5, -0.3, theta)))
    # rotating the base by theta about its own vertical axis at (0.5, -0.3)
    R = se2_to_matrix(0.5, -0.3, 0.0) @ se2_to_matrix(0, 0, theta) @ se2_to_matrix(-0.5, 0.3, 0)
    for name, T in T0.items():
        np.testing.assert_allclose(world.link_transform(name), R @ T, atol=1e-6)
    np.testing.assert_allclose(
        world.link_transform("base_link"), se2_to_matrix(0.5, -0.3, theta), atol=1e-6
    )


def test_arm_mount_and_base_box(robot: RobotModel, world: PybulletWorld) -> None:
    world.apply(full_state(robot, base=(2.0, 1.0, 0.4)))
    T_base = world.link_transform("base_link")
    np.testing.assert_allclose(
        invert(T_base) @ world.link_transform(robot.arm_base_link), robot.T_base_arm, atol=1e-6
    )
    np.testing.assert_allclose(robot.T_base_arm[:3, 3], [0.12, 0.0, 0.30])
    world.apply(full_state(robot, base=(0.0, 0.0, 0.0)))
    lo, hi = pb.getAABB(
        world.robot_id, world.link_index["base_link"], physicsClientId=world.client_id
    )
    np.testing.assert_allclose(lo, [-0.28, -0.28, 0.0], atol=0.025)  # + collision margin
    np.testing.assert_allclose(hi, [0.28, 0.28, 0.30], atol=0.025)
    assert robot.base_half_extent == pytest.approx(0.28)


def test_tool_frame_sits_between_the_fingertips_and_fingers_close_along_y(
    robot: RobotModel, world: PybulletWorld
) -> None:
    world.apply(full_state(robot, gripper=0.0))
    T_hand = world.link_transform("panda_hand")
    T_tool = world.link_transform("hcsp_tool")
    np.testing.assert_allclose(invert(T_hand) @ T_tool, robot.T_hand_tool, atol=1e-6)
    np.testing.assert_allclose(robot.T_hand_tool[:3, 3], [0, 0, 0.1034])
    left0 = world.link_transform("panda_leftfinger")[:3, 3]
    right0 = world.link_transform("panda_rightfinger")[:3, 3]
    world.apply(full_state(robot, gripper=0.03))
    T_tool_world = invert(T_tool)
    d_left = T_tool_world[:3, :3] @ (world.link_transform("panda_leftfinger")[:3, 3] - left0)
    d_right = T_tool_world[:3, :3] @ (world.link_transform("panda_rightfinger")[:3, 3] - right0)
    np.testing.assert_allclose(d_left, [0, 0.03, 0], atol=1e-6)
    np.testing.assert_allclose(d_right, [0, -0.03, 0], atol=1e-6)


# -- named configurations --------------------------------------------------------------


def _links_radius(world: PybulletWorld) -> float:
    """Largest horizontal distance of an arm link's AABB corner from the base axis."""
    T_base = world.link_transform("base_link")
    out = 0.0
    for name, li in world.link_index.items():
        if li < 0 or not name.startswith("panda_") or name == "panda_link0":
            continue
        lo, hi = pb.getAABB(world.robot_id, li, physicsClientId=world.client_id)
        for x in (lo[0], hi[0]):
            for y in (lo[1], hi[1]):
                out = max(out, math.hypot(x - T_base[0, 3], y - T_base[1, 3]))
    return out


@pytest.mark.parametrize("theta", [0.0, 1.3, -2.5])
@pytest.mark.parametrize("gripper", [0.0, 0.04])
def test_tuck_arm_is_free_and_compact_at_any_yaw(
    robot: RobotModel, world: PybulletWorld, theta: float, gripper: float
) -> None:
    state = full_state(robot, base=(0.3, -0.2, theta), arm=robot.tuck_arm, gripper=gripper)
    assert world.collision(state) is None
    # the arm turns rigidly with the base: measure its reach with the base axis-aligned
    # (world AABBs of yawed links would be inflated)
    world.apply(state.with_parts(base=[0.3, -0.2, 0.0]))
    assert _links_radius(world) < 0.35  # the base's own corners reach 0.396 m
    wide = full_state(robot, base=(0.3, -0.2, 0.0), arm=robot.ready_arm, gripper=gripper)
    assert world.collision(wide) is None
    assert _links_radius(world) > 0.45  # the measure does see an arm held out


def test_ready_and_carry_arms_are_free_and_within_limits(
    robot: RobotModel, world: PybulletWorld
) -> None:
    for arm in (robot.ready_arm, *robot.configurations["carry"]):
        assert len(arm) == 7
        assert world.collision(full_state(robot, arm=arm)) is None
    world.apply(full_state(robot, arm=robot.configurations["carry_side"][0]))
    T = world.link_transform("hcsp_tool")
    assert T[0, 2] > 0.99 and T[2, 0] > 0.99  # tool z forward, tool x up
