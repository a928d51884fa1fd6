"""Where the robot stands: a shipped robot with a fixed base at the benchmark's base pose.

The benchmark asks for the authors' PR2 base pose with ``movebase false``. The
shipped arms are smaller than a PR2, so the arm is mounted at the base pose's
x, y and heading, at the middle of the heights (searched in 5 cm steps) from which every
workspace target has an IK solution: every movable object's template grasps
at its start pose (12 turns each) and every placement-region centre the goal
names, holding the object there. When no height reaches them all, the
robot gets a planar base instead (the reason is reported).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

#: the order tried when the objects are grasped from above: the WSG 50 first (its short
#: hand reaches under low ceilings, it opens wide enough for 8 cm blocks; the Panda's
#: 8 cm does not)
FROM_ABOVE = ("kuka_iiwa", "panda", "xarm6", "kuka_iiwa_slim")
#: the order tried when they are grasped from the side: the slim hand first (a side grasp
#: puts the hand between the neighbouring objects at their height, where the WSG 50's
#: 14 cm wide body and the Panda's hand collide with them)
FROM_THE_SIDE = ("kuka_iiwa_slim", "kuka_iiwa", "panda", "xarm6")
#: shipped robots the importer may use
ROBOTS = tuple(sorted(FROM_ABOVE))


def robot_order(approaches: Sequence[np.ndarray]) -> tuple[str, ...]:
    """The robots to try for grasps approaching along ``approaches`` (world unit vectors):
    :data:`FROM_THE_SIDE` when most of them are within 60 degrees of horizontal, else
    :data:`FROM_ABOVE`."""
    side = sum(abs(float(a[2])) < 0.5 for a in approaches)
    return FROM_THE_SIDE if side * 2 > len(approaches) else FROM_ABOVE


@dataclass(frozen=True)
class Target:
    """A workspace target: any one of ``poses`` (4x4 world tool poses) must be reachable."""

    label: str
    poses: tuple[np.ndarray, ...]


@dataclass(frozen=True)
class Choice:
    """The robot's placement: fixed at ``T_world_mount`` or planar, and why."""

    robot: str
    fixed: bool
    T_world_mount: np.ndarray
    reached: int
    targets: int
    reason: str
    #: every mount (4x4) from which IK (collisions ignored) reaches all targets
    mounts: tuple[np.ndarray, ...] = ()
    #: the farthest the arm's tool gets horizontally from the arm's base (m)
    reach: float = float("nan")


def _arm_ik(name: str):  # -> ArmIK, RobotModel
    from hcsp.domains.manipulation.kinematics import ArmIK
    from hcsp.domains.manipulation.robot import load_robot

    robot = load_robot(name)
    lo = np.array([robot.joint_limits[j][0] for j in robot.arm_joints])
    hi = np.array([robot.joint_limits[j][1] for j in robot.arm_joints])
    return ArmIK(robot.arm_urdf, robot.arm_joints, robot.hand_link, robot.T_hand_tool, lo, hi)


def _reached(ik, T_world_arm: np.ndarray, targets: Sequence[Target],
             rng: np.random.Generator) -> list[str]:
    """Labels of the targets with no IK solution from an arm base at ``T_world_arm``."""
    T_arm_world = np.linalg.inv(T_world_arm)
    missed = []
    for t in targets:
        if not any(ik.solve(T_arm_world @ T, rng, restarts=3).q is not None for T in t.poses):
            missed.append(t.label)
    return missed


def _arm_reach(ik) -> float:
    """The farthest (m) the tool gets horizontally from the arm's base, over 2,000 random
    configurations."""
    rng = np.random.default_rng(0)
    return max(float(np.hypot(*ik.fk(rng.uniform(ik.lower, ik.upper))[:2, 3]))
               for _ in range(2000))


def _beyond_reach(reach: float, T_world_base: np.ndarray,
                  targets: Sequence[Target]) -> list[str]:
    """Targets horizontally farther from the base than ``reach`` plus 5 %."""
    reach *= 1.05
    xy = T_world_base[:2, 3]
    return [t.label for t in targets
            if min(float(np.linalg.norm(T[:2, 3] - xy)) for T in t.poses) > reach]


def choose(targets: Sequence[Target], T_world_base: np.ndarray, *, robot: str | None,
           order: Sequence[str] = FROM_ABOVE, heights: Sequence[float] | None = None,
           seed: int = 0) -> Choice:
    """The first robot (``robot``, else ``order``) reaching every target with a fixed base
    at some mount height; else the first one on a planar base."""
    yaw = math.atan2(T_world_base[1, 0], T_world_base[0, 0])
    z = [float(T[2, 3]) for t in targets for T in t.poses]
    if heights is None:
        heights = np.arange(min(z) - 0.6, max(z) + 0.05, 0.05)
    candidates = [robot] if robot else list(order)
    best: tuple[int, str, float, list[str], float] | None = None
    for name in candidates:
        ik = _arm_ik(name)
        good: list[np.ndarray] = []
        try:
            reach = _arm_reach(ik)
            far = _beyond_reach(reach, T_world_base, targets)
            if far:  # no height helps: skip the IK search
                if best is None:
                    best = (len(targets) - len(far), name, float("nan"), far, reach)
                continue
            for h in heights:
                T = np.eye(4)
                T[:3, :3] = [[math.cos(yaw), -math.sin(yaw), 0], [math.sin(yaw), math.cos(yaw), 0],
                             [0, 0, 1]]
                T[:3, 3] = (T_world_base[0, 3], T_world_base[1, 3], h)
                missed = _reached(ik, T, targets, np.random.default_rng(seed))
                if not missed:
                    good.append(T)
                    continue
                if best is None or len(targets) - len(missed) > best[0]:
                    best = (len(targets) - len(missed), name, float(h), missed, reach)
        finally:
            ik.close()
        if good:  # the middle of the heights that reach everything
            T = good[len(good) // 2]
            return Choice(name, True, T, len(targets), len(targets),
                          f"{name} fixed at the benchmark's base x, y, heading, mounted at "
                          f"z = {T[2, 3]:.2f} m (reaching every target from "
                          f"{good[0][2, 3]:.2f} to {good[-1][2, 3]:.2f} m)", tuple(good), reach)
    assert best is not None
    reached, name, h, missed, reach = best
    where = (f"beyond {name}'s reach from the base pose" if math.isnan(h) else
             f"best: {name} at z = {h:.2f} m")
    T = np.eye(4)
    T[:3, 3] = (T_world_base[0, 3], T_world_base[1, 3], 0.0)
    return Choice(name, False, T, reached, len(targets),
                  f"no fixed mount reaches the workspace ({where}: {reached} of "
                  f"{len(targets)} targets reached; out of reach: "
                  f"{', '.join(missed[:4])}{' ...' if len(missed) > 4 else ''}): planar base",
                  reach=reach)
