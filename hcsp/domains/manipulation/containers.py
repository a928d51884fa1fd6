"""Containers (the bin): where their inside floor and opening are, and what is in them.

A *container* is a static body whose model is an open box we know the
dimensions of: the generated ``assets:bin`` (:mod:`hcsp.domains.manipulation.assets`,
0.40 × 0.30 × 0.25 m outside, 0.01 m walls and floor), at any ``scale`` and
any yaw. Its geometry comes from the model's dimensions and the body's pose
and scale, not from a bounding box (the walls would hide the floor):

* the *floor frame* sits at the centre of the inside floor's top face, z up;
* the *interior* is the rectangle ``|x| <= half_x, |y| <= half_y`` of that
  frame (inside the walls), ``depth`` metres deep up to the rim.

Dropping an object into a container (the ``drop_into`` action,
:mod:`hcsp.domains.manipulation.drop_into`) sets it upright on that floor; whether it
would land in anything is a real pybullet query, :func:`landing_collision`
(the collision world does not check two free objects against each other).
Distances in metres, angles in radians, frames as in :mod:`.domain`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from hcsp.core.state import State
from hcsp.domains.manipulation.transforms import invert, pose_to_matrix

if TYPE_CHECKING:
    from hcsp.domains.manipulation.domain import ManipulationWorld

#: how far from vertical (rad) a container's z axis may be
MAX_CONTAINER_TILT = 1e-3


@dataclass(frozen=True)
class Container:
    """The inside of an open box standing upright.

    Attributes:
        name: the body's name.
        T_world_floor: 4x4 frame at the centre of the inside floor's top, z up (world).
        half_x, half_y: half extents of the interior along the floor frame's x and y (m).
        depth: from the floor's top to the rim's top (m).
    """

    name: str
    T_world_floor: np.ndarray
    half_x: float
    half_y: float
    depth: float

    @property
    def floor_z(self) -> float:
        """World height of the inside floor's top (m)."""
        return float(self.T_world_floor[2, 3])

    @property
    def rim_z(self) -> float:
        """World height of the rim's top (m)."""
        return self.floor_z + self.depth

    def local_xy(self, xy: np.ndarray) -> np.ndarray:
        """World points ``(..., 2)`` in the floor frame's x, y (m)."""
        xy = np.asarray(xy, dtype=float)
        T = invert(self.T_world_floor)
        return xy @ T[:2, :2].T + T[:2, 3]

    def world_xy(self, local: np.ndarray) -> np.ndarray:
        """Floor-frame points ``(..., 2)`` in world x, y (m)."""
        local = np.asarray(local, dtype=float)
        T = self.T_world_floor
        return local @ T[:2, :2].T + T[:2, 3]

    def holds(self, xy: np.ndarray, *, radius: float = 0.0) -> bool:
        """Does a disc of ``radius`` at world ``xy`` lie inside the interior's outline?"""
        lx, ly = self.local_xy(xy)
        return abs(lx) <= self.half_x - radius and abs(ly) <= self.half_y - radius


def _bin_model() -> tuple[Path, tuple[float, float, float], float]:
    """URDF path, outer size and wall thickness (m) of the generated bin model."""
    from hcsp.domains.manipulation.assets import BIN_SIZE, BIN_WALL, asset_urdf

    return Path(asset_urdf("bin")).resolve(), BIN_SIZE, BIN_WALL


def container(world: ManipulationWorld, name: str) -> Container:
    """The container body ``name`` of ``world``.

    Raises:
        ValueError: ``name`` is not a static body, is not a bin model, or is tilted
            (one line, naming the body).
    """
    spec = world.bodies.get(name)
    if spec is None or spec.movable:
        static = [n for n, b in world.bodies.items() if not b.movable]
        raise ValueError(f"unknown static body {name!r} (known: {', '.join(static)})")
    urdf, (sx, sy, sz), wall = _bin_model()
    if Path(spec.urdf).resolve() != urdf:
        raise ValueError(f"{name!r} is not a container: only the bin model (assets:bin) is one")
    T_world_body = pose_to_matrix(spec.pose)
    if math.acos(min(1.0, float(T_world_body[2, 2]))) > MAX_CONTAINER_TILT:
        raise ValueError(f"container {name!r} must stand upright (its z axis is tilted)")
    s = float(spec.scale)
    T_body_floor = np.eye(4)
    T_body_floor[2, 3] = wall * s
    return Container(name, T_world_body @ T_body_floor, (sx / 2 - wall) * s,
                     (sy / 2 - wall) * s, (sz - wall) * s)


def objects_inside(world: ManipulationWorld, state: State, box: Container,
                   *, exclude: str = "") -> list[str]:
    """Free (not held) movable objects of ``state`` whose base lies within ``box``'s
    outline and below its rim."""
    out = []
    for name in world.movable:
        if name == exclude or name in state.attachments:
            continue
        pose = np.asarray(state[name], dtype=float)
        if box.holds(pose[:2]) and box.floor_z - 0.01 <= pose[2] <= box.rim_z:
            out.append(name)
    return out


def landing_collision(world: ManipulationWorld, state: State, name: str) -> str | None:
    """Does the free object ``name`` penetrate anything where ``state`` puts it?

    Places everything as in ``state`` and asks pybullet for the closest points
    between ``name`` and every other body and the robot; a contact deeper than
    the world's penetration tolerance is a collision. Returns None or a one-line
    reason naming what it would land in.
    """
    from hcsp.domains.manipulation.quiet_pybullet import pb

    col = world.collision
    col.apply(state)
    cid, me = col.client_id, col.body_ids[name]
    others = [(other, body) for other, body in col.body_ids.items() if other != name]
    others.append(("the robot", col.robot_id))
    worst: tuple[float, str] | None = None
    for other, body in others:
        for c in pb.getClosestPoints(me, body, 0.0, physicsClientId=cid):
            if c[8] < -col.tolerance and (worst is None or c[8] < worst[0]):
                worst = (c[8], other)
    if worst is None:
        return None
    return f"{name} would land in {worst[1]} (penetration {-worst[0] * 1000:.1f} mm)"
