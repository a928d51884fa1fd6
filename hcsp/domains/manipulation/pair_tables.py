"""Lower bounds on robot self-distances from pybullet's own distances on a joint grid.

Balls covering two links that pass within a few centimetres of each other
(a wrist's neighbours) are never clear of each other; the exact distance is.
A self-pair whose relative pose depends on at most two joints (:func:`path_joints`)
gets a :class:`PairTable`: pybullet's ``getClosestPoints`` distance (m) of the
two links at every point of a grid over those joints, computed on a private
DIRECT client. Between grid points the distance can only shrink as fast as
the links can move relative to each other: turning joint ``j`` by ``dq`` moves
no point of the far side by more than ``|dq| * rho_j`` (``rho_j``: the far
side's reach from the joint's origin, rad -> m; a prismatic joint moves it
by ``|dq|`` m), so

``d(q) >= table[nearest grid point] - sum_j |q_j - g_j| * rho_j``,

a bound that holds for any configuration, which is what the broad phase
needs. Tables depend on the URDF only: kept in memory per URDF hash.
"""

from __future__ import annotations

import hashlib
from dataclasses import dataclass

import numpy as np

from hcsp.domains.manipulation.batch_fk import UrdfJoint
from hcsp.domains.manipulation.quiet_pybullet import pb

#: grid step (rad for revolute joints, m for prismatic ones)
STEP_REVOLUTE = 0.03
STEP_PRISMATIC = 0.002
#: distances beyond this are stored as this (m; a lower bound is all we need)
FAR = 0.25
#: most grid points per table (larger pairs are left to the balls)
MAX_POINTS = 40_000


def _chain(joints: dict[str, UrdfJoint], link: str) -> list[str]:
    out = [link]
    while link in joints:
        link = joints[link].parent
        out.append(link)
    return out


def path_joints(joints: dict[str, UrdfJoint], a: str, b: str) -> tuple[list[UrdfJoint], str]:
    """The moving joints between links ``a`` and ``b`` and their common ancestor.

    ``joints``: child link -> the joint above it (:func:`~.batch_fk.urdf_joints`).
    """
    ca, cb = _chain(joints, a), _chain(joints, b)
    anc = next(x for x in ca if x in cb)
    path = [joints[x] for x in ca[: ca.index(anc)]] + [joints[x] for x in cb[: cb.index(anc)]]
    return [j for j in path if j.kind != "fixed"], anc


@dataclass(frozen=True)
class PairTable:
    """Distance grid of one self-pair: ``joints`` (names), ``lower`` and ``step`` per
    joint, ``dist`` (m, shape = the grid's), ``rho`` (m per rad or m, per joint)."""

    a: str
    b: str
    joints: tuple[str, ...]
    lower: np.ndarray
    step: np.ndarray
    dist: np.ndarray
    rho: np.ndarray

    def bound(self, values: np.ndarray) -> np.ndarray:
        """Lower bounds ``(n,)`` (m) on the pair's distance for joint values ``(n, k)``."""
        shape = np.array(self.dist.shape)
        idx = np.clip(np.rint((values - self.lower) / self.step), 0, shape - 1).astype(int)
        off = np.abs(values - (self.lower + idx * self.step))
        return self.dist[tuple(idx.T)] - off @ self.rho


class TableSet:
    """Several tables evaluated at once for group configurations (one gather).

    Args:
        tables: ``(table, columns)`` pairs; ``columns`` per table joint
            ``(column, a, b)``: its value is ``a * q[:, column] + b`` (column -1:
            the constant ``b``).
        dof: the configurations' width.
    """

    def __init__(self, tables: list[tuple[PairTable, list[tuple[int, float, float]]]],
                 dof: int) -> None:
        t = len(tables)
        self._col = np.full((t, 2), dof, dtype=int)  # column dof: a zero column
        self._a = np.zeros((t, 2))
        self._b = np.zeros((t, 2))
        self._lo = np.zeros((t, 2))
        self._step = np.ones((t, 2))
        self._shape = np.ones((t, 2), dtype=int)
        self._rho = np.zeros((t, 2))
        offsets, flat = [], []
        for k, (table, cols) in enumerate(tables):
            for m, (c, a, b) in enumerate(cols):
                self._col[k, m] = c if c >= 0 else dof
                self._a[k, m], self._b[k, m] = (a, b) if c >= 0 else (0.0, b)
                self._lo[k, m], self._step[k, m] = table.lower[m], table.step[m]
                self._shape[k, m], self._rho[k, m] = table.dist.shape[m], table.rho[m]
            offsets.append(sum(len(f) for f in flat))
            flat.append(table.dist.ravel())
        self._off = np.array(offsets, dtype=int)
        self._flat = np.concatenate(flat)
        self._dof = dof

    def clear(self, q: np.ndarray, margin: float) -> np.ndarray:
        """``(n,)`` bool: every table's lower bound exceeds ``margin`` (m) at ``q`` ``(n, dof)``."""
        qz = np.concatenate([q, np.zeros((len(q), 1))], axis=1)
        vals = qz[:, self._col] * self._a + self._b  # (n, t, 2)
        idx = np.clip(np.rint((vals - self._lo) / self._step), 0, self._shape - 1)
        off = np.abs(vals - (self._lo + idx * self._step))
        idx = idx.astype(int)
        flat = self._off + idx[..., 0] * self._shape[:, 1] + idx[..., 1]
        bound = self._flat[flat] - (off * self._rho).sum(axis=-1)
        return (bound > margin).all(axis=1)


def _reach(client: int, body: int, link: int) -> float:
    """The largest distance (m) of the link's collision geometry from its frame origin."""
    lo, hi = pb.getAABB(body, link, physicsClientId=client)
    pos = pb.getLinkState(body, link, computeForwardKinematics=1, physicsClientId=client)[4]
    corners = np.array([[x, y, z] for x in (lo[0], hi[0]) for y in (lo[1], hi[1])
                        for z in (lo[2], hi[2])])
    return float(np.max(np.linalg.norm(corners - np.array(pos), axis=1)))


_MEMORY: dict[str, dict[tuple[str, str], PairTable | None]] = {}


class PairTables:
    """Tables of one URDF's self-pairs, built on demand on a private pybullet client.

    Args:
        urdf_path: the robot (loaded with the world's flags: fixed base, self-collision).
        urdf_text: its text; ``joints``: :func:`~.batch_fk.urdf_joints` of it.
        limits: joint name -> (lower, upper) (rad or m).
    """

    def __init__(self, urdf_path: str, urdf_text: str, joints: dict[str, UrdfJoint],
                 limits: dict[str, tuple[float, float]]) -> None:
        self._path, self._joints, self._limits = urdf_path, joints, limits
        key = hashlib.sha256(urdf_text.encode()).hexdigest()
        self._tables = _MEMORY.setdefault(key, {})
        self._client: int | None = None

    def table(self, a: str, b: str) -> PairTable | None:
        """The pair's table, or None when it depends on more than two joints, an
        unbounded joint, or would exceed :data:`MAX_POINTS` grid points."""
        key = (a, b)
        if key not in self._tables:
            self._tables[key] = self._build(a, b)
        return self._tables[key]

    def close(self) -> None:
        """Disconnect the private client (tables stay)."""
        if self._client is not None:
            pb.disconnect(physicsClientId=self._client)
            self._client = None

    def _build(self, a: str, b: str) -> PairTable | None:
        path, _ = path_joints(self._joints, a, b)
        if not path or len(path) > 2:
            return None
        lo = np.array([self._limits[j.name][0] for j in path])
        hi = np.array([self._limits[j.name][1] for j in path])
        if not (np.isfinite(lo).all() and np.isfinite(hi).all()):
            return None
        step = np.array([STEP_PRISMATIC if j.kind == "prismatic" else STEP_REVOLUTE
                         for j in path])
        counts = np.floor((hi - lo) / step + 1e-9).astype(int) + 2
        if int(np.prod(counts)) > MAX_POINTS:
            return None
        step = (hi - lo) / (counts - 1)
        cid, body, index = self._world()
        ja, jb = index[a], index[b]
        jidx = [self._joint_index[j.name] for j in path]
        grids = [lo[k] + step[k] * np.arange(counts[k]) for k in range(len(path))]
        dist = np.empty(tuple(counts))
        for flat in np.ndindex(*counts):
            for k, j in enumerate(jidx):
                pb.resetJointState(body, j, grids[k][flat[k]], physicsClientId=cid)
            cp = pb.getClosestPoints(body, body, FAR, ja, jb, physicsClientId=cid)
            dist[flat] = min((c[8] for c in cp), default=FAR)
        rho = np.array([self._rho(j, a, b) for j in path])
        return PairTable(a, b, tuple(j.name for j in path), lo, step, dist, rho)

    def _rho(self, joint: UrdfJoint, a: str, b: str) -> float:
        """How fast (m per rad, or 1 for prismatic) ``joint`` moves its far side's points.

        A point ``p`` of the far link ``F`` is no farther from the joint's axis
        than from its origin ``o`` (the child link's frame), and ``|p - o| <=
        reach(F) + |o_F - o|``, the second term bounded by the joint origins (and
        prismatic travel) between ``F`` and the joint's child.
        """
        if joint.kind == "prismatic":
            return 1.0
        cid, body, index = self._world()
        far = b if joint.child in _chain(self._joints, b) else a
        chain = _chain(self._joints, far)
        length = 0.0
        for link in chain[: chain.index(joint.child)]:
            below = self._joints[link]
            length += float(np.linalg.norm(below.origin[:3, 3]))
            if below.kind == "prismatic":
                length += float(max(abs(v) for v in self._limits[below.name]))
        return _reach(cid, body, index[far]) + length + 1e-6

    def _world(self) -> tuple[int, int, dict[str, int]]:
        if self._client is None:
            cid = pb.connect(pb.DIRECT)
            body = pb.loadURDF(self._path, useFixedBase=True, flags=pb.URDF_USE_SELF_COLLISION,
                               physicsClientId=cid)
            infos = [pb.getJointInfo(body, j, physicsClientId=cid)
                     for j in range(pb.getNumJoints(body, physicsClientId=cid))]
            self._link_index = {i[12].decode(): k for k, i in enumerate(infos)}
            self._link_index[pb.getBodyInfo(body, physicsClientId=cid)[0].decode()] = -1
            self._joint_index = {i[1].decode(): k for k, i in enumerate(infos)}
            self._client, self._body = cid, body
        return self._client, self._body, self._link_index

