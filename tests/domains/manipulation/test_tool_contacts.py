"""IK stops early when the tool pose itself collides (hcsp.domains.manipulation.tool_contacts)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from hcsp.domains.manipulation.tool_contacts import carried_by_tool
from hcsp.domains.manipulation.transforms import invert, xyzrpy_to_matrix
from hcsp.scene import Scene
from tests.domains.manipulation.small_scene import small_scene


@pytest.fixture(scope="module")
def scene() -> Scene:
    return small_scene()


def _target(scene: Scene, z: float) -> np.ndarray:
    """A tool pose pointing down over table_1 (top at z = 0.625), in the arm's frame."""
    T_world_tool = xyzrpy_to_matrix((0.6, 0.0, z, math.pi, 0.0, 0.0))
    return invert(scene.world.T_world_arm(scene.start_state)) @ T_world_tool


@pytest.mark.parametrize("z", [0.60, 0.56])
def test_fingers_inside_the_table_end_ik_at_the_first_solution(scene: Scene, z: float) -> None:
    w, src = scene.world, scene.start_state
    check = w.checker(src, "arm")
    q_seed = np.asarray(src["arm"])
    quick_rng, full_rng = np.random.default_rng(1), np.random.default_rng(1)
    quick = w.ik.solve(_target(scene, z), quick_rng, q_seed=q_seed, accept=check,
                       conclusive=w.tool_pose_blocked)
    full = w.ik.solve(_target(scene, z), full_rng, q_seed=q_seed, accept=check)
    assert quick.q is None and quick.attempts < 8
    assert "the tool pose itself collides" in quick.reason
    assert "panda_leftfinger collides with table_1" in quick.reason
    # every restart really is rejected, and the generator ends where the full search's does
    assert full.q is None and full.attempts == 8 and "all invalid" in full.reason
    assert quick_rng.bit_generator.state == full_rng.bit_generator.state


def test_a_free_tool_pose_still_gets_its_solution(scene: Scene) -> None:
    w, src = scene.world, scene.start_state
    ik = w.ik.solve(_target(scene, 0.80), np.random.default_rng(1),
                    q_seed=np.asarray(src["arm"]), accept=w.checker(src, "arm"),
                    conclusive=w.tool_pose_blocked)
    assert ik.q is not None
    assert not w.tool_pose_blocked(0.0, 0.0)  # the last check was free


def test_the_contact_must_be_deeper_than_the_slack_can_move_it(scene: Scene) -> None:
    w, src = scene.world, scene.start_state
    ik = w.ik.solve(_target(scene, 0.60), np.random.default_rng(1),
                    q_seed=np.asarray(src["arm"]), accept=w.checker(src, "arm"))
    assert ik.q is None  # the last check rejected a solution: a finger 35 mm into the table
    assert w.tool_pose_blocked(0.0, 0.0)
    assert w.tool_pose_blocked(0.01, 0.0)
    assert not w.tool_pose_blocked(0.05, 0.0)  # moved 5 cm it might be free
    assert not w.tool_pose_blocked(0.0, 1.0)  # so might it turned by a radian


def test_what_the_tool_carries(scene: Scene) -> None:
    world = scene.world.collision
    robot = world.robot_id
    for link in ("panda_link7", "panda_hand", "panda_leftfinger", "panda_rightfinger"):
        assert carried_by_tool(world, robot, world.link_index[link])
    for link in ("panda_link4", "panda_link6", "base_link"):
        assert not carried_by_tool(world, robot, world.link_index[link])
    assert not carried_by_tool(world, world.body_ids["glass"], -1)  # not held


def test_a_held_object_is_carried_and_its_deep_contact_is_conclusive(scene: Scene) -> None:
    from hcsp.core.state import Attachment

    w = scene.world
    T_tool_glass = xyzrpy_to_matrix((0.0, 0.0, 0.05, 0.0, 0.0, 0.0))
    held = scene.start_state.attach(Attachment("glass", w.robot.tool_link, T_tool_glass))
    check = w.checker(held, "arm")
    # the held glass hangs below the tool: 4 cm above the table top it is inside it
    ik = w.ik.solve(_target(scene, 0.665), np.random.default_rng(2),
                    q_seed=np.asarray(held["arm"]), accept=check,
                    conclusive=w.tool_pose_blocked)
    world = w.collision
    assert carried_by_tool(world, world.body_ids["glass"], -1)
    assert ik.q is None and "the tool pose itself collides" in ik.reason
    assert "attached glass collides with table_1" in ik.reason
