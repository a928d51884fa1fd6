"""Samplers over a body's declared affordances (:mod:`.affordances`), registered in SAMPLERS.

* ``template_grasp`` — one of the object's grasp templates turned about its
  axis by an angle drawn so that the approach points away from the arm (within
  ``spread``), optionally backed off along the approach by ``standoff``;
* ``place_in_region`` — the held object set on a uniform point of a body's
  placement region (a movable support where it is now), in one of its stable
  placements turned about that placement's axis (none declared: as it stood at
  the start), ``clearance`` above the point and ``lift`` higher for the hand
  to come down on; points within ``avoid_radius`` of an ``avoid`` body's frame
  origin (horizontally, where it is now) are not drawn: a place set aside for another.

Both draw the angle by rejection (``tries``) so that the tool's approach
direction, projected on the floor, lies within ``spread`` of the bearing from
the arm's base; a vertical approach always passes.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import TYPE_CHECKING, Any

import numpy as np

from hcsp.core.params import ParamSpec
from hcsp.core.state import State
from hcsp.domains.manipulation.affordances import axis_rotation
from hcsp.domains.manipulation.samplers import SampleFailure, register_sampler
from hcsp.domains.manipulation.transforms import invert, pose_to_matrix

if TYPE_CHECKING:
    from hcsp.domains.manipulation.domain import ManipulationWorld

_SPREAD = ParamSpec("spread", "float", default=1.2, minimum=0.0, maximum=math.pi,
                    doc="approach directions within this angle (rad) of the arm's bearing")
_TRIES = ParamSpec("tries", "int", default=40, minimum=1, doc="rejection-sampling attempts")
_CHECK = ParamSpec("check_final", "int", default=0, minimum=0,
                   doc="solve IK (collision-checked) at the final pose, before the standoff "
                       "or lift, for up to this many candidates; 0: no check")


def _faces_away(mw: ManipulationWorld, state: State, T_world_tool: np.ndarray,
                spread: float) -> bool:
    approach = T_world_tool[:2, 2]
    if float(np.linalg.norm(approach)) < 0.3:  # within ~17 degrees of vertical
        return True
    bearing = T_world_tool[:2, 3] - mw.T_world_arm(state)[:2, 3]
    if float(np.linalg.norm(bearing)) < 1e-6:
        return True
    cos = float(approach @ bearing) / float(np.linalg.norm(approach) * np.linalg.norm(bearing))
    return cos >= math.cos(spread)


@register_sampler(
    "template_grasp",
    kind="hand",
    params=(
        ParamSpec("object", "str", required=True, ref="movable", doc="the object to grasp"),
        ParamSpec("standoff", "float", default=0.0, minimum=0.0,
                  doc="back the tool off along its approach axis by this much (m)"),
        _SPREAD,
        _TRIES,
        _CHECK,
    ),
    doc="Grasps from the object's declared templates, turned about their axes.",
)
def template_grasp(
    mw: ManipulationWorld, state: State, rng: np.random.Generator, params: Mapping[str, Any]
) -> np.ndarray:
    name = params["object"]
    if name in state.attachments:
        raise SampleFailure(f"{name} is already held")
    grasps = mw.affordances(name).grasps
    if not grasps:
        raise SampleFailure(f"{name} declares no grasps")
    T_world_obj = pose_to_matrix(mw.object_pose(state, name))
    back = np.eye(4)
    back[2, 3] = -params["standoff"]
    final = _FinalCheck(mw, state, rng, params["check_final"])
    for _ in range(params["tries"]):
        g = grasps[int(rng.integers(len(grasps)))]
        T = T_world_obj @ axis_rotation(g.axis, rng.uniform(-math.pi, math.pi)) @ g.T_obj_tool
        if _faces_away(mw, state, T, params["spread"]) and final.ok(T):
            return T @ back
        if final.exhausted:
            break
    raise SampleFailure(final.why(f"no grasp of {name} facing away from the arm in "
                                  f"{params['tries']} tries"))


@register_sampler(
    "place_in_region",
    kind="hand",
    params=(
        ParamSpec("object", "str", required=True, ref="movable", doc="the held object"),
        ParamSpec("support", "str", required=True, ref="body",
                  doc="the body whose placement region to place it on"),
        ParamSpec("clearance", "float", default=0.002, minimum=0.0,
                  doc="height of the object's origin above the region point (m)"),
        ParamSpec("lift", "float", default=0.0, minimum=0.0,
                  doc="return the tool this much higher, to come down on the place (m)"),
        ParamSpec("avoid", "str", default="",
                  doc="bodies (space-separated) whose frame origin the object must stay "
                      "`avoid_radius` away from, horizontally: places kept free"),
        ParamSpec("avoid_radius", "float", default=0.15, minimum=0.0,
                  doc="the distance kept from each `avoid` body's origin (m)"),
        _SPREAD,
        _TRIES,
        _CHECK,
    ),
    doc="Placements of the held object on a point of a body's placement region.",
)
def place_in_region(
    mw: ManipulationWorld, state: State, rng: np.random.Generator, params: Mapping[str, Any]
) -> np.ndarray:
    name, support = params["object"], params["support"]
    attachment = state.attachments.get(name)
    if attachment is None:
        raise SampleFailure(f"{name} is not held")
    if support == name or support in state.attachments:
        raise SampleFailure(f"{support} is held: nothing can be placed on it")
    region = mw.affordances(support).region
    if region is None:
        raise SampleFailure(f"{support} declares no placement region")
    placements = mw.affordances(name).placements
    if placements:
        options = [(p.T_point_obj, p.axis) for p in placements]
    else:  # upright as at the start, any turn about z
        T0 = pose_to_matrix(np.asarray(mw.bodies[name].pose))
        T0[:3, 3] = 0.0
        options = [(T0, np.array([0.0, 0.0, 1.0]))]
    T_world_support = mw.frame_pose(state, support)
    T_obj_tool = invert(mw.T_tool_link(attachment.link) @ attachment.T_link_obj)
    lo, hi = region
    kept = [mw.frame_pose(state, b)[:2, 3] for b in params["avoid"].split()]
    final = _FinalCheck(mw, state, rng, params["check_final"])
    too_close = 0
    for _ in range(params["tries"]):
        point = np.eye(4)
        point[:3, 3] = rng.uniform(lo, hi) + np.array([0.0, 0.0, params["clearance"]])
        T_point_obj, axis = options[int(rng.integers(len(options)))]
        T_world_obj = (T_world_support @ point
                       @ axis_rotation(axis, rng.uniform(-math.pi, math.pi)) @ T_point_obj)
        if any(np.hypot(*(T_world_obj[:2, 3] - xy)) < params["avoid_radius"] for xy in kept):
            too_close += 1
            continue
        T = T_world_obj @ T_obj_tool
        if _faces_away(mw, state, T, params["spread"]) and final.ok(T):
            T[2, 3] += params["lift"]
            return T
        if final.exhausted:
            break
    kept_free = f", {too_close} of them at places kept free" if too_close else ""
    raise SampleFailure(final.why(f"no placement of {name} on {support} with the hand facing "
                                  f"away from the arm in {params['tries']} tries{kept_free}"))


class _FinalCheck:
    """Up to ``budget`` collision-checked IK solves of candidate final tool poses."""

    def __init__(self, mw: ManipulationWorld, state: State, rng: np.random.Generator,
                 budget: int) -> None:
        self.mw, self.state, self.rng, self.budget = mw, state, rng, budget
        self.used = 0
        self.last = ""

    @property
    def exhausted(self) -> bool:
        return self.budget > 0 and self.used >= self.budget

    def ok(self, T_world_tool: np.ndarray) -> bool:
        if self.budget == 0:
            return True
        self.used += 1
        problem = self.mw.tool_pose_problem(self.state, T_world_tool, self.rng, restarts=2)
        self.last = problem or ""
        return problem is None

    def why(self, default: str) -> str:
        if self.used and self.last:
            return f"{self.used} candidate final poses unreachable, the last: {self.last}"
        return default
