"""The ``above_container`` hand sampler: hold an object over a container's opening.

Registered into :data:`~hcsp.domains.manipulation.samplers.SAMPLERS` when this module
is imported (the ``sampled_pose_set`` builder does; code using ``SAMPLERS``
directly imports it too). It
returns the tool pose that holds the grasped object upright with its bottom
``clearance`` above the container's rim, its axis over a point of the
interior where it will fit (``margin`` inside the walls, ``spacing`` clear of
every object already in the container), within ``reach`` of the arm. The
object's yaw is chosen so the hand approaches along the arm's bearing to the
point, give or take ``spread``: a yaw at random would mostly ask IK for a
hand pointing back at the robot. A ``drop_into`` action then lets go
(:mod:`hcsp.domains.manipulation.drop_into`).

Frames and units as in :mod:`hcsp.domains.manipulation.samplers` (metres, radians;
object frames at the bottom centre, z up).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import TYPE_CHECKING, Any

import numpy as np

from hcsp.core.params import ParamSpec
from hcsp.core.state import State
from hcsp.domains.manipulation.samplers import SampleFailure, register_sampler
from hcsp.domains.manipulation.transforms import invert, se2_to_matrix

if TYPE_CHECKING:
    from hcsp.domains.manipulation.domain import ManipulationWorld


@register_sampler(
    "above_container",
    kind="hand",
    params=(
        ParamSpec("object", "str", required=True, ref="movable", doc="the held object"),
        ParamSpec("container", "str", required=True, ref="static",
                  doc="a container body (assets:bin)"),
        ParamSpec("clearance", "float", default=0.02, minimum=0.0,
                  doc="height of the object's bottom above the rim (m)"),
        ParamSpec("margin", "float", default=0.01, minimum=0.0,
                  doc="keep the object's side this far inside the walls (m)"),
        ParamSpec("spacing", "float", default=0.01, minimum=0.0,
                  doc="keep this gap to objects already in the container (m)"),
        ParamSpec("spread", "float", default=0.6, minimum=0.0, maximum=math.pi,
                  doc="approach directions within this angle (rad) of the arm's bearing"),
        ParamSpec("reach", "float", default=0.85, minimum=0.0, exclusive_minimum=True,
                  doc="only points within this horizontal distance of the arm's base (m)"),
        ParamSpec("tries", "int", default=50, minimum=1, doc="rejection-sampling attempts"),
    ),
    doc="A held object upright over a free spot of a container's opening, within reach.",
)
def above_container(
    mw: ManipulationWorld, state: State, rng: np.random.Generator, params: Mapping[str, Any]
) -> np.ndarray:
    from hcsp.domains.manipulation.containers import container, objects_inside

    name = params["object"]
    att = state.attachments.get(name)
    if att is None:
        raise SampleFailure(f"{name} is not held")
    box = container(mw, params["container"])
    radius = mw.object_info(name).radius
    inset = radius + params["margin"]
    hx, hy = box.half_x - inset, box.half_y - inset
    if hx < 0 or hy < 0:
        raise SampleFailure(f"{name} does not fit in {box.name}")
    present = objects_inside(mw, state, box, exclude=name)
    inside = [(np.asarray(state[o][:2], dtype=float), mw.object_info(o).radius) for o in present]
    arm = mw.T_world_arm(state)[:2, 3]
    T_obj_tool = invert(mw.T_tool_link(att.link) @ att.T_link_obj)
    approach = T_obj_tool[:2, 2]  # the tool's z (approach) axis in the object's frame
    offset = math.atan2(approach[1], approach[0]) if np.hypot(*approach) > 0.3 else None
    for _ in range(params["tries"]):
        xy = box.world_xy(np.array([rng.uniform(-hx, hx), rng.uniform(-hy, hy)]))
        if np.linalg.norm(xy - arm) > params["reach"]:
            continue
        if any(np.linalg.norm(xy - p) < radius + r + params["spacing"] for p, r in inside):
            continue
        if offset is None:  # held from above: any yaw
            yaw = rng.uniform(-math.pi, math.pi)
        else:
            bearing = math.atan2(xy[1] - arm[1], xy[0] - arm[0])
            yaw = bearing - offset + rng.uniform(-params["spread"], params["spread"])
        T_world_obj = se2_to_matrix(xy[0], xy[1], yaw, z=box.rim_z + params["clearance"])
        return T_world_obj @ T_obj_tool
    full = f" beside {', '.join(present)}" if present else ""
    raise SampleFailure(f"no free spot over {box.name}{full} within {params['reach']} m of "
                        f"the arm in {params['tries']} tries")

