"""The manipulation domain's world: robot, bodies, collision checking, IK, motion settings.

:class:`ManipulationWorld` is what the manipulation actions (§3.2) and the
pose samplers share. It wraps the pybullet collision world
(:class:`~hcsp.domains.manipulation.world.PybulletWorld`), the arm IK
(:class:`~hcsp.domains.manipulation.kinematics.ArmIK`) and the scene's bodies.

State layout (the parts of a :class:`~hcsp.core.state.State`):

* ``"base"``: ``(x, y, theta)`` of the planar base link in the world, metres
  and radians; theta is continuous (not wrapped) along a trajectory; absent
  for a robot on a fixed base;
* ``"arm"``: the arm chain's joints (rad, or m for prismatic ones; 7 for the Panda);
* ``"gripper"``: ``(g,)``, the gripper's drive joint value (the Panda: the opening
  of each finger, m, 0 .. 0.04); the other gripper joints follow it;
* one part per movable object: its world pose ``(x, y, z, qx, qy, qz, qw)``
  (of its base frame; for the generated objects the bottom centre). While an
  object is held (a state attachment to the tool link) its part is kept equal
  to the pose the hand carries it at.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from hcsp.core.state import State
from hcsp.core.tree import TrajectoryTree
from hcsp.domains.manipulation.affordances import Affordances
from hcsp.domains.manipulation.kinematics import ArmIK
from hcsp.domains.manipulation.motion import JointSpace
from hcsp.domains.manipulation.robot import RobotModel
from hcsp.domains.manipulation.tool_contacts import blocked_at_tool_pose
from hcsp.domains.manipulation.transforms import (
    invert,
    matrices_to_quats,
    matrix_to_pose,
    pose_to_matrix,
    se2_to_matrix,
)
from hcsp.domains.manipulation.world import GROUPS, BodySpec, PybulletWorld


@dataclass(frozen=True)
class MotionSettings:
    """Defaults of the configuration planning edges (overridable per action).

    Attributes:
        planner: OMPL geometric planner name (``rrtconnect``, ``prm``, ...).
        time_limit_s: wall-clock limit of one planner call (s).
        simplify: shorten paths after planning.
        resolution: edge collision-checking resolution: no joint moves more
            than this (rad or m) between checked configurations.
        max_step: trajectory waypoints are at most this far apart per joint.
        max_checks: validity checks one planner call may make: a budget that,
            unlike the time limit, does not depend on the machine's speed, so
            a failure is the same failure in every run (None: time only).
        range: the longest motion RRT-Connect (and the other tree-growing
            planners) adds at once, in the planned space's metric (rad for the
            arm; None: OMPL's, a fifth of the space's extent: 2.7 rad for the
            arm's 7 joints, whose long extensions in clutter mostly end in a
            collision after many checks).
    """

    planner: str = "rrtconnect"
    time_limit_s: float = 5.0
    simplify: bool = True
    resolution: float = 0.02
    max_step: float = 0.05
    max_checks: int | None = 20000
    range: float | None = 0.5


@dataclass(frozen=True)
class ObjectInfo:
    """Size of a movable object (from its collision shape at the start pose).

    Attributes:
        name: the body's name.
        height: extent along its z axis above its base frame (m).
        radius: half its larger horizontal extent (m).
    """

    name: str
    height: float
    radius: float


@dataclass(frozen=True)
class Surface:
    """The top of a static body: an axis-aligned rectangle.

    Attributes:
        name: the body's name.
        T_world_top: frame at the centre of the top, z up (4x4).
        half_x, half_y: half extents of the top (m).
    """

    name: str
    T_world_top: np.ndarray
    half_x: float
    half_y: float


@dataclass
class BackendStats:
    """Where planning time goes (accumulated; :meth:`reset` to start over).

    Attributes:
        motion_calls, motion_seconds: OMPL planner calls and wall time inside
            them (s), path simplification and re-checking included.
        simplify_seconds: the part of ``motion_seconds`` spent by OMPL shortening
            found paths (s; :attr:`~hcsp.domains.manipulation.motion.MotionResult.shorten_time_s`):
            work that decides neither whether an edge succeeds nor where it
            ends, while the unshortened path passes the re-check.
        ik_calls, ik_seconds: IK queries and wall time (s), their collision
            checks included.
    """

    motion_calls: int = 0
    motion_seconds: float = 0.0
    simplify_seconds: float = 0.0
    ik_calls: int = 0
    ik_seconds: float = 0.0

    def reset(self) -> None:
        self.motion_calls = self.ik_calls = 0
        self.motion_seconds = self.simplify_seconds = self.ik_seconds = 0.0


@dataclass
class ManipulationWorld:
    """A mobile manipulator among static bodies and movable objects.

    Attributes:
        robot: the composed robot model.
        bodies: every body by name, as the scene declares it.
        collision: the pybullet collision world.
        ik: the arm IK solver.
        motion: default motion planning settings.
        workspace: ``(xmin, xmax, ymin, ymax)`` the base may drive in (m).
        source: the scene file (for messages and relative asset paths).
    """

    robot: RobotModel
    bodies: dict[str, BodySpec]
    collision: PybulletWorld
    ik: ArmIK
    motion: MotionSettings = field(default_factory=MotionSettings)
    workspace: tuple[float, float, float, float] = (-5.0, 5.0, -5.0, 5.0)
    source: str = ""
    stats: BackendStats = field(default_factory=BackendStats)
    #: static bodies around the robot's start (walls of a room or an arena): their
    #: outlines are not obstacles for :meth:`base_footprint_clear` (the exact check sees
    #: the walls themselves)
    enclosures: frozenset[str] = frozenset()
    _objects: dict[str, ObjectInfo] = field(default_factory=dict)
    _surfaces: dict[str, Surface] = field(default_factory=dict)

    def __post_init__(self) -> None:
        for name, spec in self.bodies.items():
            lo, hi = self.collision.body_aabb(name)
            if spec.movable:
                z0 = spec.pose[2]
                self._objects[name] = ObjectInfo(
                    name, float(hi[2] - z0), float(max(hi[0] - lo[0], hi[1] - lo[1]) / 2)
                )
            else:
                T = np.eye(4)
                T[:3, 3] = ((lo[0] + hi[0]) / 2, (lo[1] + hi[1]) / 2, hi[2])
                self._surfaces[name] = Surface(
                    name, T, float(hi[0] - lo[0]) / 2, float(hi[1] - lo[1]) / 2
                )

    # -- lookups --------------------------------------------------------------

    @property
    def movable(self) -> tuple[str, ...]:
        return tuple(n for n, b in self.bodies.items() if b.movable)

    def object_info(self, name: str) -> ObjectInfo:
        if name not in self._objects:
            raise KeyError(f"unknown movable object {name!r} (known: {', '.join(self._objects)})")
        return self._objects[name]

    def affordances(self, name: str) -> Affordances:
        """A body's declared grasps, placement region and placements (empty when none)."""
        if name not in self.bodies:
            raise KeyError(f"unknown body {name!r} (known: {', '.join(self.bodies)})")
        return self.bodies[name].affordances or Affordances()

    def surface(self, name: str) -> Surface:
        if name not in self._surfaces:
            raise KeyError(f"unknown static body {name!r} (known: {', '.join(self._surfaces)})")
        return self._surfaces[name]

    def space(self, group: str) -> JointSpace:
        """The joint space a group is planned in (SE(2) for the base)."""
        r = self.robot
        if group == "base":
            if r.fixed_base:
                raise ValueError(f"the robot {r.name!r} has a fixed base: no base group")
            x0, x1, y0, y1 = self.workspace
            return JointSpace(
                r.base_joints, np.array([x0, y0, -math.pi]), np.array([x1, y1, math.pi]), "se2"
            )
        if group == "arm":
            lim = [r.joint_limits[j] for j in r.arm_joints]
            return JointSpace(r.arm_joints, np.array([a for a, _ in lim]),
                              np.array([b for _, b in lim]))
        if group == "gripper":
            lo, hi = r.gripper_range
            return JointSpace((r.gripper_joints[0],), np.array([lo]), np.array([hi]))
        raise ValueError(f"unknown group {group!r} (known: {', '.join(GROUPS)})")

    # -- kinematics -------------------------------------------------------------

    def T_world_base(self, state: State) -> np.ndarray:
        """Pose of the base link in the world: the state's ``base`` part (x, y, theta) for
        a planar base; the identity for a fixed one (its base frame is the world)."""
        if self.robot.fixed_base:
            return np.eye(4)
        x, y, theta = (float(v) for v in state["base"])
        return se2_to_matrix(x, y, theta)

    def T_world_arm(self, state: State) -> np.ndarray:
        """Pose of the arm's base link (``panda_link0`` for the Panda) in the world."""
        return self.T_world_base(state) @ self.robot.T_base_arm

    def T_world_tool(self, state: State) -> np.ndarray:
        """Pose of the tool frame in the world for the state's base and arm."""
        return self.T_world_arm(state) @ self.ik.fk(np.asarray(state["arm"]))

    def T_tool_link(self, link: str) -> np.ndarray:
        """Pose of a hand link in the tool frame (objects are held by the tool link)."""
        if link != self.robot.tool_link:
            raise ValueError(f"objects are held by {self.robot.tool_link!r}, not {link!r}")
        return np.eye(4)

    def object_pose(self, state: State, name: str) -> np.ndarray:
        """World pose 7-vector of a movable object (carried by the hand if held)."""
        att = state.attachments.get(name)
        if att is None:
            return np.asarray(state[name], dtype=float)
        T = self.T_world_tool(state) @ self.T_tool_link(att.link) @ att.T_link_obj
        return matrix_to_pose(T)

    def refresh_attached(self, state: State) -> State:
        """``state`` with every held object's part set to where the hand holds it."""
        if not state.attachments:
            return state
        return state.with_parts(**{n: self.object_pose(state, n) for n in state.attachments})

    def with_group(self, state: State, group: str, q: np.ndarray) -> State:
        """``state`` with ``group`` at ``q`` and held objects following the hand."""
        return self.refresh_attached(state.with_parts(**{group: np.asarray(q, dtype=float)}))

    def states_along(self, state: State, group: str, rows: np.ndarray) -> list[State]:
        """:meth:`with_group` of ``state`` at each row of ``rows`` ``(k, dof)``: the
        tool's forward kinematics of all rows at once for the held objects."""
        rows = np.array(rows, dtype=np.float64).reshape(len(rows), -1)
        rows.setflags(write=False)  # each state shares its row
        held = list(state.attachments.items())
        poses: dict[str, np.ndarray] = {}
        if held:
            T_world_tool = self._T_world_tool_along(state, group, rows)
            for name, att in held:
                T = T_world_tool @ (self.T_tool_link(att.link) @ att.T_link_obj)
                pose = np.concatenate([T[:, :3, 3], matrices_to_quats(T[:, :3, :3])], axis=1)
                pose.setflags(write=False)
                poses[name] = pose
        base = dict(state.parts)
        out = []
        for k in range(len(rows)):
            parts = dict(base)
            parts[group] = rows[k]
            for name, pose in poses.items():
                parts[name] = pose[k]
            out.append(State(parts, state.facts, state.attachments))
        return out

    def _T_world_tool_along(self, state: State, group: str, rows: np.ndarray) -> np.ndarray:
        """``(k, 4, 4)`` world tool poses with ``group`` at each row of ``rows``."""
        if group == "arm":
            return self.T_world_arm(state) @ self.ik.fk_batch(rows)
        T_arm_tool = self.ik.fk(np.asarray(state["arm"]))
        if group == "base" and not self.robot.fixed_base:
            T = np.zeros((len(rows), 4, 4))
            c, s = np.cos(rows[:, 2]), np.sin(rows[:, 2])
            T[:, 0, 0], T[:, 0, 1], T[:, 1, 0], T[:, 1, 1] = c, -s, s, c
            T[:, 0, 3], T[:, 1, 3], T[:, 2, 2], T[:, 3, 3] = rows[:, 0], rows[:, 1], 1.0, 1.0
            return (T @ self.robot.T_base_arm) @ T_arm_tool
        return np.broadcast_to(self.T_world_arm(state) @ T_arm_tool, (len(rows), 4, 4))

    def frame_pose(self, state: State, frame: str) -> np.ndarray:
        """4x4 world pose of a named frame in ``state``: ``"world"`` (identity), a
        movable object (where it is, carried or not) or a static body (where the
        scene puts it)."""
        if frame == "world":
            return np.eye(4)
        if frame in self.movable:
            return pose_to_matrix(self.object_pose(state, frame))
        return pose_to_matrix(self.bodies[frame].pose)

    # -- collision ----------------------------------------------------------------

    def checker(self, state: State, group: str) -> Callable[[np.ndarray], str | None]:
        """A validity function for ``group``'s configurations with the rest of ``state`` fixed.

        Returns a callable mapping a group configuration to None (free) or a
        one-line reason; it is what the motion planner calls.
        """
        return self.collision.group_checker(state, group)

    def tool_pose_problem(self, state: State, T_world_tool: np.ndarray,
                          rng: np.random.Generator, *, restarts: int = 4) -> str | None:
        """None when the arm (base as in ``state``) reaches the world tool pose without a
        collision (held objects carried along), else why not (one line)."""
        T_arm_tool = np.linalg.inv(self.T_world_arm(state)) @ T_world_tool
        ik = self.ik.solve(T_arm_tool, rng, restarts=restarts, q_seed=np.asarray(state["arm"]),
                           accept=self.checker(state, "arm"), conclusive=self.tool_pose_blocked)
        return None if ik.q is not None else ik.reason

    def tool_pose_blocked(self, slack_m: float, slack_rad: float) -> bool:
        """Does the last rejected check hold for every tool pose within the slack?

        The ``conclusive`` test of IK (:func:`~hcsp.domains.manipulation.tool_contacts.
        blocked_at_tool_pose`): the hand or a held object deep in the environment.
        """
        return blocked_at_tool_pose(self.collision, slack_m=slack_m, slack_rad=slack_rad)

    def base_footprint_clear(
        self, x: float, y: float, theta: float, *, clearance: float = 0.0
    ) -> bool:
        """Is the base's square footprint at ``(x, y, theta)`` clear of static bodies' outlines?

        A cheap 2-D test for samplers (the real check is the collision world):
        the footprint's corners and centre against every static body's
        axis-aligned outline grown by ``clearance``, and the outline corners
        against the footprint; inside the outline (shrunk by ``clearance``) of
        every enclosure, a body the base starts within (an arena's walls).
        """
        half = self.robot.base_half_extent + clearance
        c, s = math.cos(theta), math.sin(theta)
        corners = [
            (x + c * dx - s * dy, y + s * dx + c * dy)
            for dx, dy in ((-half, -half), (half, -half), (half, half), (-half, half), (0, 0))
        ]
        x0, x1, y0, y1 = self.workspace
        if not all(x0 <= px <= x1 and y0 <= py <= y1 for px, py in corners):
            return False
        for top in self._surfaces.values():
            cx, cy = top.T_world_top[:2, 3]
            if top.name in self.enclosures:  # the base starts inside: it stays inside
                hx, hy = top.half_x - clearance, top.half_y - clearance
                if not all(abs(px - cx) <= hx and abs(py - cy) <= hy for px, py in corners):
                    return False
                continue
            hx, hy = top.half_x + clearance, top.half_y + clearance
            if any(abs(px - cx) <= hx and abs(py - cy) <= hy for px, py in corners):
                return False
            T_base_world = invert(se2_to_matrix(x, y, theta))
            for ox, oy in ((cx - hx, cy - hy), (cx + hx, cy - hy), (cx + hx, cy + hy),
                           (cx - hx, cy + hy), (cx, cy)):
                lx, ly = (T_base_world @ np.array([ox, oy, 0.0, 1.0]))[:2]
                if abs(lx) <= half and abs(ly) <= half:
                    return False
        return True

    def export_solution(self, tree: TrajectoryTree, node_ids: list[int]) -> dict[str, Any]:
        """The replayable solution record (see :mod:`hcsp.domains.manipulation.solution`)."""
        from hcsp.domains.manipulation.solution import export_solution

        return export_solution(self, tree, node_ids)

    def close(self) -> None:
        self.collision.close()
        self.ik.close()


def start_state(
    world: ManipulationWorld,
    *,
    base: Sequence[float],
    arm: Sequence[float],
    gripper: float,
) -> State:
    """The start state: the robot's configuration and every movable body's declared pose."""
    parts: dict[str, np.ndarray] = {
        "base": np.asarray(base, dtype=float),
        "arm": np.asarray(arm, dtype=float),
        "gripper": np.array([float(gripper)]),
    }
    if world.robot.fixed_base:
        del parts["base"]
    for name in world.movable:
        parts[name] = np.asarray(world.bodies[name].pose, dtype=float)
    return State(parts)


