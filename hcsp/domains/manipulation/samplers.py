"""Pose samplers for the sampled pose set action (§3.2.3), registered by name.

A sampler is the thesis's "human specified function" that proposes goals for
one expansion: a *hand* sampler returns a tool pose ``T_world_tool`` (4x4),
a *base* sampler a planar base pose ``(x, y, theta)``. Scene files name
samplers; :data:`SAMPLERS` is the registry (nothing in a file is evaluated).

Samplers receive the :class:`~hcsp.domains.manipulation.domain.ManipulationWorld`,
the source state, a seeded generator and their validated parameters, and
raise :class:`SampleFailure` with a reason when they cannot propose anything.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, Literal

import numpy as np

from hcsp.core.params import ParamSpec
from hcsp.core.registry import DuplicateRegistration
from hcsp.core.state import State
from hcsp.domains.manipulation.transforms import (
    invert,
    pose_to_matrix,
    rpy_to_matrix,
    se2_to_matrix,
)

if TYPE_CHECKING:
    from hcsp.domains.manipulation.domain import ManipulationWorld, Surface


class SampleFailure(RuntimeError):
    """A sampler could not propose a pose (the message says why)."""


SamplerFn = Callable[
    ["ManipulationWorld", State, np.random.Generator, Mapping[str, Any]], np.ndarray
]


@dataclass(frozen=True)
class SamplerType:
    """A registered pose sampler."""

    name: str
    kind: Literal["hand", "base"]
    fn: SamplerFn
    params: tuple[ParamSpec, ...]
    doc: str

    def schema(self) -> dict[str, Any]:
        return {
            "name": self.name,
            "kind": self.kind,
            "doc": self.doc,
            "params": [p.to_dict() for p in self.params],
        }


SAMPLERS: dict[str, SamplerType] = {}


def register_sampler(
    name: str, *, kind: Literal["hand", "base"], params: tuple[ParamSpec, ...] = (), doc: str
) -> Callable[[SamplerFn], SamplerFn]:
    """Decorator registering a pose sampler under ``name``."""

    def deco(fn: SamplerFn) -> SamplerFn:
        if name in SAMPLERS:
            raise DuplicateRegistration(f"pose sampler {name!r} is already registered")
        SAMPLERS[name] = SamplerType(name, kind, fn, tuple(params), doc)
        return fn

    return deco


def sampler(name: str) -> SamplerType:
    """The sampler ``name``; KeyError naming the known ones otherwise."""
    if name not in SAMPLERS:
        raise KeyError(f"unknown pose sampler {name!r} (known: {', '.join(sorted(SAMPLERS))})")
    return SAMPLERS[name]


# -- grasps ---------------------------------------------------------------------

_OBJECT = ParamSpec("object", "str", required=True, ref="movable",
                    doc="the movable object to grasp")


def _approach_yaw(mw: ManipulationWorld, state: State, obj_xy: np.ndarray) -> float:
    """Heading (rad) from the robot's arm base towards ``obj_xy``."""
    arm_xy = mw.T_world_arm(state)[:2, 3]
    d = obj_xy - arm_xy
    return math.atan2(d[1], d[0])


@register_sampler(
    "side_grasp",
    kind="hand",
    params=(
        _OBJECT,
        ParamSpec("height_min", "float", default=0.35, minimum=0.0, maximum=1.0,
                  doc="lowest grasp height, as a fraction of the object's height"),
        ParamSpec("height_max", "float", default=0.7, minimum=0.0, maximum=1.0,
                  doc="highest grasp height, as a fraction of the object's height"),
        ParamSpec("spread", "float", default=1.0, minimum=0.0, maximum=math.pi,
                  doc="approach directions within this angle (rad) of the robot's bearing"),
    ),
    doc="Side grasps of an upright object: the tool on its axis, approaching horizontally.",
)
def side_grasp(
    mw: ManipulationWorld, state: State, rng: np.random.Generator, params: Mapping[str, Any]
) -> np.ndarray:
    info = mw.object_info(params["object"])
    T_world_obj = pose_to_matrix(mw.object_pose(state, info.name))
    lo, hi = sorted((params["height_min"], params["height_max"]))
    h = rng.uniform(lo, hi) * info.height
    yaw = _approach_yaw(mw, state, T_world_obj[:2, 3]) + rng.uniform(
        -params["spread"], params["spread"]
    )
    # tool z (approach) horizontal along yaw, tool x along the object's axis (up for an
    # upright object), fingers closing along tool y
    z = np.array([math.cos(yaw), math.sin(yaw), 0.0])
    x = np.array([0.0, 0.0, 1.0])
    y = np.cross(z, x)
    T = np.eye(4)
    T[:3, :3] = np.column_stack([x, y, z])
    T[:3, 3] = T_world_obj[:3, 3] + T_world_obj[:3, 2] * h
    return T


@register_sampler(
    "top_grasp",
    kind="hand",
    params=(
        _OBJECT,
        ParamSpec("depth", "float", default=0.03, minimum=0.0,
                  doc="how far below the object's top the tool frame goes (m)"),
    ),
    doc="Top grasps: the tool pointing down onto the object's top, any yaw.",
)
def top_grasp(
    mw: ManipulationWorld, state: State, rng: np.random.Generator, params: Mapping[str, Any]
) -> np.ndarray:
    info = mw.object_info(params["object"])
    T_world_obj = pose_to_matrix(mw.object_pose(state, info.name))
    T = np.eye(4)
    T[:3, :3] = T_world_obj[:3, :3] @ rpy_to_matrix(math.pi, 0.0, rng.uniform(-math.pi, math.pi))
    depth = min(params["depth"], info.height)
    T[:3, 3] = T_world_obj[:3, 3] + T_world_obj[:3, 2] * (info.height - depth)
    return T


# -- placements -------------------------------------------------------------------


def _point_on_top(
    top: Surface, rng: np.random.Generator, *, margin: float, height: float = 0.0
) -> np.ndarray:
    """A world point (homogeneous 4-vector) uniform on ``top`` shrunk by ``margin``,
    ``height`` above it; the centre line where the top is narrower than the margin."""
    lx = rng.uniform(-top.half_x + margin, top.half_x - margin) if top.half_x > margin else 0.0
    ly = rng.uniform(-top.half_y + margin, top.half_y - margin) if top.half_y > margin else 0.0
    return top.T_world_top @ np.array([lx, ly, height, 1.0])


@register_sampler(
    "place_on_surface",
    kind="hand",
    params=(
        _OBJECT,
        ParamSpec("surface", "str", required=True, ref="static",
                  doc="the body whose top to place on"),
        ParamSpec("margin", "float", default=0.08, minimum=0.0,
                  doc="keep the object this far inside the top's edges (m)"),
        ParamSpec("clearance", "float", default=0.002, minimum=0.0,
                  doc="height of the object's bottom above the top (m)"),
        ParamSpec("reach", "float", default=0.8, minimum=0.0, exclusive_minimum=True,
                  doc="only places within this distance of the arm's base (m)"),
        ParamSpec("tries", "int", default=50, minimum=1, doc="rejection-sampling attempts"),
    ),
    doc="Placements of a held object upright on a surface region, any yaw, within reach.",
)
def place_on_surface(
    mw: ManipulationWorld, state: State, rng: np.random.Generator, params: Mapping[str, Any]
) -> np.ndarray:
    name = params["object"]
    attachment = state.attachments.get(name)
    if attachment is None:
        raise SampleFailure(f"{name} is not held")
    top = mw.surface(params["surface"])
    arm = mw.T_world_arm(state)[:3, 3]
    for _ in range(params["tries"]):
        p = _point_on_top(top, rng, margin=params["margin"], height=params["clearance"])
        if np.linalg.norm(p[:2] - arm[:2]) <= params["reach"]:
            break
    else:
        raise SampleFailure(
            f"no place on {top.name} within {params['reach']} m of the arm "
            f"in {params['tries']} tries"
        )
    T_world_obj = se2_to_matrix(p[0], p[1], rng.uniform(-math.pi, math.pi), z=p[2])
    T_world_obj[:3, :3] = top.T_world_top[:3, :3] @ T_world_obj[:3, :3]
    return T_world_obj @ invert(mw.T_tool_link(attachment.link) @ attachment.T_link_obj)


# -- base poses ---------------------------------------------------------------------


@register_sampler(
    "base_near",
    kind="base",
    params=(
        ParamSpec("target", "str", required=True, ref="body",
                  doc="an object (its position) or a body with a top (a point on it)"),
        ParamSpec("distance_min", "float", default=0.55, minimum=0.0, doc="metres"),
        ParamSpec("distance_max", "float", default=0.75, minimum=0.0, doc="metres"),
        ParamSpec("heading_noise", "float", default=0.4, minimum=0.0,
                  doc="deviation (rad) from facing the target"),
        ParamSpec("margin", "float", default=0.1, minimum=0.0,
                  doc="on a body target: stay this far inside its top's edges (m)"),
        ParamSpec("clearance", "float", default=0.02, minimum=0.0,
                  doc="keep the base footprint this far from static bodies' outlines (m)"),
        ParamSpec("tries", "int", default=50, minimum=1, doc="rejection-sampling attempts"),
        ParamSpec("scan", "bool", default=False,
                  doc="check each candidate with the collision world too (the base and arm "
                      "as in the state); when every try fails, scan the ring around the "
                      "target (5 degree, 2.5 cm cells) in a random order: fails only when "
                      "no cell is clear"),
    ),
    doc="Base poses facing a target from a distance, footprint clear of static bodies.",
)
def base_near(
    mw: ManipulationWorld, state: State, rng: np.random.Generator, params: Mapping[str, Any]
) -> np.ndarray:
    target = params["target"]
    lo, hi = sorted((params["distance_min"], params["distance_max"]))
    collides = mw.checker(state, "base") if params["scan"] else None

    def clear(x: float, y: float, theta: float) -> bool:
        return (mw.base_footprint_clear(x, y, theta, clearance=params["clearance"])
                and (collides is None or collides(np.array([x, y, theta])) is None))

    for _ in range(params["tries"]):
        if target in mw.movable:
            goal_xy = np.asarray(mw.object_pose(state, target)[:2])
        else:
            goal_xy = _point_on_top(mw.surface(target), rng, margin=params["margin"])[:2]
        phi = rng.uniform(-math.pi, math.pi)
        d = rng.uniform(lo, hi)
        x, y = goal_xy + d * np.array([math.cos(phi), math.sin(phi)])
        # facing the goal with the arm's mount offset taken into account
        theta = phi + math.pi + rng.uniform(-params["heading_noise"], params["heading_noise"])
        if clear(x, y, theta):
            return np.array([x, y, theta])
    if params["scan"]:
        pose = _scan_ring(mw, goal_xy, lo, hi, rng, clearance=params["clearance"], clear=clear)
        if pose is not None:
            return pose
        raise SampleFailure(f"no clear base pose {lo:.2f}-{hi:.2f} m from {target} "
                            f"(ring scanned)")
    raise SampleFailure(f"no clear base pose near {target} in {params['tries']} tries")


def _scan_ring(mw: ManipulationWorld, goal_xy: np.ndarray, lo: float, hi: float,
               rng: np.random.Generator, *, clearance: float,
               clear: Callable[[float, float, float], bool]) -> np.ndarray | None:
    """A base pose ``(x, y, theta)`` facing ``goal_xy`` (world, m) from ``lo``..``hi`` m:
    the cells of a 5 degree x 2.5 cm grid over that ring whose footprint is clear, in a
    random order, each tried at a random point inside it and at its centre with ``clear``;
    None when none passes."""
    step = 2 * math.pi / 72
    phis = np.linspace(-math.pi, math.pi, 72, endpoint=False)
    ds = np.arange(lo, hi + 1e-9, 0.025) if hi > lo else np.array([lo])

    def pose(phi: float, d: float) -> tuple[float, float, float]:
        x, y = goal_xy + d * np.array([math.cos(phi), math.sin(phi)])
        return float(x), float(y), phi + math.pi

    cells = [(phi, d) for phi in phis for d in ds
             if mw.base_footprint_clear(*pose(phi, d), clearance=clearance)]
    for k in rng.permutation(len(cells)):
        phi, d = cells[int(k)]
        jittered = (phi + rng.uniform(-0.5, 0.5) * step,
                    min(max(d + rng.uniform(-0.0125, 0.0125), lo), hi))
        for candidate in (pose(*jittered), pose(phi, d)):
            if clear(*candidate):
                return np.array(candidate)
    return None


