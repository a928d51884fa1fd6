"""Geometric predicates of the manipulation domain, for the PDDL action (§3.3.1, §4.2).

Each is registered in :data:`hcsp.core.registry.GEOMETRIC_PREDICATES` as
``fn(world, state, *names) -> bool`` (``world`` a
:class:`~hcsp.domains.manipulation.domain.ManipulationWorld`, names of its bodies)
and decides the thesis's predicate of the same name from the state's
geometry. Tolerances (module constants, metres and radians):

* ``On(a, b)`` — ``a`` is a movable object, not held, upright (its z axis
  within :data:`ON_TILT_RAD` of world z), resting on ``b``'s top: ``a``'s
  bottom (its frame's origin) within :data:`ON_HEIGHT_TOL_M` of the top's
  height, and ``a``'s centre over the top's footprint. The top of a static
  body is the top face of its bounding box (pybullet's AABB, which carries a
  1 mm margin: the real slab of ``table.urdf`` is at 0.625 m, its top here
  0.626 m); the top of a movable object is the point ``height`` up its z axis,
  its footprint the square of half side ``radius`` in its own frame (exact
  for a block that starts axis-aligned, as in the scenes).
  When ``b`` declares a placement region (``bodies[i].region``), ``a``'s
  origin must instead lie in that region (``b``'s frame, where ``b`` is now)
  grown by :data:`ON_REGION_TOL_M` horizontally and :data:`ON_REGION_HEIGHT_TOL_M`
  vertically — the tamp-2018 benchmark's "on a surface lies on its placement
  region". ``on-surface`` is the same test under the benchmark's name.
* ``clear(a)`` — ``a`` is not held and no movable object is ``On`` it.
* ``holding(a)`` — ``a`` is held; ``arm-empty`` — nothing is held.
* ``NextTo(a, b)`` — ``a`` and ``b`` differ and rest on one common support
  (``On`` both), their centres at most :data:`NEXT_TO_MAX_M` apart
  horizontally. Symmetric.
* ``NearOrigin(a, b)`` — movable ``a``'s centre within :data:`NEXT_TO_MAX_M` of
  body ``b``'s frame origin horizontally (``b`` static or movable: a target plate's
  placement point).
* ``Same(a, b)`` — ``a`` and ``b`` name one body (whatever the state): in an operator
  template, a guard on which object the operator was grounded with.
* ``RobotIsGrasping(a)`` — ``a`` is attached to the hand in the state.
* ``Graspable(a)`` — ``a`` is a movable body (a static body never is).
"""

from __future__ import annotations

import math

import numpy as np

from hcsp.core.registry import register_geometric_predicate
from hcsp.core.state import State
from hcsp.domains.manipulation.domain import ManipulationWorld
from hcsp.domains.manipulation.transforms import pose_to_matrix

DOMAIN = "manipulation"

#: |bottom of a − top of b| for On (m): a few mm (objects are placed 1–2 mm above).
ON_HEIGHT_TOL_M = 0.005
#: horizontal slack around a declared placement region for On (m).
ON_REGION_TOL_M = 0.01
#: vertical slack around a declared placement region for On (m): the tamp-2018 scenes
#: start some objects 5 mm off their region
ON_REGION_HEIGHT_TOL_M = 0.008
#: largest tilt of a resting object's z axis from world z for On (rad).
ON_TILT_RAD = 0.1
#: largest horizontal distance between the centres of two blocks NextTo each other (m):
#: three 0.05 m block widths.
NEXT_TO_MAX_M = 0.15


def _top(world: ManipulationWorld, state: State, name: str) -> tuple[np.ndarray, float, float]:
    """``(T_world_top, half_x, half_y)`` of a body's top (4x4 frame at its centre, z up)."""
    if name in world.movable:
        info = world.object_info(name)
        T = pose_to_matrix(world.object_pose(state, name))
        T[:3, 3] = T[:3, 3] + T[:3, 2] * info.height
        return T, info.radius, info.radius
    top = world.surface(name)
    return top.T_world_top, top.half_x, top.half_y


def _resting(world: ManipulationWorld, state: State, name: str) -> np.ndarray | None:
    """The world pose (4x4) of a movable, free, upright object, else None."""
    if name not in world.movable or name in state.attachments:
        return None
    T = pose_to_matrix(world.object_pose(state, name))
    tilt = math.acos(max(-1.0, min(1.0, float(T[2, 2]))))
    return T if tilt <= ON_TILT_RAD else None


def on(world: ManipulationWorld, state: State, a: str, b: str) -> bool:
    """Does ``a`` rest on ``b``'s top? (Tolerances in the module docstring.)"""
    if a == b or b not in world.bodies:
        return False
    T_a = _resting(world, state, a)
    if T_a is None:
        return False
    if b in world.movable and b in state.attachments:
        return False
    region = world.affordances(b)
    if region.region is not None:
        p = np.linalg.solve(world.frame_pose(state, b), np.append(T_a[:3, 3], 1.0))[:3]
        return region.region_contains(p, horizontal_tol=ON_REGION_TOL_M,
                                      vertical_tol=ON_REGION_HEIGHT_TOL_M)
    T_top, hx, hy = _top(world, state, b)
    local = np.linalg.solve(T_top, np.append(T_a[:3, 3], 1.0))[:3]
    return bool(abs(local[2]) <= ON_HEIGHT_TOL_M and abs(local[0]) <= hx and abs(local[1]) <= hy)


register_geometric_predicate(
    "On", arity=2, domain=DOMAIN,
    doc=f"a rests upright on b's top: bottom within {ON_HEIGHT_TOL_M} m of it, centre over "
        f"it, tilt <= {ON_TILT_RAD} rad, a not held",
)(on)


register_geometric_predicate(
    "on-surface", arity=2, domain=DOMAIN,
    doc="the tamp-2018 name of On: a rests on b's placement region (or top)",
)(on)


@register_geometric_predicate(
    "clear", arity=1, domain=DOMAIN, doc="a is not held and no movable object is On it",
)
def clear(world: ManipulationWorld, state: State, a: str) -> bool:
    """Is nothing on ``a`` (and ``a`` not held)?"""
    if a in state.attachments:
        return False
    return not any(on(world, state, o, a) for o in world.movable if o != a)


@register_geometric_predicate("holding", arity=1, domain=DOMAIN, doc="a is held by the hand")
def holding(world: ManipulationWorld, state: State, a: str) -> bool:
    """Is ``a`` attached to the hand?"""
    return a in state.attachments


@register_geometric_predicate("arm-empty", arity=0, domain=DOMAIN, doc="nothing is held")
def arm_empty(world: ManipulationWorld, state: State) -> bool:
    """Is the hand empty?"""
    return not state.attachments


@register_geometric_predicate(
    "NextTo", arity=2, domain=DOMAIN,
    doc=f"a and b rest on one support, centres at most {NEXT_TO_MAX_M} m apart horizontally",
)
def next_to(world: ManipulationWorld, state: State, a: str, b: str) -> bool:
    """Do ``a`` and ``b`` rest on a common support with their centres close?"""
    if not near(world, state, a, b):
        return False
    supports = [s for s in world.bodies if s not in (a, b)]
    return any(on(world, state, a, s) and on(world, state, b, s) for s in supports)


@register_geometric_predicate(
    "Near", arity=2, domain=DOMAIN,
    doc=f"a and b are movable, centres at most {NEXT_TO_MAX_M} m apart horizontally "
        f"(on any supports)",
)
def near(world: ManipulationWorld, state: State, a: str, b: str) -> bool:
    """Are the movable ``a`` and ``b`` close horizontally, wherever they rest?"""
    return b in world.movable and near_origin(world, state, a, b)


@register_geometric_predicate(
    "NearOrigin", arity=2, domain=DOMAIN,
    doc=f"movable a's centre at most {NEXT_TO_MAX_M} m from body b's frame origin "
        f"horizontally (b static or movable)",
)
def near_origin(world: ManipulationWorld, state: State, a: str, b: str) -> bool:
    """Is the movable ``a`` close horizontally to the origin of ``b``'s frame (where ``b``
    is in ``state``)?"""
    if a == b or a not in world.movable or b not in world.bodies:
        return False
    pa = world.object_pose(state, a)[:2]
    pb = world.frame_pose(state, b)[:2, 3]
    return float(np.hypot(*(pa - pb))) <= NEXT_TO_MAX_M


@register_geometric_predicate(
    "Same", arity=2, domain=DOMAIN, doc="a and b name one body (whatever the state)",
)
def same(world: ManipulationWorld, state: State, a: str, b: str) -> bool:
    """Do ``a`` and ``b`` name the same body? (A template's guard on its grounding.)"""
    return a == b


@register_geometric_predicate(
    "RobotIsGrasping", arity=1, domain=DOMAIN, doc="a is attached to the robot's hand",
)
def robot_is_grasping(world: ManipulationWorld, state: State, a: str) -> bool:
    """Is ``a`` held (attached to the tool) in ``state``?"""
    return a in state.attachments


@register_geometric_predicate(
    "Graspable", arity=1, domain=DOMAIN, doc="a is a movable body of the scene",
)
def graspable(world: ManipulationWorld, state: State, a: str) -> bool:
    """Is ``a`` a movable body?"""
    return a in world.movable


#: largest distance from the base's centre to a static body's top outline for BaseNear (m).
BASE_NEAR_M = 1.0


@register_geometric_predicate(
    "BaseNear", arity=1, domain=DOMAIN,
    doc=f"the base's centre is within {BASE_NEAR_M} m of b's outline (b static) or centre "
        f"(b movable), horizontally",
)
def base_near(world: ManipulationWorld, state: State, b: str) -> bool:
    """Is the robot's base within :data:`BASE_NEAR_M` of ``b`` (horizontally)?"""
    if b not in world.bodies:
        return False
    xy = (world.T_world_arm(state)[:2, 3] if world.robot.fixed_base
          else np.asarray(state["base"][:2], dtype=float))
    if b in world.movable:
        return bool(np.linalg.norm(xy - world.object_pose(state, b)[:2]) <= BASE_NEAR_M)
    top = world.surface(b)
    local = np.abs(xy - top.T_world_top[:2, 3]) - (top.half_x, top.half_y)
    return bool(np.linalg.norm(np.maximum(local, 0.0)) <= BASE_NEAR_M)
