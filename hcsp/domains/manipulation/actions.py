"""The manipulation planning actions of thesis §3.2, plus grasp and release.

In this framework every expansion samples a target and plans the edge to it,
so the thesis's meta actions that *delegate* edges to a configuration
planning action (pose, sampled pose set, TSR) are primitives holding a
:class:`ConfigurationPlanner` — the motion planner is an object handed to
the action, as in MoveIt Task Constructor — and differ in how they generate
the target configuration:

* :class:`ConfigurationPlanningAction` (§3.2.1): a goal set of configurations
  of one group (e.g. the arm's tuck configurations);
* :class:`PoseAction` (§3.2.2): one tool pose, through IK;
* :class:`SampledPoseSetAction` (§3.2.3): a pose drawn from a registered
  sampler (grasps, placements, base poses), through IK for the arm;
* :class:`TSRAction` (§3.2.4): a pose drawn from a Task Space Region, the edge
  optionally constrained to keep a (second) TSR;
* :class:`HandMovementAction` (§3.2.5): the fingers to an opening;
* :class:`GraspAction`, :class:`ReleaseAction`: virtual steps attaching an
  object at its current relative transform, and letting it go.

Failures (no IK solution, a colliding goal, a planner timeout) are failed
edges with their reason, never exceptions out of the search.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import replace
from typing import Any

import numpy as np

from hcsp.core.action import ExpansionContext, PlanResult, PrimitiveAction, Sample
from hcsp.core.state import Attachment, State
from hcsp.core.trajectory import Trajectory
from hcsp.domains.manipulation.domain import ManipulationWorld, MotionSettings
from hcsp.domains.manipulation.motion import plan_motion
from hcsp.domains.manipulation.samplers import SampleFailure, SamplerType
from hcsp.domains.manipulation.shortening import PendingShortening, shorten_pending
from hcsp.domains.manipulation.transforms import invert, pose_to_matrix
from hcsp.domains.manipulation.tsr import TSR

ConstraintFn = Callable[[np.ndarray], float]


def _seed(rng: np.random.Generator) -> int:
    return int(rng.integers(0, 2**31 - 1))


class ConfigurationPlanner:
    """Plans one group's edge with OMPL (the thesis's configuration planning action).

    Args:
        world: the manipulation world.
        group: ``"base"`` (SE(2)) or ``"arm"`` (joint space).
        settings: planner name, time limit, simplification, resolutions.
    """

    def __init__(self, world: ManipulationWorld, group: str, settings: MotionSettings) -> None:
        world.space(group)  # validates the group
        self.world = world
        self.group = group
        self.settings = settings

    def plan(
        self,
        source: State,
        target: State,
        rng: np.random.Generator,
        *,
        constraint: ConstraintFn | None = None,
        constraint_tolerance: float = 1e-3,
        defer_shortening: bool = False,
    ) -> PlanResult:
        """The edge of this group from ``source`` to ``target`` (the rest of the state fixed).

        ``defer_shortening`` (ignored with a ``constraint``): return the
        unshortened path when it passes the re-check, the shortening left in
        :attr:`PlanResult.shortening` for :meth:`shorten` (same final path).
        """
        s = self.settings
        space = self.world.space(self.group)
        t0 = time.perf_counter()
        result = plan_motion(
            space,
            np.asarray(source[self.group], dtype=float),
            np.asarray(target[self.group], dtype=float),
            self.world.checker(source, self.group),
            planner=s.planner,
            time_limit_s=s.time_limit_s,
            seed=_seed(rng),
            resolution=s.resolution,
            simplify=s.simplify,
            # simplification runs a bounded number of rounds; a generous clock keeps
            # its result independent of the machine's speed (determinism)
            simplify_time_s=10.0,
            max_step=s.max_step,
            max_checks=s.max_checks,
            planner_range=s.range,
            constraint=constraint,
            constraint_tol=constraint_tolerance,
            defer_shortening=defer_shortening and constraint is None,
            free_filter=self.world.free_filter(source, self.group),
        )
        self.world.stats.motion_calls += 1
        self.world.stats.motion_seconds += time.perf_counter() - t0
        self.world.stats.simplify_seconds += result.shorten_time_s
        if not result.ok or result.path is None:
            return PlanResult(False, reason=result.reason)
        traj = Trajectory(self.group, result.path, duration_s=path_duration(result.path))
        reached = self.world.with_group(target, self.group, result.path[-1])
        return PlanResult(True, traj, reached=reached, shortening=result.pending)

    def shorten(self, source: State, pending: PendingShortening) -> Trajectory | None:
        """The deferred shortening of an edge from ``source``: the shortened
        trajectory, or None when it failed the re-check (the unshortened stands)."""
        t0 = time.perf_counter()
        result = shorten_pending(self.world.space(self.group), pending,
                                 self.world.checker(source, self.group))
        self.world.stats.motion_seconds += time.perf_counter() - t0
        self.world.stats.simplify_seconds += result.shorten_time_s
        if result.path is None:
            return None
        return Trajectory(self.group, result.path, duration_s=path_duration(result.path))


def path_duration(path: np.ndarray, *, speed: float = 0.5) -> float:
    """Execution time (s) at ``speed`` rad/s (or m/s) on the largest joint motion."""
    if len(path) < 2:
        return 0.0
    return float(np.abs(np.diff(path, axis=0)).max(axis=1).sum() / speed)


class _PlannedAction(PrimitiveAction):
    """A primitive whose edge is a configuration planning edge of one group."""

    def __init__(self, name: str, world: ManipulationWorld, group: str,
                 settings: MotionSettings) -> None:
        super().__init__(name)
        self.world = world
        self.group = group
        self.planner = ConfigurationPlanner(world, group, settings)

    def _target(self, source: State, q: np.ndarray) -> Sample:
        target = self.world.with_group(source, self.group, q)
        reason = self.world.checker(source, self.group)(np.asarray(q, dtype=float))
        if reason is not None:
            return Sample(None, f"goal configuration invalid: {reason}")
        return Sample(target)

    def _arm_target(self, source: State, T_world_tool: np.ndarray,
                    rng: np.random.Generator) -> Sample:
        """IK for a world tool pose with the base fixed, then a collision check."""
        T_arm_tool = invert(self.world.T_world_arm(source)) @ T_world_tool
        check = self.world.checker(source, self.group)
        t0 = time.perf_counter()
        ik = self.world.ik.solve(T_arm_tool, rng, q_seed=np.asarray(source["arm"]), accept=check,
                                 conclusive=self.world.tool_pose_blocked)
        self.world.stats.ik_calls += 1
        self.world.stats.ik_seconds += time.perf_counter() - t0
        if ik.q is None:
            return Sample(None, ik.reason)
        return Sample(self.world.with_group(source, self.group, ik.q))

    def plan(self, source: State, target: State, rng: np.random.Generator,
             ctx: ExpansionContext) -> PlanResult:
        return self.planner.plan(source, target, rng, defer_shortening=ctx.defer_shortening)

    def shorten(self, source: State, shortening: Any) -> Trajectory | None:
        if not isinstance(shortening, PendingShortening):
            raise TypeError(f"{self.name}: cannot shorten {type(shortening).__name__}")
        return self.planner.shorten(source, shortening)


class ConfigurationPlanningAction(_PlannedAction):
    """§3.2.1: plan one group to one of a set of goal configurations.

    Args:
        goals: the goal set, shape ``(n, dof)``; each expansion picks one
            uniformly and perturbs it by up to ``jitter`` (rad or m) per joint.
    """

    type_name = "plan_configuration"

    def __init__(self, name: str, world: ManipulationWorld, group: str,
                 goals: Sequence[Sequence[float]], settings: MotionSettings, *,
                 jitter: float = 0.0) -> None:
        super().__init__(name, world, group, settings)
        space = world.space(group)
        self.goals = np.asarray(goals, dtype=float).reshape(len(goals), -1)
        if self.goals.shape[1] != len(space.names):
            raise ValueError(
                f"goals of group {group!r} have {len(space.names)} values, "
                f"got {self.goals.shape[1]}"
            )
        self.jitter = float(jitter)

    def sample(self, source: State, rng: np.random.Generator, ctx: ExpansionContext) -> Sample:
        q = self.goals[int(rng.integers(len(self.goals)))].copy()
        if self.jitter > 0:
            q = q + rng.uniform(-self.jitter, self.jitter, q.shape)
            if self.group != "base":  # the base's theta is unbounded
                space = self.world.space(self.group)
                q = np.clip(q, space.lower, space.upper)
        return self._target(source, q)


class PoseAction(_PlannedAction):
    """§3.2.2: move the arm so the tool reaches one pose.

    Args:
        T_frame_tool: the tool pose (4x4) in ``frame``.
        frame: ``"world"`` or the name of a body (its current pose).
    """

    type_name = "pose"

    def __init__(self, name: str, world: ManipulationWorld, T_frame_tool: np.ndarray,
                 settings: MotionSettings, *, frame: str = "world") -> None:
        super().__init__(name, world, "arm", settings)
        self.T_frame_tool = np.asarray(T_frame_tool, dtype=float)
        self.frame = frame

    def sample(self, source: State, rng: np.random.Generator, ctx: ExpansionContext) -> Sample:
        T_world_frame = self.world.frame_pose(source, self.frame)
        return self._arm_target(source, T_world_frame @ self.T_frame_tool, rng)


class SampledPoseSetAction(_PlannedAction):
    """§3.2.3: a pose from a registered sampler; an arm pose via IK, a base pose directly."""

    type_name = "sampled_pose_set"

    def __init__(self, name: str, world: ManipulationWorld, sampler: SamplerType,
                 params: Mapping[str, Any], settings: MotionSettings) -> None:
        super().__init__(name, world, "base" if sampler.kind == "base" else "arm", settings)
        self.sampler = sampler
        self.params = dict(params)

    def sample(self, source: State, rng: np.random.Generator, ctx: ExpansionContext) -> Sample:
        try:
            pose = self.sampler.fn(self.world, source, rng, self.params)
        except SampleFailure as exc:
            return Sample(None, f"{self.sampler.name}: {exc}")
        if self.group == "base":
            return self._target(source, pose)
        return self._arm_target(source, pose, rng)


class TSRAction(_PlannedAction):
    """§3.2.4: a tool pose sampled from a TSR; optionally keep ``path_tsr`` along the edge.

    Args:
        goal_tsr: where the tool must end (frames in ``frame``).
        frame: ``"world"`` or a body whose current pose ``goal_tsr.T0_w`` is relative to.
        path_tsr: a region (world frame) the tool must stay in on the whole edge.
    """

    type_name = "tsr"

    def __init__(self, name: str, world: ManipulationWorld, goal_tsr: TSR,
                 settings: MotionSettings, *, frame: str = "world",
                 path_tsr: TSR | None = None, tolerance: float = 1e-3) -> None:
        super().__init__(name, world, "arm", settings)
        self.goal_tsr = goal_tsr
        self.frame = frame
        self.path_tsr = path_tsr
        self.tolerance = float(tolerance)

    def _goal(self, state: State) -> TSR:
        if self.frame == "world":
            return self.goal_tsr
        T = self.world.frame_pose(state, self.frame)
        return replace(self.goal_tsr, T0_w=T @ self.goal_tsr.T0_w)

    def sample(self, source: State, rng: np.random.Generator, ctx: ExpansionContext) -> Sample:
        return self._arm_target(source, self._goal(source).sample(rng), rng)

    def plan(self, source: State, target: State, rng: np.random.Generator,
             ctx: ExpansionContext) -> PlanResult:
        if self.path_tsr is None:
            return self.planner.plan(source, target, rng, defer_shortening=ctx.defer_shortening)
        T_world_arm = self.world.T_world_arm(source)
        tsr, fk = self.path_tsr, self.world.ik.fk

        def constraint(q: np.ndarray) -> float:
            return tsr.distance(T_world_arm @ fk(q))

        return self.planner.plan(source, target, rng, constraint=constraint,
                                 constraint_tolerance=self.tolerance)


class HandMovementAction(PrimitiveAction):
    """§3.2.5: move the gripper drive to an opening, collision-checked.

    The path is a straight line of the drive (the other gripper joints follow it),
    checked every ``resolution`` and cut into steps of at most ``max_step``; both
    default to fractions of the drive's range (1/20 and 1/8: 2 mm and 5 mm for the
    Panda's 0.04 m), and the motion takes 0.8 s for the whole range.
    """

    type_name = "hand"

    def __init__(self, name: str, world: ManipulationWorld, opening: float, *,
                 resolution: float | None = None, max_step: float | None = None,
                 onto: str | None = None) -> None:
        super().__init__(name)
        self.world = world
        self.opening = float(opening)
        #: close towards ``opening`` but stop before the fingers touch this object
        self.onto = onto
        lo, hi = world.robot.gripper_range
        self.resolution = (hi - lo) / 20 if resolution is None else resolution
        self.max_step = (hi - lo) / 8 if max_step is None else max_step
        self.speed = (hi - lo) * 1.25

    def sample(self, source: State, rng: np.random.Generator, ctx: ExpansionContext) -> Sample:
        if self.onto is None:
            return Sample(source.with_parts(gripper=np.array([self.opening])))
        return self._close_onto(source)

    def _close_onto(self, source: State) -> Sample:
        """Step the drive towards ``opening``; stop one step before ``onto`` is touched."""
        a = float(source["gripper"][0])
        n = max(1, int(np.ceil(abs(self.opening - a) / self.resolution)))
        check = self.world.collision.group_checker(source, "gripper")
        last = a
        for value in np.linspace(a, self.opening, n + 1)[1:]:
            reason = check(np.array([value]))
            if reason is not None:
                if self.onto not in reason:
                    return Sample(None, reason)
                if last == a:
                    return Sample(None, f"the fingers touch {self.onto} already: {reason}")
                break
            last = float(value)
        else:
            return Sample(None, f"the fingers closed to {self.opening:.4g} without touching "
                                f"{self.onto}")
        return Sample(source.with_parts(gripper=np.array([last])))

    def plan(self, source: State, target: State, rng: np.random.Generator,
             ctx: ExpansionContext) -> PlanResult:
        a, b = float(source["gripper"][0]), float(target["gripper"][0])
        n = max(1, int(np.ceil(abs(b - a) / self.max_step)))
        path = np.linspace(a, b, n + 1).reshape(-1, 1)
        reason = self.world.collision.path_collision(source, "gripper", path,
                                                     resolution=self.resolution)
        if reason is not None:
            return PlanResult(False, reason=reason)
        return PlanResult(True, Trajectory("gripper", path, duration_s=abs(b - a) / self.speed))


class GraspAction(PrimitiveAction):
    """Virtual: attach ``obj`` to the tool at the relative transform it has now."""

    type_name = "grasp"

    def __init__(self, name: str, world: ManipulationWorld, obj: str, *,
                 max_distance: float = 0.05) -> None:
        super().__init__(name)
        world.object_info(obj)
        self.world = world
        self.obj = obj
        self.max_distance = float(max_distance)

    def sample(self, source: State, rng: np.random.Generator, ctx: ExpansionContext) -> Sample:
        if self.obj in source.attachments:
            return Sample(None, f"{self.obj} is already held")
        T_world_tool = self.world.T_world_tool(source)
        T_world_obj = pose_to_matrix(self.world.object_pose(source, self.obj))
        T_tool_obj = invert(T_world_tool) @ T_world_obj
        info = self.world.object_info(self.obj)
        # distance from the tool frame to the object's axis segment
        local = T_tool_obj[:3, :3].T @ -T_tool_obj[:3, 3]
        along = float(np.clip(local[2], 0.0, info.height))
        off = float(np.linalg.norm(local - np.array([0.0, 0.0, along])))
        if off > self.max_distance:
            return Sample(None, f"{self.obj} is {off:.3f} m from the tool, more than "
                                f"{self.max_distance} m")
        link = self.world.robot.tool_link
        return Sample(source.attach(Attachment(self.obj, link, T_tool_obj)))

    def plan(self, source: State, target: State, rng: np.random.Generator,
             ctx: ExpansionContext) -> PlanResult:
        return PlanResult(True, Trajectory.virtual_step("grasp"))


class ReleaseAction(PrimitiveAction):
    """Virtual: let go of ``obj``, leaving it where the hand holds it."""

    type_name = "release"

    def __init__(self, name: str, world: ManipulationWorld, obj: str) -> None:
        super().__init__(name)
        world.object_info(obj)
        self.world = world
        self.obj = obj

    def sample(self, source: State, rng: np.random.Generator, ctx: ExpansionContext) -> Sample:
        if self.obj not in source.attachments:
            return Sample(None, f"{self.obj} is not held")
        pose = self.world.object_pose(source, self.obj)
        return Sample(source.detach(self.obj).with_parts(**{self.obj: pose}))

    def plan(self, source: State, target: State, rng: np.random.Generator,
             ctx: ExpansionContext) -> PlanResult:
        return PlanResult(True, Trajectory.virtual_step("release"))
