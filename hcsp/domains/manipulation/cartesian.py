"""Straight-line tool motions: the tool translated along a line, orientation kept.

A *Cartesian* edge moves the arm so the tool frame follows the straight
segment from where it is to where it is plus ``offset`` (world frame, m),
without turning. It is the constrained edge of the table-clearing slide
(thesis §4.3: the plate stays flat on the table while it is pushed) and of a
straight lift. Unlike a TSR-constrained sampling planner (which would have
to hit a zero-volume constraint by rejection), it is solved directly:

1. cut the segment into ``ceil(|offset| / step_m)`` equal steps;
2. at each step solve IK for the tool pose from the previous step's joints
   (one seeded attempt, so the solution stays on the same IK branch), with
   tight tolerances (``position_tolerance_m``, ``rotation_tolerance_rad``);
3. reject a step whose joints move more than ``max_joint_step`` (rad) — a
   branch jump or a singularity, not a straight motion;
4. collision-check each step's joint-space segment at ``resolution`` with
   the world's arm checker, held objects following the hand (so a held plate
   that hits a glass fails the edge, naming both).

The result is densified so no joint moves more than ``max_step`` between
rows (like every planned edge). Failures are one-line reasons saying how far
along the line (m and %) the motion got.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np

from hcsp.core.state import State
from hcsp.domains.manipulation.domain import ManipulationWorld
from hcsp.domains.manipulation.edges import check_path
from hcsp.domains.manipulation.motion_paths import interpolate
from hcsp.domains.manipulation.transforms import invert


@dataclass(frozen=True)
class LineSettings:
    """How a straight-line tool motion is solved and checked.

    Attributes:
        step_m: largest tool displacement between IK solutions (m).
        max_joint_step: largest joint change (rad) allowed between two
            consecutive IK solutions.
        position_tolerance_m, rotation_tolerance_rad: IK accuracy at every step.
        resolution: collision-check step in joint space (rad; None: the
            world's motion settings).
        max_step: largest joint change between output rows (rad; None: the
            world's motion settings).
    """

    step_m: float = 0.01
    max_joint_step: float = 0.2
    position_tolerance_m: float = 2e-4
    rotation_tolerance_rad: float = 2e-3
    resolution: float | None = None
    max_step: float | None = None

    def __post_init__(self) -> None:
        for name in ("step_m", "max_joint_step", "position_tolerance_m",
                     "rotation_tolerance_rad"):
            if not getattr(self, name) > 0:
                raise ValueError(f"{name} must be > 0, got {getattr(self, name)}")


@dataclass(frozen=True)
class LineResult:
    """Outcome of a straight-line tool motion.

    Attributes:
        ok: the whole line was solved and is collision-free.
        path: arm joints (rad), shape ``(k, 7)``, from the source's arm to the
            end of the line (None on failure).
        reason: why not (one line), "" on success.
        fraction: share of the line solved and checked before a failure (0 .. 1).
    """

    ok: bool
    path: np.ndarray | None = None
    reason: str = ""
    fraction: float = 0.0


def line_tool_poses(T_start: np.ndarray, offset: np.ndarray, *, step_m: float) -> np.ndarray:
    """Tool poses (n + 1, 4, 4) along the line from ``T_start`` by ``offset`` (world, m),
    orientation fixed, ``n = ceil(|offset| / step_m)`` equal steps (at least 1)."""
    offset = np.asarray(offset, dtype=float).reshape(3)
    n = max(1, math.ceil(float(np.linalg.norm(offset)) / step_m))
    poses = np.repeat(np.asarray(T_start, dtype=float)[None], n + 1, axis=0)
    poses[:, :3, 3] += np.linspace(0.0, 1.0, n + 1)[:, None] * offset
    return poses


def plan_line(
    world: ManipulationWorld,
    source: State,
    offset: np.ndarray,
    rng: np.random.Generator,
    *,
    settings: LineSettings | None = None,
) -> LineResult:
    """Move the tool from its pose in ``source`` by ``offset`` (world frame, m) in a straight
    line without turning; the base, the gripper and unheld objects stay as in ``source``.

    Deterministic: every IK call is one attempt seeded by the previous step's
    joints, so ``rng`` (required by the IK interface) is never drawn from.
    """
    s = settings or LineSettings()
    motion = world.motion
    resolution = s.resolution if s.resolution is not None else motion.resolution
    max_step = s.max_step if s.max_step is not None else motion.max_step
    offset = np.asarray(offset, dtype=float).reshape(3)
    length = float(np.linalg.norm(offset))
    poses = line_tool_poses(world.T_world_tool(source), offset, step_m=s.step_m)
    T_arm_world = invert(world.T_world_arm(source))
    check = world.checker(source, "arm")
    q_prev = np.asarray(source["arm"], dtype=float)
    rows = [q_prev]
    n = len(poses) - 1

    def where(i: int) -> str:
        return f"{(i - 1) / n * length:.3f} m of {length:.3f} m ({100 * (i - 1) / n:.0f} %)"

    reason = check(q_prev)
    if reason is not None:
        return LineResult(False, reason=f"the start is invalid: {reason}")
    for i in range(1, n + 1):
        t0 = time.perf_counter()
        ik = world.ik.solve(T_arm_world @ poses[i], rng, q_seed=q_prev, restarts=1,
                            position_tolerance_m=s.position_tolerance_m,
                            rotation_tolerance_rad=s.rotation_tolerance_rad)
        world.stats.ik_calls += 1
        world.stats.ik_seconds += time.perf_counter() - t0
        if ik.q is None:
            return LineResult(False, reason=f"straight line: no IK after {where(i)}: {ik.reason}",
                              fraction=(i - 1) / n)
        jump = float(np.max(np.abs(ik.q - q_prev)))
        if jump > s.max_joint_step:
            return LineResult(
                False, fraction=(i - 1) / n,
                reason=f"straight line: the arm would jump {jump:.2f} rad (more than "
                       f"{s.max_joint_step:g}) after {where(i)}: a singularity or joint limit",
            )
        reason = check_path(check, np.stack([q_prev, ik.q]), resolution=resolution)
        if reason is not None:
            return LineResult(False, reason=f"straight line: collision after {where(i)}: {reason}",
                              fraction=(i - 1) / n)
        rows.append(ik.q)
        q_prev = ik.q
    path = interpolate(world.space("arm"), np.stack(rows), max_step=max_step)
    return LineResult(True, path=path, fraction=1.0)
