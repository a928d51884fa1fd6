"""Each manipulation action of §3.2 on its own, in a small scene with real pybullet and OMPL."""

from __future__ import annotations

import math

import numpy as np
import pytest

from hcsp.core.action import ExpansionContext
from hcsp.core.state import State
from hcsp.domains.manipulation.transforms import pose_to_matrix, rotation_angle, xyzrpy_to_matrix
from hcsp.scene import Scene
from tests.domains.manipulation.small_scene import BASE, small_scene

CTX = ExpansionContext(node_id=1, iteration=1)


def _expand(scene: Scene, source: State, seed: int, tries: int = 20):
    """Sample and plan through the scene's root action until an edge succeeds."""
    rng = np.random.default_rng(seed)
    reasons = []
    for _ in range(tries):
        sample = scene.root.sample(source, rng, CTX)
        if sample.target is None:
            reasons.append(sample.reason)
            continue
        result = scene.root.plan(source, sample.target, rng, CTX)
        if result.ok:
            return sample, result
        reasons.append(result.reason)
    raise AssertionError(f"no edge in {tries} tries: {reasons}")


def _assert_trajectory_free(scene: Scene, source: State, result, *, max_step: float = 0.05):
    traj = result.trajectory
    w = scene.world
    assert np.array_equal(traj.waypoints[0], np.asarray(source[traj.group]))
    assert np.array_equal(traj.waypoints[-1], np.asarray(result.reached[traj.group]))
    steps = np.abs(np.diff(traj.waypoints, axis=0))
    assert steps.max() <= max_step + 1e-12
    check = w.checker(source, traj.group)
    for q in traj.waypoints:
        assert check(q) is None


@pytest.fixture(scope="module")
def arm_scene() -> Scene:
    return small_scene(
        {"type": "plan_configuration", "name": "ready",
         "params": {"group": "arm", "goal": "ready"}}
    )


def test_configuration_planning_reaches_a_goal_of_its_set(arm_scene: Scene) -> None:
    _, result = _expand(arm_scene, arm_scene.start_state, 0)
    robot = arm_scene.world.robot
    assert np.allclose(result.reached["arm"], robot.ready_arm)
    assert result.trajectory.group == "arm" and len(result.trajectory.waypoints) > 2
    _assert_trajectory_free(arm_scene, arm_scene.start_state, result)


def test_base_planning_in_se2_goes_around_the_table() -> None:
    # from the +x side of table_1 to its -x side: the straight line crosses the table
    goal = [-1.4, 0.0, 0.0]
    scene = small_scene(
        {"type": "plan_configuration", "name": "drive",
         "params": {"group": "base", "configs": [goal], "time_limit": 5.0}}
    )
    _, result = _expand(scene, scene.start_state, 1)
    path = result.trajectory.waypoints
    assert np.allclose(path[-1][:2], goal[:2])
    # the goal heading up to a multiple of 2 pi; theta stays continuous
    assert abs(math.remainder(path[-1][2] - goal[2], 2 * math.pi)) < 1e-9
    assert np.abs(np.diff(path[:, 2])).max() <= 0.05 + 1e-12
    # it detours: some waypoint is outside the table's y extent (|y| > 0.5)
    assert np.abs(path[:, 1]).max() > 0.5
    _assert_trajectory_free(scene, scene.start_state, result)


def test_configuration_goal_in_collision_is_a_failed_sample() -> None:
    # a base configuration inside table_1's slab height: the arm hits the table
    scene = small_scene(
        {"type": "plan_configuration", "name": "drive",
         "params": {"group": "base", "configs": [[0.0, 0.0, 0.0]]}}
    )
    sample = scene.root.sample(scene.start_state, np.random.default_rng(0), CTX)
    assert sample.target is None
    assert "goal configuration invalid" in sample.reason and "table_1" in sample.reason


def test_pose_action_puts_the_tool_at_the_pose() -> None:
    # above the table edge in front of the robot, tool pointing down
    pose = [0.75, 0.25, 0.85, math.pi, 0.0, 0.0]
    scene = small_scene({"type": "pose", "name": "above", "params": {"pose": pose}})
    _, result = _expand(scene, scene.start_state, 2)
    T = scene.world.T_world_tool(result.reached)
    target = xyzrpy_to_matrix(pose)
    assert np.linalg.norm(T[:3, 3] - target[:3, 3]) < 2e-3
    assert rotation_angle(T[:3, :3], target[:3, :3]) < 2e-2
    _assert_trajectory_free(scene, scene.start_state, result)


def test_pose_out_of_reach_fails_with_the_ik_reason() -> None:
    scene = small_scene({"type": "pose", "name": "far", "params": {"pose": [5, 5, 1, 0, 0, 0]}})
    sample = scene.root.sample(scene.start_state, np.random.default_rng(0), CTX)
    assert sample.target is None and "IK" in sample.reason


def test_sampled_side_grasp_surrounds_the_glass() -> None:
    scene = small_scene(
        {"type": "sampled_pose_set", "name": "reach",
         "params": {"sampler": "side_grasp", "args": {"object": "glass"}}}
    )
    _, result = _expand(scene, scene.start_state, 3)
    T = scene.world.T_world_tool(result.reached)
    glass = pose_to_matrix(scene.start_state["glass"])
    axis_offset = np.linalg.norm(T[:2, 3] - glass[:2, 3])
    assert axis_offset < 3e-3  # on the glass's axis
    assert 0.0 < T[2, 3] - glass[2, 3] < 0.12  # between its bottom and top
    assert abs(T[2, 2]) < 0.02  # approaching horizontally
    _assert_trajectory_free(scene, scene.start_state, result)


def test_base_sampler_faces_the_target_from_outside_the_table() -> None:
    scene = small_scene(
        {"type": "sampled_pose_set", "name": "drive",
         "params": {"sampler": "base_near", "args": {"target": "glass"}, "time_limit": 5.0}}
    )
    _, result = _expand(scene, scene.start_state, 4)
    x, y, theta = result.reached["base"]
    d = np.hypot(0.55 - x, 0.25 - y)
    assert 0.55 - 1e-9 <= d <= 0.75 + 1e-9
    bearing = math.atan2(0.25 - y, 0.55 - x)
    assert abs(math.remainder(theta - bearing, 2 * math.pi)) <= 0.4 + 1e-9
    assert not (abs(x) < 0.75 + 0.28 and abs(y) < 0.5 + 0.28)  # the footprint is off the table


def _tsr_scene(z_min: float) -> Scene:
    """Goal: the tool above the table edge, pointing down, anywhere in a 10 x 10 cm
    square; path: the tool never below ``z_min`` (m), pointing anywhere."""
    big, angles = [-10, 10], [-math.pi, math.pi]
    return small_scene(
        {"type": "tsr", "name": "tsr",
         "params": {
             "T0_w": [0.75, 0.25, 0.85, math.pi, 0, 0],
             "Bw": [[-0.05, 0.05], [-0.05, 0.05], [0, 0], [0, 0], [0, 0], [-0.5, 0.5]],
             "path_tsr": {"Bw": [big, big, [z_min, 10], angles, angles, angles]},
         }}
    )


def test_tsr_action_samples_inside_and_keeps_the_path_region() -> None:
    scene = _tsr_scene(0.7)
    action = scene.root
    start = scene.start_state
    start_z = scene.world.T_world_tool(start)[2, 3]
    assert start_z > 0.7  # the tuck configuration starts inside the path region
    _, result = _expand(scene, start, 5)
    T = scene.world.T_world_tool(result.reached)
    assert action.goal_tsr.distance(T) < 5e-3
    T_world_arm = scene.world.T_world_arm(start)
    for q in result.trajectory.waypoints:
        tool = T_world_arm @ scene.world.ik.fk(q)
        assert tool[2, 3] >= 0.7 - 1e-3


def test_hand_closing_onto_nothing_succeeds_and_into_an_obstacle_fails() -> None:
    scene = small_scene({"type": "hand", "name": "close", "params": {"opening": 0.0}})
    _, result = _expand(scene, scene.start_state, 0, tries=1)
    path = result.trajectory.waypoints
    assert path[0, 0] == 0.04 and path[-1, 0] == 0.0
    assert np.abs(np.diff(path[:, 0])).max() <= 5e-3 + 1e-12
    # the hand around the glass (a side grasp) closing fully squeezes the glass
    grasp = small_scene(
        {"type": "sampled_pose_set", "name": "reach",
         "params": {"sampler": "side_grasp", "args": {"object": "glass"}}}
    )
    _, reach = _expand(grasp, grasp.start_state, 3)
    rng = np.random.default_rng(0)
    at_glass = reach.reached
    sample = scene.root.sample(at_glass, rng, CTX)
    fail = scene.root.plan(at_glass, sample.target, rng, CTX)
    assert not fail.ok and "finger" in fail.reason and "glass" in fail.reason


def _grasped(seed: int = 3) -> tuple[Scene, State]:
    """A state with the hand around the glass, fingers closed on it, glass held."""
    reach = small_scene(
        {"type": "sampled_pose_set", "name": "reach",
         "params": {"sampler": "side_grasp", "args": {"object": "glass"}}}
    )
    _, result = _expand(reach, reach.start_state, seed)
    closed = result.reached.with_parts(gripper=np.array([0.034]))
    grasp = small_scene({"type": "grasp", "name": "grasp", "params": {"object": "glass"}})
    sample = grasp.root.sample(closed, np.random.default_rng(0), CTX)
    assert sample.target is not None, sample.reason
    assert grasp.root.plan(closed, sample.target, np.random.default_rng(0), CTX).trajectory.virtual
    return grasp, sample.target


def test_grasp_attaches_and_the_glass_moves_with_the_hand() -> None:
    scene, held = _grasped()
    w = scene.world
    att = held.attachments["glass"]
    assert att.link == w.robot.tool_link
    # the glass did not move when grasped
    assert np.allclose(w.object_pose(held, "glass"), held["glass"], atol=1e-9)
    # move the shoulder: the glass follows the tool rigidly
    moved = w.with_group(held, "arm", np.asarray(held["arm"]) + np.array([0.3, 0, 0, 0, 0, 0, 0]))
    T_tool = w.T_world_tool(moved)
    T_glass = pose_to_matrix(moved["glass"])
    assert np.allclose(T_tool @ att.T_link_obj, T_glass, atol=1e-9)
    assert np.linalg.norm(T_glass[:3, 3] - pose_to_matrix(held["glass"])[:3, 3]) > 0.05
    # the collision world places the held glass there too
    w.collision.apply(moved)
    assert np.allclose(w.collision.body_pose("glass")[:3], moved["glass"][:3], atol=1e-6)


def test_grasp_far_from_the_object_fails_with_the_distance() -> None:
    scene = small_scene({"type": "grasp", "name": "grasp", "params": {"object": "glass"}})
    sample = scene.root.sample(scene.start_state, np.random.default_rng(0), CTX)
    assert sample.target is None and "from the tool" in sample.reason


def test_release_leaves_the_object_where_the_hand_holds_it() -> None:
    scene, held = _grasped()
    release = small_scene({"type": "release", "name": "release", "params": {"object": "glass"}})
    q = np.asarray(held["arm"]) + np.array([0.2, 0, 0, 0, 0, 0, 0])
    moved = scene.world.with_group(held, "arm", q)
    sample = release.root.sample(moved, np.random.default_rng(0), CTX)
    assert "glass" not in sample.target.attachments
    assert np.allclose(sample.target["glass"], moved["glass"])
    again = release.root.sample(sample.target, np.random.default_rng(0), CTX)
    assert again.target is None and "not held" in again.reason


def test_start_base_is_where_the_scene_puts_it() -> None:
    scene = small_scene()
    assert np.allclose(scene.start_state["base"], BASE)
    assert np.allclose(scene.start_state["arm"], scene.world.robot.tuck_arm)


def test_tsr_path_region_the_start_violates_fails_the_edge() -> None:
    scene = _tsr_scene(2.0)
    rng = np.random.default_rng(0)
    for _ in range(20):
        sample = scene.root.sample(scene.start_state, rng, CTX)
        if sample.target is not None:
            break
    result = scene.root.plan(scene.start_state, sample.target, rng, CTX)
    assert not result.ok and "constraint" in result.reason



def _base_near(scene: Scene, seed: int, **args):
    """One draw of the base_near sampler in ``scene``'s start state (SampleFailure when it
    finds nothing)."""
    from hcsp.domains.manipulation.samplers import sampler

    spec = sampler("base_near")
    params = {p.name: p.default for p in spec.params} | args
    return spec.fn(scene.world, scene.start_state, np.random.default_rng(seed), params)


def test_base_sampler_scan_finds_the_clear_part_of_a_ring_mostly_over_the_table() -> None:
    from hcsp.domains.manipulation.samplers import SampleFailure

    scene = small_scene()
    mw, state = scene.world, scene.start_state
    ring = {"target": "glass", "distance_min": 0.3, "distance_max": 0.8, "tries": 1}
    misses = 0
    for seed in range(30):
        try:
            _base_near(scene, seed, **ring)
        except SampleFailure:
            misses += 1
    assert misses > 0  # one rejection try lands on the table now and then
    collides = mw.checker(state, "base")
    for seed in range(30):
        x, y, theta = _base_near(scene, seed, scan=True, **ring)
        assert 0.3 - 1e-9 <= np.hypot(x - 0.55, y - 0.25) <= 0.8 + 1e-9
        assert mw.base_footprint_clear(x, y, theta, clearance=0.02)
        assert collides(np.array([x, y, theta])) is None


def test_base_sampler_keeps_the_base_inside_the_floor_it_starts_on() -> None:
    """A static body whose outline holds the start base (a floor plate, an arena) encloses
    it: no base pose outside that outline, where the base could never drive."""
    scene = small_scene(bodies=[
        *small_scene().data["domain"]["params"]["bodies"],
        {"name": "floor", "box": [4.0, 4.0, 0.01], "pose": [0, 0, -0.011, 0, 0, 0]}])
    mw = scene.world
    assert "floor" in mw.enclosures
    half = mw.robot.base_half_extent
    for seed in range(40):
        x, y, theta = _base_near(scene, seed, target="glass", distance_min=0.4,
                                 distance_max=2.0, scan=True)
        c, s = math.cos(theta), math.sin(theta)
        for dx, dy in ((-half, -half), (half, -half), (half, half), (-half, half)):
            assert abs(x + c * dx - s * dy) <= 2.0 and abs(y + s * dx + c * dy) <= 2.0
