"""Collision checking in pybullet DIRECT: allowed pairs, tables, attachments, paths, speed."""

from __future__ import annotations

import json
import math
from collections.abc import Iterator
from pathlib import Path

import numpy as np
import pytest

from hcsp.bench.collision_rates import checked_query_rate, raw_query_rate
from hcsp.core.state import Attachment, State
from hcsp.domains.manipulation.acm import adjacent_pairs, compute_allowed_collisions
from hcsp.domains.manipulation.assets import REPO_ROOT, asset_urdf, resolve_urdf
from hcsp.domains.manipulation.robot import RobotModel
from hcsp.domains.manipulation.transforms import matrix_to_pose, pose_to_matrix, xyzrpy_to_matrix
from hcsp.domains.manipulation.world import BodySpec, PybulletWorld

TABLE = resolve_urdf("pybullet_data:table/table.urdf", repo_root=REPO_ROOT)
GLASS_ON_TABLE = (1.0, 0.3, 0.625, 0.0, 0.0, 0.0, 1.0)
FOLDED_INTO_BASE = (0.0, 1.5, 0.0, -2.5, 0.0, 0.5, 0.0)
ACM_SAMPLES = 300


def scene_bodies() -> list[BodySpec]:
    """A table (slab x 0.75..2.25, y -0.5..0.5, top 0.625), a bin on the floor, a glass."""
    return [
        BodySpec("table_1", TABLE, (1.5, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0)),
        BodySpec("bin", asset_urdf("bin"), (-1.5, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0)),
        BodySpec("glass", asset_urdf("glass"), GLASS_ON_TABLE, movable=True),
    ]


@pytest.fixture(scope="module")
def world(robot: RobotModel) -> Iterator[PybulletWorld]:
    with PybulletWorld(robot, scene_bodies(), acm_samples=ACM_SAMPLES) as w:
        yield w


def start(robot: RobotModel, **parts) -> State:
    base = {
        "base": (0.0, 0.0, 0.0),
        "arm": robot.ready_arm,
        "gripper": [0.04],
        "glass": GLASS_ON_TABLE,
    }
    base.update(parts)
    return State(base)


# -- allowed collisions -------------------------------------------------------------


def test_acm_contains_the_always_touching_and_adjacent_pairs(world: PybulletWorld) -> None:
    pairs = world.allowed_pairs
    # pybullet_data Panda links 6/8 and 9/10: panda_link7-panda_hand, the two fingers
    assert ("panda_hand", "panda_link7") in pairs
    assert ("panda_leftfinger", "panda_rightfinger") in pairs
    assert "always" in world.acm_reasons[("panda_hand", "panda_link7")]
    assert "default" in world.acm_reasons[("panda_leftfinger", "panda_rightfinger")]
    for a, b in [
        ("base_link", "panda_link0"),
        ("panda_link0", "panda_link1"),
        ("panda_link5", "panda_link6"),
        ("panda_hand", "panda_leftfinger"),
    ]:
        assert "adjacent" in world.acm_reasons[(a, b)]
    assert ("panda_link1", "panda_link6") not in pairs
    assert ("base_link", "panda_hand") not in pairs
    assert all(a < b for a, b in pairs)
    assert set(world.acm_reasons) == set(pairs)


def test_adjacency_collapses_links_without_geometry(robot: RobotModel) -> None:
    adjacent = adjacent_pairs(Path(robot.urdf_path).read_text())
    assert ("panda_hand", "panda_link7") in adjacent  # through panda_link8 (no geometry)
    assert ("panda_link1", "panda_link2") in adjacent
    assert not any("panda_link8" in p or "hcsp_tool" in p for p in adjacent)


def test_acm_is_deterministic_and_cached(robot: RobotModel, cache: Path) -> None:
    a = compute_allowed_collisions(robot, samples=150, seed=7, use_cache=False)
    b = compute_allowed_collisions(robot, samples=150, seed=7, use_cache=False)
    assert a.reasons == b.reasons and not a.from_cache
    cold = compute_allowed_collisions(robot, samples=150, seed=7)
    warm = compute_allowed_collisions(robot, samples=150, seed=7)
    assert not cold.from_cache and warm.from_cache
    assert warm.reasons == cold.reasons == a.reasons
    mine = [
        f
        for f in (cache / "acm").glob("*.json")
        if (lambda d: d["samples"] == 150 and d["seed"] == 7)(json.loads(f.read_text()))
    ]
    assert len(mine) == 1
    other = compute_allowed_collisions(robot, samples=150, seed=8)
    assert not other.from_cache  # a different seed is a different cache entry
    mine[0].write_text("{not json")  # a damaged cache file is recomputed, not trusted
    again = compute_allowed_collisions(robot, samples=150, seed=7)
    assert not again.from_cache and again.reasons == a.reasons


def test_second_world_reuses_the_cached_acm(robot: RobotModel, world: PybulletWorld) -> None:
    with PybulletWorld(robot, [], acm_samples=ACM_SAMPLES) as other:
        assert other.acm_from_cache
        assert other.allowed_pairs == world.allowed_pairs


# -- self-collision and limits ---------------------------------------------------------


def test_start_configurations_are_free(robot: RobotModel, world: PybulletWorld) -> None:
    for arm in (robot.ready_arm, robot.tuck_arm, *robot.configurations["carry"]):
        for gripper in (0.0, 0.04):
            assert world.collision(start(robot, arm=arm, gripper=[gripper])) is None


def test_arm_folded_into_the_base_is_a_self_collision(
    robot: RobotModel, world: PybulletWorld
) -> None:
    reason = world.collision(start(robot, arm=FOLDED_INTO_BASE))
    assert reason is not None and reason.startswith("self-collision")
    assert "base_link" in reason and "panda_link6" in reason and "mm" in reason


@pytest.mark.parametrize(
    ("parts", "joint"),
    [
        ({"arm": (0.0, 0.0, 0.0, 0.3, 0.0, 1.0, 0.0)}, "panda_joint4"),
        ({"base": (10.5, 0.0, 0.0)}, "base_x"),
        ({"gripper": [0.05]}, "gripper"),
        ({"arm": (0.0, float("nan"), 0.0, -2.0, 0.0, 1.0, 0.0)}, "panda_joint2"),
    ],
)
def test_joint_limits_are_checked(
    robot: RobotModel, world: PybulletWorld, parts: dict, joint: str
) -> None:
    reason = world.collision(start(robot, **parts))
    assert reason is not None and reason.startswith("joint limit") and joint in reason


def test_base_theta_is_unlimited(robot: RobotModel, world: PybulletWorld) -> None:
    assert world.collision(start(robot, base=(0.0, 0.0, 40.0), arm=robot.tuck_arm)) is None


# -- robot against the world -------------------------------------------------------------


def test_robot_driving_under_a_table_collides_and_far_away_is_free(
    robot: RobotModel, world: PybulletWorld
) -> None:
    reason = world.collision(start(robot, base=(1.2, 0.0, 0.0), arm=robot.tuck_arm))
    assert reason is not None and "collides with table_1" in reason
    assert reason.split()[0].startswith("panda_link")
    assert world.collision(start(robot, base=(0.0, -2.0, 0.0), arm=robot.tuck_arm)) is None
    # the base box itself against a low obstacle
    reason = world.collision(start(robot, base=(-1.2, 0.0, 0.0), arm=robot.tuck_arm))
    assert reason is not None and reason.startswith("base_link collides with bin")


def test_objects_resting_on_tables_are_not_collisions(
    robot: RobotModel, world: PybulletWorld
) -> None:
    sunk = (1.0, 0.3, 0.60, 0.0, 0.0, 0.0, 1.0)  # 2.5 cm into the table top
    assert world.collision(start(robot, glass=sunk)) is None
    np.testing.assert_allclose(world.body_pose("glass"), sunk, atol=1e-6)


def test_body_poses_are_urdf_frames_not_centres_of_mass(
    robot: RobotModel, world: PybulletWorld
) -> None:
    # the glass's origin is its bottom centre; its centre of mass is 4.8 cm higher
    with PybulletWorld(robot, scene_bodies(), acm_samples=ACM_SAMPLES) as fresh:
        lo, hi = fresh.body_aabb("glass")  # as loaded
        np.testing.assert_allclose(fresh.body_pose("glass"), GLASS_ON_TABLE, atol=1e-6)
    assert lo[2] == pytest.approx(0.625, abs=0.005) and hi[2] == pytest.approx(0.745, abs=0.005)
    moved = (0.2, -1.5, 0.3, 0.0, 0.0, 0.0, 1.0)
    world.apply(start(robot, glass=moved))
    np.testing.assert_allclose(world.body_pose("glass"), moved, atol=1e-6)
    lo, hi = world.body_aabb("glass")
    np.testing.assert_allclose(lo, [0.17, -1.53, 0.3], atol=0.005)
    np.testing.assert_allclose(hi, [0.23, -1.47, 0.42], atol=0.005)
    # tipped over onto its side (+90 deg about x): the glass extends along -y from its origin
    tipped = (0.2, -1.5, 0.3, *matrix_to_pose(xyzrpy_to_matrix((0, 0, 0, math.pi / 2, 0, 0)))[3:])
    world.apply(start(robot, glass=tipped))
    lo, hi = world.body_aabb("glass")
    np.testing.assert_allclose([lo[1], hi[1]], [-1.62, -1.5], atol=0.005)


def test_the_hand_hitting_a_free_glass_is_reported(robot: RobotModel, world: PybulletWorld) -> None:
    world.apply(start(robot))
    T_glass = world.link_transform("hcsp_tool") @ xyzrpy_to_matrix((0, 0, 0.06, math.pi, 0, 0))
    reason = world.collision(start(robot, glass=matrix_to_pose(T_glass), gripper=[0.02]))
    assert reason is not None and "collides with glass" in reason


# -- attachments ---------------------------------------------------------------------------

# a glass held from above, centred between the fingers, upright (glass z = -tool z)
T_TOOL_GLASS = xyzrpy_to_matrix((0.0, 0.0, 0.06, math.pi, 0.0, 0.0))


def holding(robot: RobotModel, T_link_obj=T_TOOL_GLASS, **parts) -> State:
    return start(robot, **parts).attach(Attachment("glass", "hcsp_tool", T_link_obj))


def test_attached_glass_moves_with_the_hand(robot: RobotModel, world: PybulletWorld) -> None:
    for arm in (robot.ready_arm, (0.4, -0.3, 0.2, -2.2, 0.3, 2.0, 0.1)):
        state = holding(robot, arm=arm, base=(0.3, -1.0, 0.8), gripper=[0.03])
        world.apply(state)
        expected = world.link_transform("hcsp_tool") @ T_TOOL_GLASS
        np.testing.assert_allclose(pose_to_matrix(world.body_pose("glass")), expected, atol=1e-6)
        # the geometry is there too: the glass's centre is 6 cm up its axis from its origin
        lo, hi = world.body_aabb("glass")
        centre = expected[:3, 3] + 0.06 * expected[:3, 2]
        np.testing.assert_allclose((lo + hi) / 2, centre, atol=2e-3)
        assert np.linalg.norm(world.body_pose("glass")[:3] - GLASS_ON_TABLE[:3]) > 0.5


def test_the_fingers_touching_the_attached_glass_are_not_collisions(
    robot: RobotModel, world: PybulletWorld
) -> None:
    state = holding(robot, gripper=[0.02])  # fingers 1 cm inside the glass wall
    assert world.collision(state) is None
    placed = world.link_transform("hcsp_tool") @ T_TOOL_GLASS
    free = start(robot, gripper=[0.02], glass=matrix_to_pose(placed))
    reason = world.collision(free)  # the same placement, not held: the hand hits it
    assert reason is not None and "collides with glass" in reason
    # and once released again the glass is back to being a plain obstacle
    assert world.collision(start(robot)) is None


def test_attached_glass_hitting_a_table_is_reported(
    robot: RobotModel, world: PybulletWorld
) -> None:
    # beside the table's long edge, facing it; the glass hangs 0.19 m below the tool
    low = xyzrpy_to_matrix((0.1, 0.0, 0.19, math.pi, 0.0, 0.0))
    base = (1.5, -0.9, math.pi / 2)
    assert world.collision(start(robot, base=base)) is None
    reason = world.collision(holding(robot, low, base=base))
    assert reason is not None and reason.startswith("attached glass collides with table_1")
    assert world.collision(holding(robot, base=base)) is None  # held higher: free


def test_attached_glass_collides_with_the_rest_of_the_robot(
    robot: RobotModel, world: PybulletWorld
) -> None:
    # ready arm: the tool is at (0.427, 0, 0.787) pointing down; put the glass into the base
    into_base = xyzrpy_to_matrix((-0.227, 0.0, 0.587, math.pi, 0.0, 0.0))
    reason = world.collision(holding(robot, into_base))
    assert reason is not None and reason.startswith("attached glass collides with base_link")


# -- paths -----------------------------------------------------------------------------------


def test_path_collision_finds_a_collision_inside_a_segment(
    robot: RobotModel, world: PybulletWorld
) -> None:
    state = start(robot, arm=robot.tuck_arm)
    ends = np.array([[0.0, -0.0, 0.0], [3.0, 0.0, 0.0]])  # drives through the table
    assert world.collision(state.with_parts(base=ends[0])) is None
    assert world.collision(state.with_parts(base=ends[1])) is None
    reason = world.path_collision(state, "base", ends)
    assert reason is not None and reason.startswith("segment 0") and "table_1" in reason
    around = np.array([[0.0, 0.0, 0.0], [0.0, -1.0, 0.0], [3.0, -1.0, 0.0], [3.0, 0.0, 0.0]])
    assert world.path_collision(state, "base", around) is None


def test_path_collision_steps_at_the_resolution(robot: RobotModel, world: PybulletWorld) -> None:
    state = start(robot)
    a = np.array(robot.ready_arm)
    b = a + np.array([0.3, 0.0, 0.0, 0.0, 0.0, 0.0, -0.1])
    world.reset_counters()
    assert world.path_collision(state, "arm", np.stack([a, b]), resolution=0.02) is None
    assert world.checks == 1 + 15  # first waypoint + ceil(0.3 / 0.02) steps
    assert world.check_seconds > 0
    world.reset_counters()
    assert world.checks == 0 and world.check_seconds == 0.0
    reason = world.path_collision(state, "arm", np.stack([a, np.array(FOLDED_INTO_BASE)]))
    assert reason is not None and "self-collision" in reason
    reason = world.path_collision(state, "gripper", np.array([0.04, 0.0]))
    assert reason is None
    assert world.group_checker(state, "gripper")(0.02) is None  # a bare opening works too
    with pytest.raises(ValueError, match="waypoints"):
        world.path_collision(state, "arm", np.zeros((0, 7)))


def test_group_checker_agrees_with_collision_and_survives_interleaving(
    robot: RobotModel, world: PybulletWorld
) -> None:
    rng = np.random.default_rng(3)
    lo = np.array([robot.joint_limits[j][0] for j in robot.arm_joints])
    hi = np.array([robot.joint_limits[j][1] for j in robot.arm_joints])
    configs = rng.uniform(lo, hi, size=(150, 7))
    state = holding(robot, base=(0.35, 0.0, 0.0))
    check = world.group_checker(state, "arm")
    direct = [world.collision(state.with_parts(arm=q)) for q in configs]
    via_checker = []
    for q in configs:
        via_checker.append(check(q))
        world.collision(start(robot, base=(-3.0, 2.0, 1.0)))  # someone else moves the robot
    assert via_checker == direct
    assert 10 < sum(r is None for r in direct) < 140  # a mix of free and colliding
    assert any(r and "table_1" in r for r in direct)
    shuffled = [world.collision(state.with_parts(arm=configs[i])) for i in rng.permutation(150)]
    assert sorted(map(str, shuffled)) == sorted(map(str, direct))  # no history effects


def test_query_rates(robot: RobotModel, world: PybulletWorld) -> None:
    rng = np.random.default_rng(0)
    lo = np.array([robot.joint_limits[j][0] for j in robot.arm_joints])
    hi = np.array([robot.joint_limits[j][1] for j in robot.arm_joints])
    configs = rng.uniform(lo, hi, size=(1000, 7))
    states = [start(robot, arm=q) for q in configs]
    raw = max(raw_query_rate(world, configs) for _ in range(2))
    batched = max(raw_query_rate(world, configs, batched=True) for _ in range(2))
    checked = max(checked_query_rate(world, states) for _ in range(2))
    assert raw > 1000 and checked >= 0.8 * raw
    assert checked >= 0.5 * batched  # the Python overhead over a bare batched loop is small
    assert world.collision(start(robot)) is None  # the world is consistent after raw loops


# -- bad input -------------------------------------------------------------------------------


def test_unknown_names_are_one_line_errors(robot: RobotModel, world: PybulletWorld) -> None:
    with pytest.raises(ValueError, match="panda_link99"):
        world.link_transform("panda_link99")
    with pytest.raises(KeyError, match="elbow"):
        world.set_joints({"elbow": 0.1})
    with pytest.raises(KeyError, match="teapot"):
        world.body_pose("teapot")
    with pytest.raises(KeyError, match="teapot"):
        world.collision(start(robot).attach(Attachment("teapot", "hcsp_tool", np.eye(4))))
    with pytest.raises(ValueError, match="wrist"):
        world.collision(start(robot).attach(Attachment("glass", "wrist", np.eye(4))))
    with pytest.raises(ValueError, match="group"):
        world.group_checker(start(robot), "legs")
    assert world.collision(start(robot)) is None  # still usable


def test_missing_files_are_named(robot: RobotModel, tmp_path: Path) -> None:
    missing = str(tmp_path / "nothing.urdf")
    with pytest.raises(FileNotFoundError, match=r"nothing\.urdf"):
        PybulletWorld(robot, [BodySpec("x", missing, (0, 0, 0, 0, 0, 0, 1))])
    bad = tmp_path / "bad.urdf"
    bad.write_text(
        "<robot name='b'><link name='l'><collision><geometry>"
        "<mesh filename='gone.obj'/></geometry></collision></link></robot>"
    )
    with pytest.raises(FileNotFoundError, match=r"gone\.obj"):
        PybulletWorld(robot, [BodySpec("x", str(bad), (0, 0, 0, 0, 0, 0, 1))])
    with pytest.raises(ValueError, match="twice"):
        PybulletWorld(robot, [BodySpec("x", TABLE, (0, 0, 0, 0, 0, 0, 1))] * 2)
