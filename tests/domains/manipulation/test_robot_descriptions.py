"""Robots from descriptions: the xArm 6 (URDF + SRDF, mimic fingers, fixed base), the
mobile KUKA iiwa (inline YAML, a gripper attached to the flange) and what a bad
description is told."""

from __future__ import annotations

import json
import subprocess
import sys
from collections.abc import Iterator
from pathlib import Path

import numpy as np
import pybullet as pb
import pytest

from hcsp.core.errors import ParamError
from hcsp.core.state import State
from hcsp.domains.manipulation.kinematics import ArmIK
from hcsp.domains.manipulation.robot import RobotModel, load_robot
from hcsp.domains.manipulation.robot_description import load_description
from hcsp.domains.manipulation.serial_chain import SerialChain
from hcsp.domains.manipulation.world import PybulletWorld
from tests.cli_runner import edited_scene, run_hcsp

REPO = Path(__file__).resolve().parents[3]
REPLAY = Path(__file__).with_name("replay_solution.py")
XARM_FOLLOWERS = {"left_finger_joint", "left_inner_knuckle_joint", "right_outer_knuckle_joint",
                  "right_finger_joint", "right_inner_knuckle_joint"}


@pytest.fixture(scope="module")
def xarm(cache: Path) -> RobotModel:
    return load_robot("xarm6")


@pytest.fixture(scope="module")
def iiwa(cache: Path) -> RobotModel:
    return load_robot("kuka_iiwa")


@pytest.fixture(scope="module")
def xarm_world(xarm: RobotModel) -> Iterator[PybulletWorld]:
    with PybulletWorld(xarm, [], acm_samples=200) as w:
        yield w


def _joint_value(world: PybulletWorld, name: str) -> float:
    return pb.getJointState(world.robot_id, world.joint_index[name],
                            physicsClientId=world.client_id)[0]


# -- the xArm: SRDF, mimic joints, fixed base -------------------------------------------


def test_the_srdf_gives_the_arm_the_tool_link_the_gripper_and_home(xarm: RobotModel) -> None:
    assert xarm.arm_joints == tuple(f"joint{i}" for i in range(1, 7))
    assert xarm.arm_base_link == "link_base" and xarm.hand_link == "xarm_gripper_base_link"
    assert (xarm.gripper_open, xarm.gripper_closed) == (0.0, 0.85)
    assert xarm.gripper_joints[0] == "drive_joint"
    assert set(xarm.gripper_joints[1:]) == XARM_FOLLOWERS  # from the URDF's <mimic> tags
    assert xarm.configurations["home"] == ((0.0,) * 6,)
    assert xarm.fixed_base and xarm.base_joints == ()
    assert ("link6", "xarm_gripper_base_link", "Adjacent") in xarm.disabled_collisions


def test_every_mimic_joint_follows_the_drive_in_the_collision_world(
        xarm: RobotModel, xarm_world: PybulletWorld) -> None:
    for g in (0.0, 0.3, 0.85):
        xarm_world.apply(State({"arm": xarm.tuck_arm, "gripper": [g]}))
        for name in XARM_FOLLOWERS:
            assert _joint_value(xarm_world, name) == pytest.approx(g)


def test_the_fingers_close_along_the_tool_y_axis(xarm: RobotModel,
                                                 xarm_world: PybulletWorld) -> None:
    def finger_y(g: float) -> list[float]:
        xarm_world.apply(State({"arm": xarm.tuck_arm, "gripper": [g]}))
        T_tool_world = np.linalg.inv(xarm_world.link_transform("hcsp_tool"))
        out = []
        for link in ("left_finger", "right_finger"):
            lo, hi = pb.getAABB(xarm_world.robot_id, xarm_world.link_index[link],
                                physicsClientId=xarm_world.client_id)
            out.append(float((T_tool_world @ np.array([*(np.add(lo, hi) / 2), 1.0]))[1]))
        return out

    left_open, right_open = finger_y(0.0)
    left_closed, right_closed = finger_y(0.85)
    assert left_open * right_open < 0  # one finger on each side of the tool's x-z plane
    assert abs(left_closed) < abs(left_open) - 0.03 and abs(right_closed) < abs(right_open) - 0.03


def test_the_acm_holds_the_srdf_pairs(xarm_world: PybulletWorld) -> None:
    assert "srdf (Adjacent)" in xarm_world.acm_reasons[("link6", "xarm_gripper_base_link")]


# -- the iiwa: a part on the flange, inline YAML, planar base ----------------------------


def test_the_gripper_part_is_composed_onto_the_flange(iiwa: RobotModel) -> None:
    text = Path(iiwa.urdf_path).read_text()
    assert 'name="hcsp_attach_0"' in text and "WSG50_110.stl" in text
    assert iiwa.gripper_joints == ("wsg50_left_finger_joint", "wsg50_right_finger_joint")
    assert iiwa.gripper_map == ((1.0, 0.0), (1.0, 0.0))  # the right finger mimics the left
    assert iiwa.base_joints == ("base_x", "base_y", "base_theta")
    assert "lbr_iiwa_link_7" in iiwa.gripper_links and "wsg50_left_finger" in iiwa.gripper_links


def test_the_slim_hand_opens_along_tool_y_around_the_tool_point(cache: Path) -> None:
    """The slim hand's pads straddle the tool point and part along tool y as it opens."""
    import pybullet as p

    robot = load_robot("kuka_iiwa_slim")
    assert robot.gripper_map == ((1.0, 0.0), (1.0, 0.0))
    assert robot.gripper_open > robot.gripper_closed
    cid = p.connect(p.DIRECT)
    try:
        body = p.loadURDF(robot.urdf_path, useFixedBase=True, physicsClientId=cid)
        infos = [p.getJointInfo(body, j, physicsClientId=cid)
                 for j in range(p.getNumJoints(body, physicsClientId=cid))]
        joint = {i[1].decode(): i[0] for i in infos}
        link = {i[12].decode(): i[0] for i in infos}

        def gap(q: float) -> float:
            for j in robot.gripper_joints:
                p.resetJointState(body, joint[j], q, physicsClientId=cid)
            tool = p.getLinkState(body, link[robot.tool_link], computeForwardKinematics=True,
                                  physicsClientId=cid)
            R = np.array(p.getMatrixFromQuaternion(tool[5])).reshape(3, 3)
            o = np.array(tool[4])
            reach = 0.2  # rays from the tool point out along -+y hit the pads' inner faces
            hits = p.rayTestBatch([o.tolist()] * 2, [(o + reach * R[:, 1]).tolist(),
                                                     (o - reach * R[:, 1]).tolist()],
                                  physicsClientId=cid)
            assert {h[1] for h in hits} == {link["slim_left_finger"], link["slim_right_finger"]}
            return sum(h[2] for h in hits) * reach

        closed, half, wide = gap(robot.gripper_closed), gap(0.3), gap(robot.gripper_open)
        assert closed < 0.01 and 0.04 < half < wide and wide > 0.09  # 8 cm blocks fit
    finally:
        p.disconnect(cid)


@pytest.mark.parametrize("name", ["panda", "xarm6", "kuka_iiwa", "kuka_iiwa_slim"])
def test_ik_round_trips_for_every_robot(name: str, cache: Path) -> None:
    robot = load_robot(name)
    lo = np.array([robot.joint_limits[j][0] for j in robot.arm_joints])
    hi = np.array([robot.joint_limits[j][1] for j in robot.arm_joints])
    ik = ArmIK(robot.arm_urdf, robot.arm_joints, robot.hand_link, robot.T_hand_tool, lo, hi)
    try:
        rng = np.random.default_rng(3)
        solved = 0
        for i in range(20):
            T = ik.fk(rng.uniform(lo, hi))
            res = ik.solve(T, np.random.default_rng(i))
            if res.q is not None:
                solved += 1
                assert np.abs(ik.fk(res.q)[:3, 3] - T[:3, 3]).max() < 2e-3
                assert np.all(res.q >= lo) and np.all(res.q <= hi)
        assert solved >= 18
    finally:
        ik.close()


def test_a_prismatic_joint_in_the_chain_agrees_with_finite_differences(tmp_path: Path) -> None:
    links = "".join(f'<link name="l{i}"/>' for i in range(4))
    urdf = tmp_path / "rpr.urdf"
    urdf.write_text(f"""<robot name="rpr">{links}
      <joint name="a" type="revolute"><parent link="l0"/><child link="l1"/>
        <origin xyz="0 0 0.3" rpy="0 0 0"/><axis xyz="0 0 1"/>
        <limit lower="-3" upper="3" effort="1" velocity="1"/></joint>
      <joint name="b" type="prismatic"><parent link="l1"/><child link="l2"/>
        <origin xyz="0.2 0 0" rpy="0.3 0 0"/><axis xyz="1 0 0"/>
        <limit lower="0" upper="0.5" effort="1" velocity="1"/></joint>
      <joint name="c" type="revolute"><parent link="l2"/><child link="l3"/>
        <origin xyz="0 0.1 0" rpy="0 0.4 0"/><axis xyz="0 1 0"/>
        <limit lower="-3" upper="3" effort="1" velocity="1"/></joint></robot>""")
    chain = SerialChain(str(urdf), "l0", "l3", ("a", "b", "c"))
    q = np.array([0.7, 0.25, -0.4])
    T, J = chain.fk_jacobian(q)
    # the prismatic joint slides l2 along its axis: the tip moves by exactly that
    dq = np.array([0.0, 0.1, 0.0])
    moved = chain.fk(q + dq)[:3, 3] - T[:3, 3]
    np.testing.assert_allclose(np.linalg.norm(moved), 0.1, atol=1e-12)
    eps = 1e-6
    for k in range(3):
        step = np.zeros(3)
        step[k] = eps
        np.testing.assert_allclose((chain.fk(q + step)[:3, 3] - T[:3, 3]) / eps, J[:3, k],
                                   atol=1e-5)
    np.testing.assert_allclose(J[3:, 1], 0.0)


# -- bad descriptions ---------------------------------------------------------------------


def _xarm_inline(**changes) -> dict:
    desc = {"urdf": "pybullet_data:xarm/xarm6_with_gripper.urdf",
            "srdf": "assets/robots/xarm6/xarm6.srdf",
            "tool": {"offset": [0, 0, 0.15, 0, 0, 0]},
            "configurations": {"tuck": [0.0, -0.6, -0.9, 0.0, 1.5, 0.0]}}
    desc.update(changes)
    return desc


def _srdf_variant(tmp_path: Path, old: str, new: str) -> str:
    text = (REPO / "assets" / "robots" / "xarm6" / "xarm6.srdf").read_text()
    assert old in text
    path = tmp_path / "bad.srdf"
    path.write_text(text.replace(old, new))
    return str(path)


@pytest.mark.parametrize(("changes", "key", "message"), [
    ({"urdf": "robots/nothing.urdf"}, "robot.description.urdf", "not found"),
    ({"srdf": None}, "robot.description.arm", "give base_link and tip_link"),
    ({"srdf": None, "arm": {"base_link": "link6", "tip_link": "link_base"}},
     "robot.description.arm", "not a serial chain"),
    ({"srdf": None, "arm": {"base_link": "link_base", "tip_link": "left_finger"},
      "gripper": {"joints": {"drive_joint": [0, 0.85]}}},
     "robot.description.arm", "mimic joint"),
    ({"gripper": {"joints": {"no_such_joint": [0, 1]}}}, "robot.description.gripper.joints",
     "no such joint"),
    ({"configurations": {"tuck": [0.0, 0.0]}}, "robot.description.configurations.tuck",
     "expected 6 numbers"),
    ({"configurations": {"home2": [0.0] * 6}}, "robot.description.configurations",
     "`tuck`"),
])
def test_a_bad_inline_description_names_its_key(changes, key, message) -> None:
    with pytest.raises(ParamError) as info:
        load_description(_xarm_inline(**changes), key="robot.description")
    assert info.value.key == key and message in info.value.message, str(info.value)


@pytest.mark.parametrize(("old", "new", "message"), [
    ('<joint name="drive_joint"/>', '<joint name="drive_joint9"/>',
     "group 'xarm_gripper' names joint 'drive_joint9', which the URDF lacks"),
    ('link1="link5" link2="link6"', 'link1="link5" link2="link66"',
     "disable_collisions names link 'link66'"),
    ('<joint name="joint6" value="0"/>', '<joint name="joint66" value="0"/>',
     "group_state 'home' names joint 'joint66'"),
    ("<robot name", "<robt name", "not a readable SRDF"),
])
def test_an_srdf_that_disagrees_with_the_urdf_is_refused(tmp_path: Path, old, new,
                                                         message) -> None:
    desc = _xarm_inline(srdf=_srdf_variant(tmp_path, old, new))
    with pytest.raises(ParamError) as info:
        load_description(desc, key="robot.description")
    assert info.value.key == "robot.description.srdf" and message in info.value.message


def test_an_unknown_model_lists_the_built_in_robots() -> None:
    with pytest.raises(ParamError, match="built in: kuka_iiwa, kuka_iiwa_slim, panda, xarm6"):
        load_description("ur5", key="robot.model")


def test_the_cli_says_one_line_with_file_and_key_path(tmp_path: Path) -> None:
    def edit(data: dict) -> None:
        data["domain"]["params"]["robot"] = {"description": _xarm_inline(
            arm={"base_link": "link6", "tip_link": "link_base"}, srdf=None)}

    scene = edited_scene(REPO / "scenes" / "pick_and_place_xarm.yaml", tmp_path, edit)
    proc = run_hcsp("plan", scene)
    assert proc.returncode == 2 and "Traceback" not in proc.stderr
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1, proc.stderr
    assert f"{scene}: domain.params.robot.description.arm: arm 'link6' -> 'link_base': " \
           f"not a serial chain" in lines[0]


# -- the two scenes, planned and replayed independently ----------------------------------


@pytest.mark.slow
@pytest.mark.parametrize("scene", ["pick_and_place_xarm", "pick_and_place_iiwa"])
def test_the_scene_solves_and_replays_clean(scene: str, tmp_path: Path) -> None:
    out = tmp_path / "result.json"
    proc = run_hcsp("plan", REPO / "scenes" / f"{scene}.yaml", "--seed", "1", "--json", out)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    replay = subprocess.run([sys.executable, str(REPLAY), str(out)], capture_output=True,
                            text=True, timeout=300)
    assert replay.returncode == 0, replay.stderr
    found = json.loads(replay.stdout.strip().splitlines()[-1])
    assert found["collisions"] == [] and found["limit_violations"] == []
    glass, top = found["final"]["glass"], found["tops"]["table_2"]
    x, y, z = glass["pose"][:3]
    assert glass["attached"] is None and glass["tilt_rad"] < 0.05
    assert top["x"][0] < x < top["x"][1] and top["y"][0] < y < top["y"][1]
    assert 0.0 <= z - (top["top"] - 0.001) <= 0.01


def test_a_base_sampler_on_a_fixed_base_is_refused_at_load(tmp_path: Path) -> None:
    def edit(data: dict) -> None:
        data["hierarchy"]["children"].insert(0, {
            "type": "sampled_pose_set", "name": "drive",
            "params": {"sampler": "base_near", "args": {"target": "glass"}}})

    scene = edited_scene(REPO / "scenes" / "pick_and_place_xarm.yaml", tmp_path, edit)
    proc = run_hcsp("plan", scene)
    assert proc.returncode == 2 and "Traceback" not in proc.stderr
    assert "hierarchy.children[0].params.sampler: 'base_near' samples base poses, but the " \
           "robot 'xarm6' has" in proc.stderr and "has a fixed base" in proc.stderr


def test_a_tool_link_the_arm_does_not_carry_is_refused() -> None:
    with pytest.raises(ParamError) as info:
        load_description(_xarm_inline(tool={"link": "left_finger"}), key="robot.description")
    assert info.value.key == "robot.description.tool.link"
    assert "must be 'link6' or fixed below it" in info.value.message


def test_a_description_file_next_to_the_scene_is_found(tmp_path: Path) -> None:
    """A user's own robot: a description file and its gripper URDF in the scene's
    folder, paths relative to them (the run starts elsewhere)."""
    import shutil

    shutil.copytree(REPO / "assets" / "robots" / "wsg50", tmp_path / "parts" / "wsg50")
    text = (REPO / "assets" / "robots" / "kuka_iiwa.yaml").read_text()
    assert "urdf: wsg50/wsg50.urdf" in text
    (tmp_path / "my_iiwa.yaml").write_text(
        text.replace("urdf: wsg50/wsg50.urdf", "urdf: parts/wsg50/wsg50.urdf")
            .replace("name: mobile_iiwa", "name: my_iiwa"))

    def edit(data: dict) -> None:
        data["domain"]["params"]["robot"]["model"] = "my_iiwa.yaml"

    scene = edited_scene(REPO / "scenes" / "pick_and_place_iiwa.yaml", tmp_path, edit)
    proc = run_hcsp("plan", scene, "--seed", "0", "--json", tmp_path / "out.json",
                    cwd=tmp_path.parent)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    result = json.loads((tmp_path / "out.json").read_text())
    assert result["solved"] and Path(result["solution"]["robot_urdf"]).name == "my_iiwa.urdf"
