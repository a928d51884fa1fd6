"""Rigid transforms in numpy: poses as 7-vectors and 4x4 matrices.

Conventions (used across :mod:`hcsp.domains.manipulation`):

* a *pose* is a 7-vector ``(x, y, z, qx, qy, qz, qw)``: position in metres and
  a unit quaternion, scalar last (pybullet's order);
* ``T_a_b`` is the 4x4 homogeneous transform of frame ``b`` expressed in frame
  ``a`` (so ``T_world_obj = T_world_hand @ T_hand_obj``);
* SE(2) base poses are ``(x, y, theta)``, metres and radians, about world z.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np


def quat_to_matrix(q: Sequence[float]) -> np.ndarray:
    """3x3 rotation of the unit quaternion ``(qx, qy, qz, qw)`` (normalised first)."""
    x, y, z, w = np.asarray(q, dtype=float) / np.linalg.norm(q)
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
            [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
            [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
        ]
    )


def matrix_to_quat(R: np.ndarray) -> np.ndarray:
    """Unit quaternion ``(qx, qy, qz, qw)`` of a 3x3 rotation, with ``qw >= 0``."""
    R = np.asarray(R, dtype=float)
    tr = R[0, 0] + R[1, 1] + R[2, 2]
    if tr > 0:
        s = math.sqrt(tr + 1.0) * 2
        q = [(R[2, 1] - R[1, 2]) / s, (R[0, 2] - R[2, 0]) / s, (R[1, 0] - R[0, 1]) / s, s / 4]
    elif R[0, 0] > R[1, 1] and R[0, 0] > R[2, 2]:
        s = math.sqrt(1.0 + R[0, 0] - R[1, 1] - R[2, 2]) * 2
        q = [s / 4, (R[0, 1] + R[1, 0]) / s, (R[0, 2] + R[2, 0]) / s, (R[2, 1] - R[1, 2]) / s]
    elif R[1, 1] > R[2, 2]:
        s = math.sqrt(1.0 + R[1, 1] - R[0, 0] - R[2, 2]) * 2
        q = [(R[0, 1] + R[1, 0]) / s, s / 4, (R[1, 2] + R[2, 1]) / s, (R[0, 2] - R[2, 0]) / s]
    else:
        s = math.sqrt(1.0 + R[2, 2] - R[0, 0] - R[1, 1]) * 2
        q = [(R[0, 2] + R[2, 0]) / s, (R[1, 2] + R[2, 1]) / s, s / 4, (R[1, 0] - R[0, 1]) / s]
    out = np.array(q, dtype=float)
    out /= np.linalg.norm(out)
    return -out if out[3] < 0 else out


def pose_to_matrix(pose: Sequence[float]) -> np.ndarray:
    """4x4 transform of a pose 7-vector."""
    pose = np.asarray(pose, dtype=float)
    if pose.shape != (7,):
        raise ValueError(f"a pose has 7 numbers (x y z qx qy qz qw), got shape {pose.shape}")
    T = np.eye(4)
    T[:3, :3] = quat_to_matrix(pose[3:])
    T[:3, 3] = pose[:3]
    return T


def matrix_to_pose(T: np.ndarray) -> np.ndarray:
    """Pose 7-vector of a 4x4 transform."""
    T = np.asarray(T, dtype=float)
    return np.concatenate([T[:3, 3], matrix_to_quat(T[:3, :3])])


def rpy_to_matrix(roll: float, pitch: float, yaw: float) -> np.ndarray:
    """3x3 rotation R = Rz(yaw) Ry(pitch) Rx(roll) (URDF's fixed-axis rpy)."""
    cr, sr = math.cos(roll), math.sin(roll)
    cp, sp = math.cos(pitch), math.sin(pitch)
    cy, sy = math.cos(yaw), math.sin(yaw)
    Rx = np.array([[1, 0, 0], [0, cr, -sr], [0, sr, cr]])
    Ry = np.array([[cp, 0, sp], [0, 1, 0], [-sp, 0, cp]])
    Rz = np.array([[cy, -sy, 0], [sy, cy, 0], [0, 0, 1]])
    return Rz @ Ry @ Rx


def matrix_to_rpy(R: np.ndarray) -> np.ndarray:
    """``(roll, pitch, yaw)`` of a 3x3 rotation (inverse of :func:`rpy_to_matrix`)."""
    R = np.asarray(R, dtype=float)
    pitch = math.asin(-max(-1.0, min(1.0, R[2, 0])))
    if abs(R[2, 0]) < 1 - 1e-9:
        roll = math.atan2(R[2, 1], R[2, 2])
        yaw = math.atan2(R[1, 0], R[0, 0])
    else:  # gimbal lock: put everything in yaw
        roll = 0.0
        yaw = math.atan2(-R[0, 1], R[1, 1])
    return np.array([roll, pitch, yaw])


def xyzrpy_to_matrix(xyzrpy: Sequence[float]) -> np.ndarray:
    """4x4 transform of ``(x, y, z, roll, pitch, yaw)``."""
    x, y, z, r, p, yw = (float(v) for v in xyzrpy)
    T = np.eye(4)
    T[:3, :3] = rpy_to_matrix(r, p, yw)
    T[:3, 3] = (x, y, z)
    return T


def matrix_to_xyzrpy(T: np.ndarray) -> np.ndarray:
    """``(x, y, z, roll, pitch, yaw)`` of a 4x4 transform."""
    return np.concatenate([np.asarray(T, dtype=float)[:3, 3], matrix_to_rpy(T[:3, :3])])


def se2_to_matrix(x: float, y: float, theta: float, *, z: float = 0.0) -> np.ndarray:
    """4x4 transform of a planar pose (rotation ``theta`` about world z)."""
    T = np.eye(4)
    c, s = math.cos(theta), math.sin(theta)
    T[:2, :2] = [[c, -s], [s, c]]
    T[:3, 3] = (x, y, z)
    return T


def invert(T: np.ndarray) -> np.ndarray:
    """Inverse of a rigid 4x4 transform."""
    T = np.asarray(T, dtype=float)
    out = np.eye(4)
    out[:3, :3] = T[:3, :3].T
    out[:3, 3] = -T[:3, :3].T @ T[:3, 3]
    return out


def rotation_angle(R_a: np.ndarray, R_b: np.ndarray) -> float:
    """Angle in radians of the rotation taking ``R_a`` to ``R_b`` (0 .. pi)."""
    c = (np.trace(np.asarray(R_a).T @ np.asarray(R_b)) - 1.0) / 2.0
    return math.acos(max(-1.0, min(1.0, c)))


def wrap_angle(a: float) -> float:
    """``a`` wrapped to [-pi, pi)."""
    return (a + math.pi) % (2 * math.pi) - math.pi


def matrices_to_quats(R: np.ndarray) -> np.ndarray:
    """Unit quaternions ``(n, 4)`` ``(qx, qy, qz, qw)``, ``qw >= 0``, of rotations ``(n, 3, 3)``
    (vectorized :func:`matrix_to_quat`, the same branch choice per matrix)."""
    R = np.asarray(R, dtype=float).reshape(-1, 3, 3)
    m00, m11, m22 = R[:, 0, 0], R[:, 1, 1], R[:, 2, 2]
    tr = m00 + m11 + m22
    q = np.empty((len(R), 4))
    cases = [
        tr > 0,
        (tr <= 0) & (m00 > m11) & (m00 > m22),
        (tr <= 0) & ~((m00 > m11) & (m00 > m22)) & (m11 > m22),
    ]
    cases.append(~(cases[0] | cases[1] | cases[2]))
    for k, mask in enumerate(cases):
        if not mask.any():
            continue
        r = R[mask]
        a00, a11, a22 = r[:, 0, 0], r[:, 1, 1], r[:, 2, 2]
        if k == 0:
            s = np.sqrt(a00 + a11 + a22 + 1.0) * 2
            q[mask] = np.column_stack([(r[:, 2, 1] - r[:, 1, 2]) / s, (r[:, 0, 2] - r[:, 2, 0]) / s,
                                       (r[:, 1, 0] - r[:, 0, 1]) / s, s / 4])
        elif k == 1:
            s = np.sqrt(1.0 + a00 - a11 - a22) * 2
            q[mask] = np.column_stack([s / 4, (r[:, 0, 1] + r[:, 1, 0]) / s,
                                       (r[:, 0, 2] + r[:, 2, 0]) / s,
                                       (r[:, 2, 1] - r[:, 1, 2]) / s])
        elif k == 2:
            s = np.sqrt(1.0 + a11 - a00 - a22) * 2
            q[mask] = np.column_stack([(r[:, 0, 1] + r[:, 1, 0]) / s, s / 4,
                                       (r[:, 1, 2] + r[:, 2, 1]) / s,
                                       (r[:, 0, 2] - r[:, 2, 0]) / s])
        else:
            s = np.sqrt(1.0 + a22 - a00 - a11) * 2
            q[mask] = np.column_stack([(r[:, 0, 2] + r[:, 2, 0]) / s, (r[:, 1, 2] + r[:, 2, 1]) / s,
                                       s / 4, (r[:, 1, 0] - r[:, 0, 1]) / s])
    q /= np.linalg.norm(q, axis=1, keepdims=True)
    q[q[:, 3] < 0] *= -1.0
    return q


def pose_matrix(values: Sequence[float], key: str) -> np.ndarray:
    """4x4 of a 6-vector (x y z roll pitch yaw) or a 7-vector (x y z qx qy qz qw);
    ParamError at ``key`` otherwise."""
    from hcsp.core.errors import ParamError

    if len(values) == 6:
        return xyzrpy_to_matrix(values)
    if len(values) == 7:
        if np.linalg.norm(values[3:]) < 1e-9:
            raise ParamError(key, "the quaternion is zero")
        return pose_to_matrix(values)
    raise ParamError(key, f"a pose has 6 (x y z roll pitch yaw) or 7 (x y z qx qy qz qw) "
                          f"numbers, got {len(values)}")
