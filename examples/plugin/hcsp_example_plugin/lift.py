"""The ``lift`` action: raise the held object straight up by a sampled height.

A primitive of the manipulation domain. Its sample draws a height in
``[height_min, height_max]`` and solves IK for the tool that much higher (seeded
with the current joints, so it stays on the same IK branch); its edge is a
straight-line Cartesian motion (:func:`hcsp.domains.manipulation.cartesian.plan_line`)
that keeps the tool's orientation, the held object collision-checked at every
step. It fails (a red node with the reason) when nothing is held, when the end
is out of reach, or when the line hits something.
"""

from __future__ import annotations

import time
from collections.abc import Mapping
from typing import Any

import numpy as np

from hcsp.core.action import Action, ExpansionContext, PlanResult, PrimitiveAction, Sample
from hcsp.core.errors import ParamError
from hcsp.core.registry import BuildContext, ParamSpec, register_action
from hcsp.core.state import State
from hcsp.core.trajectory import Trajectory
from hcsp.domains.manipulation.actions import path_duration
from hcsp.domains.manipulation.cartesian import LineSettings, plan_line
from hcsp.domains.manipulation.domain import ManipulationWorld
from hcsp.domains.manipulation.transforms import invert


class LiftAction(PrimitiveAction):
    """Lift the held ``obj`` by a height drawn from ``[height_min, height_max]`` (m)."""

    type_name = "lift"

    def __init__(self, name: str, world: ManipulationWorld, obj: str, *,
                 height_min: float, height_max: float,
                 settings: LineSettings | None = None) -> None:
        super().__init__(name)
        world.object_info(obj)  # KeyError for an unknown object
        self.world = world
        self.obj = obj
        self.heights = tuple(sorted((float(height_min), float(height_max))))
        self.settings = settings or LineSettings()

    def sample(self, source: State, rng: np.random.Generator, ctx: ExpansionContext) -> Sample:
        if self.obj not in source.attachments:
            return Sample(None, f"{self.obj} is not held (grasp it before lifting)")
        w = self.world
        height = float(rng.uniform(*self.heights))
        T = w.T_world_tool(source)
        T[2, 3] += height
        t0 = time.perf_counter()
        ik = w.ik.solve(invert(w.T_world_arm(source)) @ T, rng,
                        q_seed=np.asarray(source["arm"]),
                        position_tolerance_m=self.settings.position_tolerance_m,
                        rotation_tolerance_rad=self.settings.rotation_tolerance_rad,
                        accept=w.checker(source, "arm"))
        w.stats.ik_calls += 1
        w.stats.ik_seconds += time.perf_counter() - t0
        if ik.q is None:
            return Sample(None, f"lift {self.obj} by {height:.3f} m: {ik.reason}")
        return Sample(w.with_group(source, "arm", ik.q))

    def plan(self, source: State, target: State, rng: np.random.Generator,
             ctx: ExpansionContext) -> PlanResult:
        w = self.world
        rise = float(w.T_world_tool(target)[2, 3] - w.T_world_tool(source)[2, 3])
        t0 = time.perf_counter()
        result = plan_line(w, source, np.array([0.0, 0.0, rise]), rng, settings=self.settings)
        w.stats.motion_calls += 1
        w.stats.motion_seconds += time.perf_counter() - t0
        if not result.ok or result.path is None:
            return PlanResult(False, reason=f"lift {self.obj}: {result.reason}")
        trajectory = Trajectory("arm", result.path, duration_s=path_duration(result.path))
        return PlanResult(True, trajectory, reached=w.with_group(target, "arm", result.path[-1]))


@register_action(
    "lift",
    domain="manipulation",
    primitive=True,
    params=(
        ParamSpec("object", "str", required=True, ref="movable",
                  doc="the held object to lift"),
        ParamSpec("height_min", "float", default=0.05, minimum=0.0, exclusive_minimum=True,
                  doc="least lift (m)"),
        ParamSpec("height_max", "float", default=0.12, minimum=0.0, exclusive_minimum=True,
                  doc="largest lift (m)"),
        ParamSpec("step", "float", default=0.01, minimum=0.0, exclusive_minimum=True,
                  doc="largest tool displacement between IK solutions (m)"),
    ),
    doc="Lift the held object straight up by a sampled height, the tool keeping its "
        "orientation (example plugin).",
)
def build_lift(ctx: BuildContext, name: str, params: Mapping[str, Any]) -> Action:
    """Build a :class:`LiftAction` from a scene's parameters."""
    obj = params["object"]
    if obj not in ctx.world.movable:
        raise ParamError("object", f"unknown movable object {obj!r} "
                                   f"(known: {', '.join(ctx.world.movable) or 'none'})")
    return LiftAction(name, ctx.world, obj, height_min=params["height_min"],
                      height_max=params["height_max"],
                      settings=LineSettings(step_m=params["step"]))
