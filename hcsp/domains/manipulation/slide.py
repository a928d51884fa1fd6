"""Straight-line tool actions: a fixed Cartesian move and the slide of a held plate (§4.3).

Both are primitives whose edge is a :func:`~hcsp.domains.manipulation.cartesian.plan_line`
motion: the tool translates along a straight line without turning, the held
object (attached by a preceding :class:`~hcsp.domains.manipulation.actions.GraspAction`,
a virtual attach) moving with it and collision-checked at every step.

* :class:`CartesianMoveAction`: the tool by a fixed offset in the world or
  the tool frame (a lift after a grasp, a retreat after a release).
* :class:`SlideAction`: the thesis's *slide plate*: the held plate pushed
  along its table's top, at its height and upright, until it overhangs a
  chosen edge by a sampled amount. A glass in the way makes the edge fail
  with the collision as its reason (``attached plate collides with
  glass_2``), which is what sends the table-clearing repetition to move
  glasses first.

The target state comes from IK at the line's end (seeded with the source's
joints, then random restarts: a quick test that the end is reachable and
collision-free); the edge then solves the whole line, and the state it
reaches is the line's last configuration (on the source's IK branch).
"""

from __future__ import annotations

import time
from typing import Any

import numpy as np

from hcsp.core.action import ExpansionContext, PlanResult, PrimitiveAction, Sample
from hcsp.core.state import State
from hcsp.core.trajectory import Trajectory
from hcsp.domains.manipulation.actions import path_duration
from hcsp.domains.manipulation.cartesian import LineSettings, plan_line
from hcsp.domains.manipulation.domain import ManipulationWorld
from hcsp.domains.manipulation.tabletop import edge, slide_goal, support
from hcsp.domains.manipulation.transforms import invert


class _LineAction(PrimitiveAction):
    """A primitive whose edge is a straight-line tool motion by :meth:`_offset`."""

    def __init__(self, name: str, world: ManipulationWorld, *,
                 settings: LineSettings | None = None) -> None:
        super().__init__(name)
        self.world = world
        self.settings = settings or LineSettings()

    def _offset(self, source: State, target: State) -> np.ndarray:
        """The tool's world displacement (m) of the edge from ``source`` to ``target``."""
        raise NotImplementedError

    def _target(self, source: State, offset: np.ndarray, rng: np.random.Generator) -> Sample:
        """The state with the tool moved by ``offset`` (IK seeded by the source's joints)."""
        w = self.world
        T = w.T_world_tool(source)
        T[:3, 3] += offset
        t0 = time.perf_counter()
        ik = w.ik.solve(invert(w.T_world_arm(source)) @ T, rng,
                        q_seed=np.asarray(source["arm"]),
                        position_tolerance_m=self.settings.position_tolerance_m,
                        rotation_tolerance_rad=self.settings.rotation_tolerance_rad,
                        accept=w.checker(source, "arm"), conclusive=w.tool_pose_blocked)
        w.stats.ik_calls += 1
        w.stats.ik_seconds += time.perf_counter() - t0
        if ik.q is None:
            return Sample(None, f"the end of the straight line: {ik.reason}")
        return Sample(w.with_group(source, "arm", ik.q))

    def plan(self, source: State, target: State, rng: np.random.Generator,
             ctx: ExpansionContext) -> PlanResult:
        t0 = time.perf_counter()
        result = plan_line(self.world, source, self._offset(source, target), rng,
                           settings=self.settings)
        self.world.stats.motion_calls += 1
        self.world.stats.motion_seconds += time.perf_counter() - t0
        if not result.ok or result.path is None:
            return PlanResult(False, reason=result.reason)
        traj = Trajectory("arm", result.path, duration_s=path_duration(result.path))
        return PlanResult(True, traj, reached=self.world.with_group(target, "arm",
                                                                    result.path[-1]))


class CartesianMoveAction(_LineAction):
    """Move the tool by a fixed ``offset`` (m) in a straight line, without turning.

    Args:
        offset: the displacement, in the world frame (``frame="world"``) or in
            the tool's frame where the move starts (``frame="tool"``: e.g.
            ``(0, 0, -0.08)`` backs the hand out along its approach axis).
    """

    type_name = "cartesian_move"

    def __init__(self, name: str, world: ManipulationWorld, offset: Any, *,
                 frame: str = "world", settings: LineSettings | None = None) -> None:
        super().__init__(name, world, settings=settings)
        if frame not in ("world", "tool"):
            raise ValueError(f"frame must be 'world' or 'tool', got {frame!r}")
        self.offset = np.asarray(offset, dtype=float).reshape(3)
        self.frame = frame

    def _world_offset(self, source: State) -> np.ndarray:
        if self.frame == "world":
            return self.offset
        return self.world.T_world_tool(source)[:3, :3] @ self.offset

    def sample(self, source: State, rng: np.random.Generator, ctx: ExpansionContext) -> Sample:
        return self._target(source, self._world_offset(source), rng)

    def _offset(self, source: State, target: State) -> np.ndarray:
        return self._world_offset(source)


class SlideAction(_LineAction):
    """§4.3 *slide plate*: push the held ``obj`` along its table until it overhangs ``edge``.

    Args:
        obj: the held object (a plate) to slide; it must stand on a static top.
        edge: the top's edge to slide to (``"+x"``, ``"-x"``, ``"+y"``, ``"-y"``).
        overhang_min, overhang_max: the final overhang beyond the edge is drawn
            uniformly from this range (m); it must stay below the object's radius
            so its centre remains over the table.
        lateral: the end point is shifted along the edge by up to this much (m)
            either way from straight across (0: straight to the edge).
        settings: the straight-line solver's settings.

    The motion is in the table plane: the tool's displacement has no vertical
    component, so the plate keeps its height and orientation (to the IK
    tolerances) at every step.
    """

    type_name = "slide"

    def __init__(self, name: str, world: ManipulationWorld, obj: str, *, edge: str = "+x",
                 overhang_min: float = 0.06, overhang_max: float = 0.08, lateral: float = 0.0,
                 settings: LineSettings | None = None) -> None:
        super().__init__(name, world, settings=settings)
        info = world.object_info(obj)
        lo, hi = sorted((float(overhang_min), float(overhang_max)))
        if lo < 0.0 or hi >= info.radius:
            raise ValueError(f"overhang must be in [0, {info.radius:.3f}) m (the radius of "
                             f"{obj}), got {lo:g}..{hi:g}")
        self.obj = obj
        self.edge = edge
        self.overhang = (lo, hi)
        self.lateral = float(lateral)

    def sample(self, source: State, rng: np.random.Generator, ctx: ExpansionContext) -> Sample:
        w = self.world
        if self.obj not in source.attachments:
            return Sample(None, f"{self.obj} is not held (attach it before sliding)")
        top = support(w, source, self.obj)
        if top is None:
            return Sample(None, f"{self.obj} does not stand on a table top")
        e = edge(top, self.edge)
        xy = w.object_pose(source, self.obj)[:2]
        radius = w.object_info(self.obj).radius
        lateral = rng.uniform(-self.lateral, self.lateral) if self.lateral > 0 else 0.0
        goal = slide_goal(e, xy, radius, rng.uniform(*self.overhang), lateral=lateral)
        _, t = e.coords(goal)
        if abs(t) > e.half_length:
            return Sample(None, f"the slide would leave {top.name} along its {e.name} edge")
        offset = np.array([goal[0] - xy[0], goal[1] - xy[1], 0.0])
        sample = self._target(source, offset, rng)
        if sample.target is None:
            return Sample(None, f"slide of {self.obj} to {top.name}'s {e.name} edge: "
                                f"{sample.reason}")
        return sample

    def _offset(self, source: State, target: State) -> np.ndarray:
        # horizontal by construction: the plate keeps its height exactly
        d = self.world.object_pose(target, self.obj)[:2] - self.world.object_pose(
            source, self.obj)[:2]
        return np.array([d[0], d[1], 0.0])
