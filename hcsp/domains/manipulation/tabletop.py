"""Table-top geometry for table clearing (thesis §4.3): supports, edges, overhangs, slide corridors.

Everything here is planar geometry on a static body's top
(:class:`~hcsp.domains.manipulation.domain.Surface`, an axis-aligned rectangle whose
frame ``T_world_top`` sits at the centre of the top, z up) and on round
objects standing on it (a glass, a plate: a disc of the object's
:attr:`~hcsp.domains.manipulation.domain.ObjectInfo.radius` around its origin, the
centre of its bottom face). Units are metres and radians; points are world
``(x, y)``.

An **edge** is one side of a top, named by its outward normal in the top's
frame: ``"+x"``, ``"-x"``, ``"+y"`` or ``"-y"``. Edge coordinates of a point
are ``(n, t)``: ``n`` the signed distance *beyond* the edge line along the
outward normal (negative on the table), ``t`` the position along the edge
from the top's centre line. A disc of radius ``r`` centred at ``n`` overhangs
the edge by ``n + r``.

A **slide corridor** is the area a disc sweeps when it slides in a straight
line from where it is to a point beyond an edge: the capsule around that
segment. :func:`blocks_slide` tells whether another disc lies in it.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from hcsp.core.state import State
from hcsp.domains.manipulation.transforms import pose_to_matrix

if TYPE_CHECKING:
    from hcsp.domains.manipulation.domain import ManipulationWorld, Surface

#: names of a top's four edges (outward normal in the top's frame).
EDGES: tuple[str, ...] = ("+x", "-x", "+y", "-y")
#: how far a plate must overhang an edge to count as *at the edge* (m): the
#: ``plate_at_edge`` predicate and the default of the rim-grasp sampler.
PLATE_EDGE_OVERHANG_M = 0.04
#: largest tilt (rad) of an object's z axis from the vertical that counts as upright.
UPRIGHT_TILT_RAD = 0.05


@dataclass(frozen=True)
class Edge:
    """One edge of a top.

    Attributes:
        surface: the top.
        name: ``"+x"``, ``"-x"``, ``"+y"`` or ``"-y"``.
        normal: outward unit normal in the world plane, shape (2,).
        tangent: unit vector along the edge (normal turned +90°), shape (2,).
        offset: distance from the top's centre to the edge line (m).
        half_length: half the edge's length (m).
    """

    surface: Surface
    name: str
    normal: np.ndarray
    tangent: np.ndarray
    offset: float
    half_length: float

    @property
    def centre(self) -> np.ndarray:
        """The top's centre, world ``(x, y)``."""
        return self.surface.T_world_top[:2, 3]

    def coords(self, xy: Sequence[float]) -> tuple[float, float]:
        """Edge coordinates ``(n, t)`` (m) of a world point."""
        d = np.asarray(xy, dtype=float)[:2] - self.centre
        return float(d @ self.normal) - self.offset, float(d @ self.tangent)

    def point(self, n: float, t: float) -> np.ndarray:
        """The world point ``(x, y)`` at edge coordinates ``(n, t)``."""
        return self.centre + (self.offset + n) * self.normal + t * self.tangent

    def overhang(self, xy: Sequence[float], radius: float) -> float:
        """How far a disc of ``radius`` centred at ``xy`` reaches past the edge (m; < 0: not)."""
        return self.coords(xy)[0] + radius


def edge(surface: Surface, name: str) -> Edge:
    """The edge ``name`` (one of :data:`EDGES`) of ``surface``'s top."""
    if name not in EDGES:
        raise ValueError(f"unknown edge {name!r} (known: {', '.join(EDGES)})")
    axis = 0 if name[1] == "x" else 1
    sign = 1.0 if name[0] == "+" else -1.0
    R = surface.T_world_top[:2, :2]
    normal = sign * R[:, axis]
    tangent = np.array([-normal[1], normal[0]])
    halves = (surface.half_x, surface.half_y)
    return Edge(surface, name, normal, tangent, float(halves[axis]), float(halves[1 - axis]))


def best_edge(surface: Surface, xy: Sequence[float], radius: float) -> tuple[Edge, float]:
    """The edge a disc overhangs most, and by how much (m; the first edge on ties)."""
    edges = [edge(surface, name) for name in EDGES]
    overhangs = [e.overhang(xy, radius) for e in edges]
    i = int(np.argmax(overhangs))
    return edges[i], float(overhangs[i])


def tilt(pose: Sequence[float]) -> float:
    """Angle (rad) between a pose's z axis and world z."""
    z = pose_to_matrix(pose)[:3, 2]
    return math.acos(max(-1.0, min(1.0, float(z[2]))))


def support(
    mw: ManipulationWorld, state: State, obj: str, *, height_tolerance: float = 0.005
) -> Surface | None:
    """The static top ``obj`` stands on in ``state``, or None.

    Standing on a top: the object's origin (its bottom centre) lies within
    the top's outline and at most ``height_tolerance`` (m) above or below it.
    """
    pose = mw.object_pose(state, obj)
    for name in mw.bodies:
        if name in mw.movable:
            continue
        top = mw.surface(name)
        local = pose[:3] - top.T_world_top[:3, 3]
        local = top.T_world_top[:3, :3].T @ local
        if (abs(local[0]) <= top.half_x and abs(local[1]) <= top.half_y
                and abs(local[2]) <= height_tolerance):
            return top
    return None


@dataclass(frozen=True)
class EdgeStatus:
    """Where a round object stands relative to its top's edges.

    Attributes:
        surface: the top it stands on (None: on no top).
        edge: the edge it overhangs most (None without a top).
        overhang: by how much (m; -inf without a top).
        centre_n: its centre's edge coordinate ``n`` (m; < 0: over the top).
        upright: its tilt is below :data:`UPRIGHT_TILT_RAD`.
        held: the robot holds it.
    """

    surface: Surface | None
    edge: Edge | None
    overhang: float
    centre_n: float
    upright: bool
    held: bool

    def at_edge(self, min_overhang: float = PLATE_EDGE_OVERHANG_M) -> bool:
        """Resting upright, not held, overhanging an edge by ``min_overhang`` (m) or more
        with its centre still over the top (so it would not fall)."""
        return (self.edge is not None and not self.held and self.upright
                and self.overhang >= min_overhang and self.centre_n < 0.0)


def edge_status(mw: ManipulationWorld, state: State, obj: str) -> EdgeStatus:
    """The :class:`EdgeStatus` of the movable object ``obj`` in ``state``."""
    pose = mw.object_pose(state, obj)
    held = obj in state.attachments
    upright = tilt(pose) < UPRIGHT_TILT_RAD
    top = support(mw, state, obj)
    if top is None:
        return EdgeStatus(None, None, -math.inf, math.inf, upright, held)
    radius = mw.object_info(obj).radius
    e, over = best_edge(top, pose[:2], radius)
    return EdgeStatus(top, e, over, e.coords(pose[:2])[0], upright, held)


def segment_distance(p: Sequence[float], a: Sequence[float], b: Sequence[float]) -> float:
    """Distance (m) from point ``p`` to the segment ``a``-``b`` (all world ``(x, y)``)."""
    p, a, b = (np.asarray(v, dtype=float)[:2] for v in (p, a, b))
    ab = b - a
    denom = float(ab @ ab)
    s = 0.0 if denom == 0.0 else float(np.clip((p - a) @ ab / denom, 0.0, 1.0))
    return float(np.linalg.norm(p - (a + s * ab)))


def slide_goal(e: Edge, xy: Sequence[float], radius: float, overhang: float,
               *, lateral: float = 0.0) -> np.ndarray:
    """Where a disc at ``xy`` ends when slid straight to overhang edge ``e`` by ``overhang``
    (m), shifted ``lateral`` (m) along the edge; world ``(x, y)``."""
    _, t = e.coords(xy)
    return e.point(overhang - radius, t + lateral)


def blocks_slide(
    e: Edge, start: Sequence[float], radius: float, other: Sequence[float], other_radius: float,
    *, overhang: float, clearance: float = 0.0,
) -> bool:
    """Does a disc (``other``, ``other_radius``) lie in the corridor of a disc of ``radius``
    sliding from ``start`` straight across edge ``e`` until it overhangs by ``overhang``?

    ``clearance`` (m) widens the corridor (for placements that must keep away).
    """
    goal = slide_goal(e, start, radius, overhang)
    return segment_distance(other, start, goal) < radius + other_radius + clearance
