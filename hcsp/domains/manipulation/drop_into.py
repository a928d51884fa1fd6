"""``drop_into``: a virtual primitive letting a held object fall into a container.

Our modelling of putting glasses into a deep bin (thesis Fig. 6.2): a hand
holding a glass from the side cannot lower it to the floor of a 0.25 m deep
bin without its fingers or wrist meeting the walls, so the arm carries the
glass over the opening (the ``above_container`` sampler) and the hand lets
go. The fall is not simulated: the glass lands upright on the container's
inside floor straight below where it was released, keeping its yaw (the bin
is deeper than a glass is tall, so a real drop from a few centimetres above
the rim lands close to this).

:meth:`DropIntoAction.sample` computes the landing state (the object
detached, upright, its bottom ``clearance`` above the floor); it fails with a
reason when the object is not held, its axis is not over the interior with
its side ``margin`` inside the walls, or it hangs tilted by more than
``max_tilt``. :meth:`DropIntoAction.plan` then asks pybullet whether the
object would land in anything — a glass already there, a wall, the robot —
and fails with what it hit; otherwise the edge is a virtual step ``drop``
(no time, no motion).
"""

from __future__ import annotations

import math

import numpy as np

from hcsp.core.action import ExpansionContext, PlanResult, PrimitiveAction, Sample
from hcsp.core.state import State
from hcsp.core.trajectory import Trajectory
from hcsp.domains.manipulation.containers import container, landing_collision
from hcsp.domains.manipulation.domain import ManipulationWorld
from hcsp.domains.manipulation.transforms import matrix_to_pose, pose_to_matrix, se2_to_matrix


class DropIntoAction(PrimitiveAction):
    """Virtual: let go of ``obj`` over ``container``; it lands upright on the floor below.

    Args:
        world: the manipulation world.
        obj: a movable object.
        container_name: a container body (:func:`~hcsp.domains.manipulation.containers.container`).

    Keyword Args:
        margin: the object's side must be this far inside the walls (m).
        clearance: height of the landed object's bottom above the floor (m).
        max_tilt: largest angle (rad) between the held object's axis and the vertical.
    """

    type_name = "drop_into"

    def __init__(self, name: str, world: ManipulationWorld, obj: str, container_name: str, *,
                 margin: float = 0.0, clearance: float = 0.001, max_tilt: float = 0.2) -> None:
        super().__init__(name)
        world.object_info(obj)
        self.box = container(world, container_name)
        self.world = world
        self.obj = obj
        self.margin = float(margin)
        self.clearance = float(clearance)
        self.max_tilt = float(max_tilt)

    def sample(self, source: State, rng: np.random.Generator, ctx: ExpansionContext) -> Sample:
        if self.obj not in source.attachments:
            return Sample(None, f"{self.obj} is not held")
        T = pose_to_matrix(self.world.object_pose(source, self.obj))
        tilt = math.acos(float(np.clip(T[2, 2], -1.0, 1.0)))
        if tilt > self.max_tilt:
            return Sample(None, f"{self.obj} hangs tilted {tilt:.2f} rad (more than "
                                f"{self.max_tilt:g}): it would not land upright")
        radius = self.world.object_info(self.obj).radius
        box = self.box
        if not box.holds(T[:2, 3], radius=radius + self.margin):
            return Sample(None, f"{self.obj} is not over the opening of {box.name}")
        if T[2, 3] < box.floor_z:
            return Sample(None, f"{self.obj} is below the floor of {box.name}")
        yaw = math.atan2(T[1, 0], T[0, 0])
        landed = se2_to_matrix(T[0, 3], T[1, 3], yaw, z=box.floor_z + self.clearance)
        return Sample(source.detach(self.obj).with_parts(**{self.obj: matrix_to_pose(landed)}))

    def plan(self, source: State, target: State, rng: np.random.Generator,
             ctx: ExpansionContext) -> PlanResult:
        reason = landing_collision(self.world, target, self.obj)
        if reason is not None:
            return PlanResult(False, reason=reason)
        return PlanResult(True, Trajectory.virtual_step("drop"))
