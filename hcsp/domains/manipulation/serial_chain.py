"""Forward kinematics and the geometric Jacobian of a serial joint chain, in numpy.

The IK's Newton refinement (:class:`~hcsp.domains.manipulation.kinematics.ArmIK`)
needs the hand's pose and the Jacobian at every step. Asking pybullet for
them means setting the joints, computing the link state and then the
Jacobian: three calls and their conversions, about 0.2 ms a step. The chain
from the arm's base to the hand is seven revolute joints, so numpy does the
same in a few tens of microseconds, from the same URDF.

Any serial chain: revolute and continuous joints (radians) and prismatic
joints (metres), fixed joints folded in; mimic joints are refused on the chain.

Frames: every transform is a 4×4 homogeneous matrix in the chain's base link
(``panda_link0`` for the Panda's arm); the Jacobian is ``(6, n)``: linear
velocity of a point fixed in the tip link (its origin unless given; m per unit
of joint) over angular velocity (rad per unit), both in the base frame.
"""

from __future__ import annotations

import numpy as np
import yourdfpy


class SerialChain:
    """The movable joints from ``base_link`` to ``tip_link`` of a URDF.

    Args:
        urdf_path: the URDF file (meshes are not loaded).
        base_link: the chain's root link (its frame is the base frame).
        tip_link: the link whose pose and Jacobian are computed.
        joints: the chain's movable joints, in the order of the joint vector;
            they must be exactly the movable joints on the path.

    Raises:
        ValueError: a link is not in the URDF, ``tip_link`` does not descend
            from ``base_link`` (the chain is not serial), or the path's movable
            joints are not ``joints`` (or one is a mimic or planar/floating joint).
    """

    def __init__(self, urdf_path: str, base_link: str, tip_link: str,
                 joints: tuple[str, ...]) -> None:
        robot = yourdfpy.URDF.load(urdf_path, load_meshes=False, build_scene_graph=False,
                                   build_collision_scene_graph=False,
                                   load_collision_meshes=False).robot
        by_child = {j.child: j for j in robot.joints}
        links = {link.name for link in robot.links}
        for name in (base_link, tip_link):
            if name not in links:
                raise ValueError(f"{urdf_path}: no link {name!r}")
        path = []
        link = tip_link
        while link != base_link:
            if link not in by_child:
                raise ValueError(f"{urdf_path}: {tip_link!r} does not descend from {base_link!r}")
            path.append(by_child[link])
            link = by_child[link].parent
        path.reverse()
        movable = [j for j in path if j.type != "fixed"]
        if tuple(j.name for j in movable) != tuple(joints) or any(
                j.type not in ("revolute", "continuous", "prismatic") or j.mimic is not None
                for j in movable):
            raise ValueError(f"{urdf_path}: the joints from {base_link!r} to {tip_link!r} are "
                             f"{[(j.name, j.type) for j in movable]}, expected the revolute or "
                             f"prismatic joints {list(joints)}")
        # fold fixed joints into the transform before the next movable joint (or the tail);
        # a revolute joint's transform B_i·R_i(θ) = M0_i + sin θ·M1_i + (1 − cos θ)·M2_i
        # (Rodrigues, R = I + sin θ·K + (1 − cos θ)·K², K the axis' cross-product matrix);
        # a prismatic one's B_i·Trans(d·axis) = M0_i + d·M1_i with M1_i = B_i·[0 axis; 0 0]
        before: list[np.ndarray] = []
        axes: list[np.ndarray] = []
        T = np.eye(4)
        for j in path:
            T = T @ (np.eye(4) if j.origin is None else np.asarray(j.origin, dtype=float))
            if j.type != "fixed":
                axis = np.asarray(j.axis, dtype=float)
                before.append(T)
                axes.append(axis / np.linalg.norm(axis))
                T = np.eye(4)
        self._tail = T
        self.dof = len(movable)
        self._axes = np.array(axes).reshape(self.dof, 3)
        self._prismatic = np.array([j.type == "prismatic" for j in movable], dtype=bool)
        self._any_prismatic = bool(self._prismatic.any())
        K = np.zeros((self.dof, 4, 4))
        x, y, z = self._axes.T
        K[:, 0, 1], K[:, 0, 2], K[:, 1, 2] = -z, y, -x
        K[:, 1, 0], K[:, 2, 0], K[:, 2, 1] = z, -y, x
        K2 = K @ K
        K[self._prismatic] = 0.0
        K[self._prismatic, :3, 3] = self._axes[self._prismatic]
        K2[self._prismatic] = 0.0
        B = np.array(before).reshape(self.dof, 4, 4)
        self._M0, self._M1, self._M2 = B, B @ K, B @ K2

    def _products(self, q: np.ndarray) -> np.ndarray:
        """``(dof, 4, 4)``: the pose of each joint's child link in the base frame."""
        q = np.asarray(q, dtype=float)
        a, b = np.sin(q), 1.0 - np.cos(q)
        if self._any_prismatic:
            a = np.where(self._prismatic, q, a)
            b = np.where(self._prismatic, 0.0, b)
        M = self._M0 + a[:, None, None] * self._M1 + b[:, None, None] * self._M2
        for i in range(1, self.dof):
            M[i] = M[i - 1] @ M[i]
        return M

    def fk(self, q: np.ndarray) -> np.ndarray:
        """4×4 pose of the tip link in the base frame at joints ``q`` (rad or m), shape
        ``(dof,)``."""
        return self._products(q)[-1] @ self._tail

    def fk_batch(self, q: np.ndarray) -> np.ndarray:
        """``(n, 4, 4)``: :meth:`fk` of each row of ``q`` ``(n, dof)``, in one pass."""
        q = np.asarray(q, dtype=float).reshape(-1, self.dof)
        a, b = np.sin(q), 1.0 - np.cos(q)
        if self._any_prismatic:
            a = np.where(self._prismatic, q, a)
            b = np.where(self._prismatic, 0.0, b)
        M = self._M0 + a[:, :, None, None] * self._M1 + b[:, :, None, None] * self._M2
        T = M[:, 0]
        for i in range(1, self.dof):
            T = T @ M[:, i]
        return T @ self._tail

    def fk_jacobian(self, q: np.ndarray, point: np.ndarray | None = None,
                    ) -> tuple[np.ndarray, np.ndarray]:
        """The tip's pose (4×4, base frame) and the geometric Jacobian ``(6, dof)`` at
        ``point`` (m, in the tip frame; None: its origin): rows 0–2 linear, rows 3–5
        angular, in the base frame (a prismatic joint's column: its axis, then zeros)."""
        P = self._products(q)
        T = P[-1] @ self._tail
        p = T[:3, 3] if point is None else T[:3, :3] @ point + T[:3, 3]
        # a joint's rotation leaves its own axis and origin where its fixed transform put them
        axes = (P[:, :3, :3] @ self._axes[:, :, None])[:, :, 0]
        r = p - P[:, :3, 3]  # joint origin -> point, (dof, 3)
        J = np.empty((6, self.dof))
        J[0] = axes[:, 1] * r[:, 2] - axes[:, 2] * r[:, 1]  # axis × r (np.cross is slow)
        J[1] = axes[:, 2] * r[:, 0] - axes[:, 0] * r[:, 2]
        J[2] = axes[:, 0] * r[:, 1] - axes[:, 1] * r[:, 0]
        J[3:] = axes.T
        if self._any_prismatic:
            J[:3, self._prismatic] = axes[self._prismatic].T
            J[3:, self._prismatic] = 0.0
        return T, J
