"""Forward kinematics of many configurations of one joint group at once (numpy).

:class:`BatchFK` reads the joint tree from URDF text and folds every joint
that does not move with the group (fixed joints and the other groups' joints
at their current values) into constants. What is left is one *slot* per
moving joint: the world frame of that joint's child link, as rotations
``(n, m, 3, 3)`` and positions ``(n, m, 3)`` for ``n`` configurations. Any
link's frame is a constant transform from its nearest moving ancestor's slot
(or from the world, slot -1): :meth:`BatchFK.anchor`.

The robot's root link is the world frame (pybullet loads it at the origin).
Revolute, continuous and prismatic joints; angles in rad, lengths in m.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

from hcsp.domains.manipulation.transforms import xyzrpy_to_matrix


@dataclass(frozen=True)
class UrdfJoint:
    """A URDF joint: type, parent and child links, origin (4x4), unit axis."""

    name: str
    kind: str
    parent: str
    child: str
    origin: np.ndarray
    axis: np.ndarray


def urdf_joints(urdf_text: str) -> dict[str, UrdfJoint]:
    """Child link -> the joint above it."""
    out = {}
    for j in ET.fromstring(urdf_text).iter("joint"):
        origin = j.find("origin")
        xyz = rpy = "0 0 0"
        if origin is not None:
            xyz, rpy = origin.get("xyz", xyz), origin.get("rpy", rpy)
        axis_el = j.find("axis")
        axis = np.array([float(v) for v in (axis_el.get("xyz", "1 0 0") if axis_el is not None
                                            else "1 0 0").split()])
        child, parent = j.find("child").get("link"), j.find("parent").get("link")
        T = xyzrpy_to_matrix([*map(float, xyz.split()), *map(float, rpy.split())])
        norm = float(np.linalg.norm(axis))
        out[child] = UrdfJoint(j.get("name"), j.get("type"), parent, child, T,
                               axis / norm if norm > 0 else np.array([1.0, 0.0, 0.0]))
    return out


def _axis_matrix(kind: str, axis: np.ndarray, q: float) -> np.ndarray:
    M = np.eye(4)
    if kind == "prismatic":
        M[:3, 3] = axis * q
    elif kind in ("revolute", "continuous"):
        K = np.array([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0]])
        M[:3, :3] = np.eye(3) + np.sin(q) * K + (1 - np.cos(q)) * (K @ K)
    return M


class BatchFK:
    """World frames of a group's moving joints for batches of group configurations.

    Args:
        urdf_text: the robot's URDF.
        moving: joint name -> ``(column, a, b)``: the joint's value is
            ``a * q[:, column] + b`` for group configurations ``q`` ``(n, d)``.
        values: every other joint's (fixed) value (rad or m; missing: 0).
    """

    def __init__(self, urdf_text: str, moving: Mapping[str, tuple[int, float, float]],
                 values: Mapping[str, float]) -> None:
        self._by_child = urdf_joints(urdf_text)
        self._moving = dict(moving)
        self._values = dict(values)
        unknown = [n for n in moving if n not in {j.name for j in self._by_child.values()}]
        if unknown:
            raise ValueError(f"the URDF has no joints {unknown}")
        self._anchor: dict[str, tuple[int, np.ndarray]] = {}
        self._steps: list[tuple] = []  # (parent slot, C (4, 4), kind, K, KK, axis, col, a, b)
        for joint in self._by_child.values():
            if joint.name in self._moving:
                self.anchor(joint.child)
        self._cols = np.array([st[6] for st in self._steps], dtype=int)
        self._ga = np.array([st[7] for st in self._steps], dtype=float)
        self._gb = np.array([st[8] for st in self._steps], dtype=float)

    def anchor(self, link: str) -> tuple[int, np.ndarray]:
        """``(slot, T)``: ``link``'s frame is ``slot``'s frame (world for -1) times ``T`` (4x4)."""
        hit = self._anchor.get(link)
        if hit is not None:
            return hit
        joint = self._by_child.get(link)
        if joint is None:  # the root
            out = (-1, np.eye(4))
        else:
            slot, T_parent = self.anchor(joint.parent)
            C = T_parent @ joint.origin
            if joint.name in self._moving:
                col, a, b = self._moving[joint.name]
                K = np.array([[0, -joint.axis[2], joint.axis[1]],
                              [joint.axis[2], 0, -joint.axis[0]],
                              [-joint.axis[1], joint.axis[0], 0]])
                self._steps.append((slot, C, joint.kind, C[:3, :3] @ K, C[:3, :3] @ K @ K,
                                    C[:3, :3] @ joint.axis, col, a, b))
                out = (len(self._steps) - 1, np.eye(4))
            else:
                out = (slot, C @ _axis_matrix(joint.kind, joint.axis,
                                              self._values.get(joint.name, 0.0)))
        self._anchor[link] = out
        return out

    @property
    def slots(self) -> int:
        """Number of moving frames."""
        return len(self._steps)

    def slot_parent(self, slot: int) -> int:
        """The slot whose frame ``slot``'s joint hangs from (-1: a constant frame)."""
        return int(self._steps[slot][0])

    def frames(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Slot rotations ``(n, m, 3, 3)`` and positions ``(n, m, 3)`` for ``q`` ``(n, d)``."""
        q = np.asarray(q, dtype=float)
        n = len(q)
        m = len(self._steps)
        R = np.empty((n, m, 3, 3))
        p = np.empty((n, m, 3))
        if m == 0:
            return R, p
        V = q[:, self._cols] * self._ga + self._gb  # (n, m) joint values
        S, C1 = np.sin(V), 1.0 - np.cos(V)
        for k, (slot, C, kind, A, B, axis_c, _col, _a, _b) in enumerate(self._steps):
            Rc, pc = C[:3, :3], C[:3, 3]
            if kind == "prismatic":
                Rj = np.broadcast_to(Rc, (n, 3, 3))
                pj = pc + V[:, k, None] * axis_c
            else:
                Rj = Rc + S[:, k, None, None] * A + C1[:, k, None, None] * B
                pj = pc
            if slot < 0:
                R[:, k] = Rj
                p[:, k] = pj
            else:
                Rp = R[:, slot]
                R[:, k] = Rp @ Rj
                p[:, k] = p[:, slot] + Rp @ pj if pj.ndim == 1 else (
                    p[:, slot] + (Rp @ pj[..., None])[..., 0])
        return R, p
