"""What a body offers beyond its shape: grasp templates, a placement region, stable placements.

Declared per body in a scene (``bodies[i].grasps``, ``.region``,
``.placements``; the tamp-2018 importer writes them from the benchmark's
``gc``, ``sssp`` and ``sop``) and read by the ``template_grasp`` and
``place_in_region`` samplers and the ``On`` predicate. Frames: the body's own
frame (its mesh origin); the tool frame is hcsp's (z out of the hand, fingers
closing along y).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from hcsp.core.errors import ParamError
from hcsp.core.registry import ParamSpec
from hcsp.domains.manipulation.transforms import pose_matrix


@dataclass(frozen=True)
class GraspSet:
    """Grasps ``Rot(axis, θ) @ T_obj_tool`` for every θ (object frame; 4 x 4, unit axis)."""

    T_obj_tool: np.ndarray
    axis: np.ndarray


@dataclass(frozen=True)
class PlacementSet:
    """Stable placements ``Rot(axis, θ) @ T_point_obj`` on a region point (4 x 4, unit axis)."""

    T_point_obj: np.ndarray
    axis: np.ndarray


@dataclass(frozen=True)
class Affordances:
    """A body's grasp sets, placement region ``(lo, hi)`` (3-vectors, m) and placements."""

    grasps: tuple[GraspSet, ...] = ()
    region: tuple[np.ndarray, np.ndarray] | None = None
    placements: tuple[PlacementSet, ...] = ()

    def region_contains(self, p_body: np.ndarray, *, horizontal_tol: float,
                        vertical_tol: float) -> bool:
        """Is the point ``p_body`` (body frame, m) in the region grown by the tolerances?"""
        if self.region is None:
            return False
        lo, hi = self.region
        tol = np.array([horizontal_tol, horizontal_tol, vertical_tol])
        return bool(np.all(p_body >= lo - tol) and np.all(p_body <= hi + tol))


_POSE_DOC = "x y z roll pitch yaw, or x y z qx qy qz qw"
AFFORDANCE_FIELDS = (
    ParamSpec("grasps", "records", default=None, nullable=True, fields=(
        ParamSpec("pose", "vector", required=True,
                  doc=f"the tool in the body's frame ({_POSE_DOC}; hcsp's tool: z out of "
                      f"the hand, fingers closing along y)"),
        ParamSpec("axis", "vector", length=3, default=[0.0, 0.0, 1.0],
                  doc="the body axis the grasp may turn about (any angle)"),
    ), doc="grasp templates (the template_grasp sampler)"),
    ParamSpec("region", "record", default=None, nullable=True, fields=(
        ParamSpec("min", "vector", length=3, required=True, doc="x y z (m, body frame)"),
        ParamSpec("max", "vector", length=3, required=True, doc="x y z (m, body frame)"),
    ), doc="where other bodies may be placed on this one: a box in its frame (a point "
           "when min = max); decides On"),
    ParamSpec("placements", "records", default=None, nullable=True, fields=(
        ParamSpec("pose", "vector", required=True,
                  doc=f"the body on a region point ({_POSE_DOC})"),
        ParamSpec("axis", "vector", length=3, default=[0.0, 0.0, 1.0],
                  doc="the axis the placement may turn about"),
    ), doc="stable placements (the place_in_region sampler); none: upright as at the start"),
)


def _unit(v: Sequence[float], key: str) -> np.ndarray:
    a = np.asarray(v, dtype=float)
    n = float(np.linalg.norm(a))
    if n < 1e-9:
        raise ParamError(key, "a zero axis")
    return a / n


def affordances_from(entry: Mapping[str, Any], key: str) -> Affordances | None:
    """A body entry's affordances (None when it declares none)."""
    grasps = tuple(GraspSet(pose_matrix(g["pose"], f"{key}.grasps[{i}].pose"),
                            _unit(g["axis"], f"{key}.grasps[{i}].axis"))
                   for i, g in enumerate(entry.get("grasps") or ()))
    places = tuple(PlacementSet(pose_matrix(p["pose"], f"{key}.placements[{i}].pose"),
                                _unit(p["axis"], f"{key}.placements[{i}].axis"))
                   for i, p in enumerate(entry.get("placements") or ()))
    region = None
    if entry.get("region") is not None:
        lo = np.asarray(entry["region"]["min"], dtype=float)
        hi = np.asarray(entry["region"]["max"], dtype=float)
        if np.any(lo > hi):
            raise ParamError(f"{key}.region", "a min is above its max")
        region = (lo, hi)
    if not grasps and not places and region is None:
        return None
    return Affordances(grasps, region, places)


def axis_rotation(axis: np.ndarray, angle: float) -> np.ndarray:
    """The 4 x 4 rotation by ``angle`` (rad) about the unit ``axis`` (Rodrigues)."""
    x, y, z = axis
    K = np.array([[0.0, -z, y], [z, 0.0, -x], [-y, x, 0.0]])
    T = np.eye(4)
    T[:3, :3] = np.eye(3) + np.sin(angle) * K + (1.0 - np.cos(angle)) * (K @ K)
    return T
