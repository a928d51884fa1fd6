"""Pose samplers of the table-clearing task (thesis §4.3), registered in :data:`SAMPLERS`.

* ``plate_top_contact``: the tool pointing down just above a plate's top,
  where the hand can press on it to slide it (with a virtual attach);
* ``plate_edge_grasp``: a rim grasp of a plate, only on the part that
  overhangs its table's edge (the plate can be grasped only there); it fails
  with a reason while the plate is not at the edge;
* ``place_clear_of_slide``: ``place_on_surface`` placements that keep out of
  the corridor a plate sweeps when it slides to an edge, and clear of the
  other objects standing on the top.

Frames and units as in :mod:`hcsp.domains.manipulation.samplers`: each returns a tool
pose ``T_world_tool`` (4x4, metres); the tool's z axis points out of the
hand and its fingers close along its y axis.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import TYPE_CHECKING, Any

import numpy as np

from hcsp.core.params import ParamSpec
from hcsp.core.state import State
from hcsp.domains.manipulation.samplers import (
    SAMPLERS,
    SampleFailure,
    place_on_surface,
    register_sampler,
)
from hcsp.domains.manipulation.tabletop import (
    EDGES,
    PLATE_EDGE_OVERHANG_M,
    Edge,
    blocks_slide,
    edge,
    edge_status,
    support,
)
from hcsp.domains.manipulation.transforms import pose_to_matrix, se2_to_matrix

if TYPE_CHECKING:
    from hcsp.domains.manipulation.domain import ManipulationWorld

_EDGE = ParamSpec("edge", "choice", choices=EDGES, default="+x",
                  doc="the edge of the plate's table it slides to (outward normal, table frame)")


def _frame(x: np.ndarray, y: np.ndarray, z: np.ndarray, p: np.ndarray) -> np.ndarray:
    T = np.eye(4)
    T[:3, :3] = np.column_stack([x, y, z])
    T[:3, 3] = p
    return T


def _plate_edge(mw: ManipulationWorld, state: State, plate: str, edge_name: str) -> Edge:
    top = support(mw, state, plate)
    if top is None:
        raise SampleFailure(f"{plate} does not stand on a table top")
    return edge(top, edge_name)


@register_sampler(
    "plate_top_contact",
    kind="hand",
    params=(
        ParamSpec("object", "str", required=True, ref="movable", doc="the plate to press on"),
        _EDGE,
        ParamSpec("radius", "float", default=0.05, minimum=0.0,
                  doc="contact points lie within this distance of the plate's axis (m)"),
        ParamSpec("height", "float", default=0.014, minimum=0.0,
                  doc="tool frame above the plate's top (m); the fingertips reach 0.013 "
                      "below it"),
        ParamSpec("yaw_noise", "float", default=0.2, minimum=0.0, maximum=math.pi,
                  doc="deviation (rad) of the hand's long axis from the slide direction"),
    ),
    doc="The tool pointing down onto a plate's top, the hand's long axis along the slide.",
)
def plate_top_contact(
    mw: ManipulationWorld, state: State, rng: np.random.Generator, params: Mapping[str, Any]
) -> np.ndarray:
    plate = params["object"]
    info = mw.object_info(plate)
    pose = mw.object_pose(state, plate)
    e = _plate_edge(mw, state, plate, params["edge"])
    # a point uniform in the disc of `radius` around the axis
    rho = params["radius"] * math.sqrt(rng.uniform())
    phi = rng.uniform(-math.pi, math.pi)
    p = np.array([pose[0] + rho * math.cos(phi), pose[1] + rho * math.sin(phi),
                  pose[2] + info.height + params["height"]])
    # fingers close along the slide direction (the hand is widest along tool y)
    a = math.atan2(e.normal[1], e.normal[0]) + rng.uniform(-params["yaw_noise"],
                                                            params["yaw_noise"])
    if rng.uniform() < 0.5:
        a += math.pi
    y = np.array([math.cos(a), math.sin(a), 0.0])
    z = np.array([0.0, 0.0, -1.0])
    return _frame(np.cross(y, z), y, z, p)


@register_sampler(
    "plate_edge_grasp",
    kind="hand",
    params=(
        ParamSpec("object", "str", required=True, ref="movable", doc="the plate to grasp"),
        ParamSpec("min_overhang", "float", default=PLATE_EDGE_OVERHANG_M, minimum=0.0,
                  doc="the plate must overhang its table's edge by this much (m)"),
        ParamSpec("depth_min", "float", default=0.012, minimum=0.0,
                  doc="least distance of the tool frame inside the rim (m)"),
        ParamSpec("depth_max", "float", default=0.025, minimum=0.0,
                  doc="largest distance of the tool frame inside the rim (m)"),
        ParamSpec("finger_clearance", "float", default=0.018, minimum=0.0,
                  doc="the tool frame stays this far beyond the table's edge (m): the "
                      "fingertips reach 0.013 past it and the lower finger passes under "
                      "the plate"),
        ParamSpec("tries", "int", default=20, minimum=1, doc="rejection-sampling attempts"),
    ),
    doc="Rim grasps of a plate over the part overhanging its table's edge (fingers above "
        "and below the rim, approaching the plate's axis horizontally).",
)
def plate_edge_grasp(
    mw: ManipulationWorld, state: State, rng: np.random.Generator, params: Mapping[str, Any]
) -> np.ndarray:
    plate = params["object"]
    if plate in state.attachments:
        raise SampleFailure(f"{plate} is already held")
    status = edge_status(mw, state, plate)
    if status.edge is None:
        raise SampleFailure(f"{plate} does not stand on a table top")
    e = status.edge
    if status.overhang < params["min_overhang"]:
        raise SampleFailure(
            f"{plate} is not at the edge: it overhangs {e.surface.name}'s {e.name} edge by "
            f"{max(status.overhang, 0.0):.3f} m, less than {params['min_overhang']:g} m"
        )
    info = mw.object_info(plate)
    pose = mw.object_pose(state, plate)
    T_plate = pose_to_matrix(pose)
    n_c = status.centre_n
    lo, hi = sorted((params["depth_min"], params["depth_max"]))
    for _ in range(params["tries"]):
        depth = rng.uniform(lo, hi)
        # the tool on the ray from the axis at angle alpha from the edge normal, `depth`
        # inside the rim, must lie `finger_clearance` beyond the edge: n_c + (r - d) cos a >= c
        reach = info.radius - depth
        cos_min = (params["finger_clearance"] - n_c) / reach if reach > 0 else math.inf
        if cos_min > 1.0:
            continue
        alpha = rng.uniform(-1.0, 1.0) * math.acos(max(-1.0, cos_min))
        u2 = math.cos(alpha) * e.normal + math.sin(alpha) * e.tangent
        u = np.array([u2[0], u2[1], 0.0])
        p = T_plate[:3, 3] + reach * u + T_plate[:3, 2] * (info.height / 2)
        z = -u  # approach towards the axis
        y = np.array([0.0, 0.0, 1.0 if rng.uniform() < 0.5 else -1.0])  # fingers vertical
        return _frame(np.cross(y, z), y, z, p)
    raise SampleFailure(
        f"{plate} overhangs by {status.overhang:.3f} m: too little for a rim grasp "
        f"{lo:g}..{hi:g} m deep with the tool {params['finger_clearance']:g} m past the edge"
    )


_PLACE = SAMPLERS["place_on_surface"]


@register_sampler(
    "place_clear_of_slide",
    kind="hand",
    params=(
        *_PLACE.params,
        ParamSpec("plate", "str", required=True, ref="movable",
                  doc="the plate whose slide to keep clear"),
        _EDGE,
        ParamSpec("overhang", "float", default=0.08, minimum=0.0,
                  doc="the slide's largest overhang beyond the edge (m)"),
        ParamSpec("gap", "float", default=0.03, minimum=0.0,
                  doc="keep this far outside the slide corridor (m)"),
        ParamSpec("spacing", "float", default=0.08, minimum=0.0,
                  doc="keep this far from other objects on the top (m): room for a hand"),
        ParamSpec("spread", "float", default=math.pi, minimum=0.0, maximum=math.pi,
                  doc="turn the (round) object about its axis so the hand approaches within "
                      "this angle (rad) of the bearing from the arm's base (pi: any)"),
        ParamSpec("attempts", "int", default=20, minimum=1,
                  doc="placements drawn before giving up"),
    ),
    doc="place_on_surface placements outside a plate's slide corridor and clear of the "
        "other objects on the top.",
)
def place_clear_of_slide(
    mw: ManipulationWorld, state: State, rng: np.random.Generator, params: Mapping[str, Any]
) -> np.ndarray:
    obj, plate = params["object"], params["plate"]
    if plate not in mw.movable:
        raise SampleFailure(f"unknown plate {plate!r} (movable: {', '.join(mw.movable)})")
    e = _plate_edge(mw, state, plate, params["edge"])
    plate_xy = mw.object_pose(state, plate)[:2]
    plate_r = mw.object_info(plate).radius
    r = mw.object_info(obj).radius
    others = [(mw.object_pose(state, n)[:2], mw.object_info(n).radius)
              for n in mw.movable if n not in (obj, plate)]
    att = state.attachments.get(obj)
    if att is None:
        raise SampleFailure(f"{obj} is not held")
    T_tool_obj = mw.T_tool_link(att.link) @ att.T_link_obj
    gap = params["gap"]
    arm_xy = mw.T_world_arm(state)[:2, 3]
    for _ in range(params["attempts"]):
        T = place_on_surface(mw, state, rng, params)
        T_obj = T @ T_tool_obj
        xy = T_obj[:2, 3]
        if blocks_slide(e, plate_xy, plate_r, xy, r, overhang=params["overhang"], clearance=gap):
            continue
        if any(np.linalg.norm(xy - oxy) < r + orr + params["spacing"] for oxy, orr in others):
            continue
        if params["spread"] < math.pi:  # turn about the vertical through the object
            d = xy - arm_xy
            want = math.atan2(d[1], d[0]) + rng.uniform(-params["spread"], params["spread"])
            turn = want - math.atan2(T[1, 2], T[0, 2])  # the tool's z (approach) heading
            M = se2_to_matrix(0.0, 0.0, turn)
            M[:2, 3] = xy - M[:2, :2] @ xy  # the turn about the vertical through xy
            T = M @ T
        return T
    raise SampleFailure(
        f"no place on {params['surface']} clear of {plate}'s slide to its {e.name} edge and of "
        f"the other objects in {params['attempts']} attempts"
    )
