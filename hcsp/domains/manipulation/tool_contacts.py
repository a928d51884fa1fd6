"""IK rejections that hold for every solution of one tool pose.

IK with restarts (:meth:`hcsp.domains.manipulation.kinematics.ArmIK.solve`) tries up
to 8 arm configurations for one tool pose and rejects each solution that is
in collision. Some collisions do not depend on which solution it is: the
links rigidly carried with the tool (the wrist, hand and fingers, at a fixed
gripper opening: ``RobotModel.gripper_links``) and every held object sit
where the tool pose puts them, whatever the other joints do. When such a body
is deep in the environment, every other solution is rejected too, and the
remaining restarts are wasted — on table clearing they were most of the IK
time (a held plate against a glass, a hand inside a neighbour).

Two solutions of one target both lie within the IK tolerances of it, so their
tool poses differ by at most ``slack_m`` in position and ``slack_rad`` in
rotation (twice the tolerances). Under that change of the tool pose no point
of a carried body at distance ``r`` from the tool origin moves more than
``slack_m + slack_rad * r``, and the signed distance between two bodies
changes by no more than the farthest move of any of their points. A contact
deeper than the world's tolerance plus that move (``r`` taken as the farthest
corner of the carried link's bounding box) therefore holds for all of them.
"""

from __future__ import annotations

import numpy as np

from hcsp.domains.manipulation.quiet_pybullet import pb
from hcsp.domains.manipulation.world import PybulletWorld


def carried_by_tool(world: PybulletWorld, body: int, link: int) -> bool:
    """Is pybullet's ``(body, link)`` placed by the tool pose alone (gripper fixed)?"""
    if body == world.robot_id:
        names = world.robot.gripper_links
        return any(world.link_index.get(name) == link for name in names)
    return any(world.body_ids.get(name) == body for name in world.attached)


def blocked_at_tool_pose(world: PybulletWorld, *, slack_m: float, slack_rad: float) -> bool:
    """Does the last query's deepest contact hold for every tool pose this close?

    True when the world's last collision (``world.last_contact``) is between a
    body carried by the tool and the environment (not the robot, not another
    held object), deeper than ``world.tolerance`` plus the farthest any point
    of the carried link can move when the tool moves by up to ``slack_m``
    (m) and turns by up to ``slack_rad`` (rad) about its origin.
    """
    c = world.last_contact
    if c is None:
        return False
    sides = ((c[1], c[3]), (c[2], c[4]))
    carried = [carried_by_tool(world, b, li) for b, li in sides]
    if carried[0] == carried[1]:
        return False
    held, other = (sides[0], sides[1]) if carried[0] else (sides[1], sides[0])
    if other[0] == world.robot_id:
        return False
    cid = world.client_id
    lo, hi = (np.asarray(v) for v in pb.getAABB(held[0], held[1], physicsClientId=cid))
    corners = np.array([[x, y, z] for x in (lo[0], hi[0]) for y in (lo[1], hi[1])
                        for z in (lo[2], hi[2])])
    tool = world.link_transform(world.robot.tool_link)[:3, 3]
    reach_m = float(np.linalg.norm(corners - tool, axis=1).max())
    return -float(c[8]) > world.tolerance + slack_m + slack_rad * reach_m
