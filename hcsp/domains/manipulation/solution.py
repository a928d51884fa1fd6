"""A solution as replayable data: URDFs, body poses and a dense joint trajectory.

:func:`export_solution` turns the path from the root to a goal node into the
``"solution"`` record ``hcsp plan --json`` writes for manipulation scenes, so
an outside program can replay it knowing nothing of hcsp: load
``robot_urdf`` (with a fixed base: its root is the world) and every ``world``
body (a URDF body's ``urdf`` and ``scale``; a primitive or mesh body's
``shape``: kind, sizes or mesh file and scale, colour, mass, collision kind and
the generated ``collision_file`` of a mesh, see
:func:`~hcsp.domains.manipulation.bodies.shape_record`), then set each
waypoint's joints (URDF joint names, every gripper joint included; a planar
base's x, y, theta are joints too) and object poses. ``robot_allowed_pairs``
lists the robot link pairs the planner never checks against each other (the
allowed-collision set) and ``robot_holding_links`` the links a held object may
touch.
Poses are ``[x, y, z, qx, qy, qz, qw]`` in the world frame (metres);
``t`` is seconds from the start. Consecutive waypoints differ by at most the
motion settings' ``max_step`` in every joint (0.05 rad or m by default).
"""

from __future__ import annotations

import os
from typing import TYPE_CHECKING, Any

import numpy as np

from hcsp.core.state import State
from hcsp.core.tree import TrajectoryTree
from hcsp.domains.manipulation.assets import REPO_ROOT
from hcsp.domains.manipulation.bodies import shape_record

if TYPE_CHECKING:
    from hcsp.domains.manipulation.domain import ManipulationWorld
    from hcsp.domains.manipulation.world import BodySpec

#: joint speed (rad/s or m/s) used to time waypoints.
SPEED = 0.5


def _path_text(path: str) -> str:
    """Repo-relative for files inside the repository, absolute otherwise."""
    root = REPO_ROOT
    absolute = os.path.abspath(path)
    try:
        rel = os.path.relpath(absolute, root)
    except ValueError:
        return absolute
    return absolute if rel.startswith("..") else rel


def joint_values(world: ManipulationWorld, state: State) -> dict[str, float]:
    """URDF joint name -> value for the robot parts of ``state``."""
    return {name: float(v[0]) for name, v in joint_value_columns(world, [state]).items()}


def joint_value_columns(world: ManipulationWorld, states: list[State]) -> dict[str, np.ndarray]:
    """URDF joint name -> its value in each of ``states`` ``(n,)``, read part by part."""
    r = world.robot
    n = len(states)
    out: dict[str, np.ndarray] = {}
    for names, part in ((r.base_joints, "base"), (r.arm_joints, "arm")):
        if names:
            block = np.array([s[part] for s in states], dtype=float).reshape(n, len(names))
            for k, name in enumerate(names):
                out[name] = block[:, k]
    out.update(r.gripper_values(np.array([s["gripper"][0] for s in states], dtype=float)))
    return out


def _waypoint(world: ManipulationWorld, state: State, t: float) -> dict[str, Any]:
    return {
        "t": round(t, 6),
        "joints": joint_values(world, state),
        "objects": {n: [float(v) for v in world.object_pose(state, n)] for n in world.movable},
        "attached": {
            n: (state.attachments[n].link if n in state.attachments else None)
            for n in world.movable
        },
    }


def _body_record(body: BodySpec) -> dict[str, Any]:
    """A ``world`` entry: ``urdf`` and ``scale`` for a URDF body, ``shape`` (see
    :func:`~hcsp.domains.manipulation.bodies.shape_record`) for a primitive or mesh."""
    out: dict[str, Any] = {"name": body.name}
    if body.shape is None:
        out["urdf"] = _path_text(body.urdf)
    else:
        out["shape"] = shape_record(body.shape, _path_text)
    out["pose"] = [float(v) for v in body.pose]
    if body.shape is None:
        out["scale"] = float(body.scale)
    out["movable"] = bool(body.movable)
    return out


def export_solution(
    world: ManipulationWorld, tree: TrajectoryTree, node_ids: list[int]
) -> dict[str, Any]:
    """The replay record of the solution path ``node_ids`` (root first)."""
    if not node_ids:
        raise ValueError("no solution to export")
    waypoints: list[dict[str, Any]] = []
    segments: list[dict[str, Any]] = []
    state = tree[node_ids[0]].state
    t = 0.0
    waypoints.append(_waypoint(world, state, t))
    for node_id in node_ids[1:]:
        node = tree[node_id]
        start = len(waypoints) - 1
        traj = node.trajectory
        if traj is not None and not traj.virtual and len(traj.waypoints):
            q_prev = np.asarray(state[traj.group], dtype=float)
            for q in traj.waypoints[1:]:
                t += float(np.abs(q - q_prev).max()) / SPEED
                q_prev = q
                waypoints.append(_waypoint(world, world.with_group(state, traj.group, q), t))
        # the node's own state closes the segment (attachment changes show here)
        final = _waypoint(world, node.state, t)
        if final != waypoints[-1]:
            waypoints.append(final)
        state = node.state
        segments.append(
            {
                "action": node.action_path[-1] if node.action_path else "",
                "action_path": list(node.action_path),
                "node": node_id,
                "start": start,
                "end": len(waypoints) - 1,
            }
        )
    collision = world.collision
    return {
        "robot_urdf": _path_text(world.robot.urdf_path),
        # what the planner allowed, for a replay that knows nothing of the robot: link
        # pairs never checked against each other (the ACM), links a held object may touch
        "robot_allowed_pairs": [list(p) for p in sorted(collision.allowed_pairs)],
        "robot_holding_links": list(world.robot.gripper_links),
        "world": [_body_record(b) for b in world.bodies.values()],
        "waypoints": waypoints,
        "segments": segments,
    }
