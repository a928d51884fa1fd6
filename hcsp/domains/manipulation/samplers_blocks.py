"""Pose samplers for blocks (thesis §4.2), registered into :data:`~.samplers.SAMPLERS`.

* ``block_top_grasp`` — the tool pointing down onto a block's top, the
  fingers closing on two opposite faces (yaw a multiple of 90° from the
  block's, plus a little jitter);
* ``place_on_object`` — the held block set on top of another object,
  centred (small jitter), faces aligned with it;
* ``place_next_to`` — the held block set on a surface beside another object,
  at a sampled distance and side, on the surface and clear of the other
  objects.

The placements return the tool pose that puts the held object where it
should be, through the attachment's fixed transform (``T_world_tool =
T_world_obj · T_tool_obj⁻¹``). Frames as in :mod:`hcsp.domains.manipulation.samplers`
(object frames at the bottom centre, z up); distances in metres, angles in
radians. The ``sampled_pose_set`` builder imports this module, so scene files
can name these samplers; code using :data:`~.samplers.SAMPLERS` directly
imports it too.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import TYPE_CHECKING, Any

import numpy as np

from hcsp.core.params import ParamSpec
from hcsp.core.state import State
from hcsp.domains.manipulation.samplers import SampleFailure, register_sampler
from hcsp.domains.manipulation.transforms import (
    invert,
    pose_to_matrix,
    rpy_to_matrix,
    se2_to_matrix,
)

if TYPE_CHECKING:
    from hcsp.domains.manipulation.domain import ManipulationWorld

_OBJECT = ParamSpec("object", "str", required=True, ref="movable", doc="the movable block")
_YAW_JITTER = ParamSpec("yaw_jitter", "float", default=0.1, minimum=0.0, maximum=math.pi / 4,
                        doc="uniform yaw noise around the face-aligned yaws (rad)")


def _yaw(T: np.ndarray) -> float:
    """Heading (rad) of a frame's x axis about world z."""
    return math.atan2(T[1, 0], T[0, 0])


def _aligned_yaw(base: float, rng: np.random.Generator, jitter: float) -> float:
    """``base`` plus a multiple of 90° (uniform) plus uniform noise of ``jitter`` rad."""
    return base + int(rng.integers(4)) * math.pi / 2 + rng.uniform(-jitter, jitter)


@register_sampler(
    "block_top_grasp",
    kind="hand",
    params=(
        _OBJECT,
        ParamSpec("depth", "float", default=0.025, minimum=0.0,
                  doc="how far below the block's top the tool frame goes (m)"),
        _YAW_JITTER,
    ),
    doc="Top grasps of a block: the tool pointing down, fingers on two opposite faces.",
)
def block_top_grasp(
    mw: ManipulationWorld, state: State, rng: np.random.Generator, params: Mapping[str, Any]
) -> np.ndarray:
    info = mw.object_info(params["object"])
    T_world_obj = pose_to_matrix(mw.object_pose(state, info.name))
    yaw = int(rng.integers(4)) * math.pi / 2 + rng.uniform(-params["yaw_jitter"],
                                                           params["yaw_jitter"])
    T = np.eye(4)
    T[:3, :3] = T_world_obj[:3, :3] @ rpy_to_matrix(math.pi, 0.0, yaw)
    depth = min(params["depth"], info.height)
    T[:3, 3] = T_world_obj[:3, 3] + T_world_obj[:3, 2] * (info.height - depth)
    return T


def _tool_for(mw: ManipulationWorld, state: State, name: str,
              T_world_obj: np.ndarray) -> np.ndarray:
    """The tool pose holding the attached ``name`` at ``T_world_obj``."""
    attachment = state.attachments[name]
    return T_world_obj @ invert(mw.T_tool_link(attachment.link) @ attachment.T_link_obj)


def _held(state: State, name: str) -> None:
    if name not in state.attachments:
        raise SampleFailure(f"{name} is not held")


@register_sampler(
    "place_on_object",
    kind="hand",
    params=(
        _OBJECT,
        ParamSpec("target", "str", required=True, ref="body",
                  doc="the object to stack the block on"),
        ParamSpec("jitter", "float", default=0.005, minimum=0.0,
                  doc="uniform offset of the centre from the target's top centre, per axis (m)"),
        ParamSpec("clearance", "float", default=0.002, minimum=0.0,
                  doc="height of the block's bottom above the target's top (m)"),
        _YAW_JITTER,
    ),
    doc="Placements of a held block on top of another object, centred, faces aligned.",
)
def place_on_object(
    mw: ManipulationWorld, state: State, rng: np.random.Generator, params: Mapping[str, Any]
) -> np.ndarray:
    name, target = params["object"], params["target"]
    _held(state, name)
    if target == name:
        raise SampleFailure(f"{name} cannot be placed on itself")
    if target in state.attachments:
        raise SampleFailure(f"{target} is held")
    if target not in mw.movable:
        raise SampleFailure(f"{target} is not a movable object (use place_on_surface)")
    info = mw.object_info(target)
    T_target = pose_to_matrix(mw.object_pose(state, target))
    j = params["jitter"]
    top = T_target @ np.array([rng.uniform(-j, j), rng.uniform(-j, j), info.height, 1.0])
    yaw = _aligned_yaw(_yaw(T_target), rng, params["yaw_jitter"])
    T_world_obj = se2_to_matrix(top[0], top[1], yaw, z=top[2] + params["clearance"])
    return _tool_for(mw, state, name, T_world_obj)


@register_sampler(
    "place_next_to",
    kind="hand",
    params=(
        _OBJECT,
        ParamSpec("target", "str", required=True, ref="body",
                  doc="the object to place the block beside"),
        ParamSpec("surface", "str", required=True, ref="static",
                  doc="the static body both rest on"),
        ParamSpec("distance_min", "float", default=0.09, minimum=0.0,
                  doc="smallest distance between the two centres (m)"),
        ParamSpec("distance_max", "float", default=0.12, minimum=0.0,
                  doc="largest distance between the two centres (m)"),
        ParamSpec("side_spread", "float", default=0.3, minimum=0.0, maximum=math.pi / 4,
                  doc="deviation of the direction from one of the target's four sides (rad)"),
        ParamSpec("spacing", "float", default=0.01, minimum=0.0,
                  doc="keep this gap to every other free object's bounding circle (m)"),
        ParamSpec("margin", "float", default=0.05, minimum=0.0,
                  doc="keep the block's centre this far inside the surface's edges (m)"),
        ParamSpec("clearance", "float", default=0.002, minimum=0.0,
                  doc="height of the block's bottom above the surface (m)"),
        ParamSpec("reach", "float", default=0.8, minimum=0.0, exclusive_minimum=True,
                  doc="only places within this horizontal distance of the arm's base (m)"),
        ParamSpec("tries", "int", default=50, minimum=1, doc="rejection-sampling attempts"),
        _YAW_JITTER,
    ),
    doc="Placements of a held block on a surface beside another object (distance band, side).",
)
def place_next_to(
    mw: ManipulationWorld, state: State, rng: np.random.Generator, params: Mapping[str, Any]
) -> np.ndarray:
    name, target = params["object"], params["target"]
    _held(state, name)
    if target == name:
        raise SampleFailure(f"{name} cannot be placed next to itself")
    if target not in mw.movable or target in state.attachments:
        raise SampleFailure(f"{target} is not a free movable object")
    top = mw.surface(params["surface"])
    T_target = pose_to_matrix(mw.object_pose(state, target))
    lo, hi = sorted((params["distance_min"], params["distance_max"]))
    radius = mw.object_info(name).radius * math.sqrt(2.0)
    others = [
        (np.asarray(mw.object_pose(state, o)[:2]), mw.object_info(o).radius * math.sqrt(2.0))
        for o in mw.movable if o != name and o not in state.attachments
    ]
    arm = mw.T_world_arm(state)[:2, 3]
    T_top_world = invert(top.T_world_top)
    m = params["margin"]
    base_yaw = _yaw(T_target)
    for _ in range(params["tries"]):
        phi = _aligned_yaw(base_yaw, rng, params["side_spread"])
        d = rng.uniform(lo, hi)
        xy = T_target[:2, 3] + d * np.array([math.cos(phi), math.sin(phi)])
        local = T_top_world @ np.array([xy[0], xy[1], top.T_world_top[2, 3], 1.0])
        if abs(local[0]) > top.half_x - m or abs(local[1]) > top.half_y - m:
            continue
        if np.linalg.norm(xy - arm) > params["reach"]:
            continue
        if any(np.linalg.norm(xy - p) < radius + r + params["spacing"] for p, r in others):
            continue
        yaw = _aligned_yaw(base_yaw, rng, params["yaw_jitter"])
        z = top.T_world_top[2, 3] + params["clearance"]
        return _tool_for(mw, state, name, se2_to_matrix(xy[0], xy[1], yaw, z=z))
    raise SampleFailure(
        f"no clear place on {top.name} next to {target} within {params['reach']} m of the arm "
        f"in {params['tries']} tries"
    )
