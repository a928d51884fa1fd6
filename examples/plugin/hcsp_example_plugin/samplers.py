"""The ``ring_grasp`` pose sampler: side grasps from a ring of approach directions.

Where the built-in ``side_grasp`` draws its approach direction from a
continuous range around the robot's bearing, ``ring_grasp`` offers a grasp
set: ``count`` directions evenly spaced around the object's axis (the first at
``phase`` rad from the world's x axis), of which it keeps those within
``max_bearing`` of the robot's bearing to the object and picks one uniformly.
That is how a grasp database of precomputed grasps behaves.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

import numpy as np

from hcsp.core.params import ParamSpec
from hcsp.core.state import State
from hcsp.domains.manipulation.domain import ManipulationWorld
from hcsp.domains.manipulation.samplers import SampleFailure, register_sampler
from hcsp.domains.manipulation.transforms import pose_to_matrix


def ring_directions(count: int, phase: float) -> np.ndarray:
    """The ring's approach headings (rad): ``phase + 2 pi k / count``, k = 0 .. count - 1."""
    return phase + 2.0 * math.pi * np.arange(count) / count


def angle_difference(a: np.ndarray, b: float) -> np.ndarray:
    """|a - b| wrapped to [0, pi]."""
    return np.abs((np.asarray(a) - b + math.pi) % (2.0 * math.pi) - math.pi)


@register_sampler(
    "ring_grasp",
    kind="hand",
    params=(
        ParamSpec("object", "str", required=True, ref="movable",
                  doc="the movable object to grasp"),
        ParamSpec("count", "int", default=8, minimum=1, maximum=64,
                  doc="approach directions on the ring"),
        ParamSpec("phase", "float", default=0.0,
                  doc="heading (rad) of the first direction, from the world's x axis"),
        ParamSpec("height", "float", default=0.5, minimum=0.0, maximum=1.0,
                  doc="grasp height, as a fraction of the object's height"),
        ParamSpec("max_bearing", "float", default=1.2, minimum=0.0, maximum=math.pi,
                  doc="keep directions within this angle (rad) of the robot's bearing"),
    ),
    doc="Side grasps of an upright object from a ring of evenly spaced approach "
        "directions (a grasp set), those facing the robot only (example plugin).",
)
def ring_grasp(
    mw: ManipulationWorld, state: State, rng: np.random.Generator, params: Mapping[str, Any]
) -> np.ndarray:
    info = mw.object_info(params["object"])
    T_world_obj = pose_to_matrix(mw.object_pose(state, info.name))
    centre = T_world_obj[:3, 3]
    arm_xy = mw.T_world_arm(state)[:2, 3]
    bearing = math.atan2(centre[1] - arm_xy[1], centre[0] - arm_xy[0])
    headings = ring_directions(params["count"], params["phase"])
    usable = headings[angle_difference(headings, bearing) <= params["max_bearing"]]
    if usable.size == 0:
        raise SampleFailure(f"no ring direction within {params['max_bearing']:g} rad of the "
                            f"robot's bearing to {info.name}")
    yaw = float(usable[int(rng.integers(usable.size))])
    # as side_grasp: tool z (approach) horizontal, tool x along the object's axis
    z = np.array([math.cos(yaw), math.sin(yaw), 0.0])
    x = np.array([0.0, 0.0, 1.0])
    T = np.eye(4)
    T[:3, :3] = np.column_stack([x, np.cross(z, x), z])
    T[:3, 3] = centre + T_world_obj[:3, 2] * params["height"] * info.height
    return T
