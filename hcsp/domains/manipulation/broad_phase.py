"""A conservative numpy broad phase: which group configurations are certainly free?

:class:`BroadPhase` is built for one state and one group (what
:meth:`~hcsp.domains.manipulation.world.PybulletWorld.group_checker` checks)
and answers, for a batch of group configurations ``q`` ``(n, d)``, a boolean
``(n,)``: True means "pybullet would find no contact" for certain; False
means "ask pybullet". It never answers True for a configuration pybullet
finds in collision, because

* every moving part (robot link, held object) is covered by balls
  (:mod:`.collision_model`), obstacles are exact boxes, cylinders and planes
  or balls covering meshes, and a configuration counts as free only when every
  checked pair is more than ``margin_m`` apart;
* it checks at least the pairs pybullet checks: robot links against every
  body that is not held, robot self-pairs outside the allowed-collision set
  (parent/child pairs excepted, as pybullet does), held objects against the
  bodies, the robot links other than the holding links, and each other;
* pairs whose relative pose does not change with the group (both fixed, or
  on the same moving frame) are decided once at construction by pybullet's
  exact distance (more than :data:`EXACT_MARGIN` apart): if one of them is not
  clear, :attr:`BroadPhase.enabled` is False and every answer is False;
* robot self-pairs whose relative pose depends on at most two joints use
  pybullet's distances on a joint grid with a Lipschitz bound in between
  (:mod:`.pair_tables`), clear above :data:`TABLE_MARGIN`;
* configurations outside the group's joint limits are never free (pybullet's
  checker rejects them).

The ball pairs are tested in two levels: one bounding ball per part and
obstacle for all pairs, then the parts' balls for the pairs and configurations
the first level did not clear.
"""

from __future__ import annotations

import weakref
from dataclasses import dataclass

import numpy as np

from hcsp.core.state import State
from hcsp.domains.manipulation.batch_fk import BatchFK, urdf_joints
from hcsp.domains.manipulation.collision_model import (
    BodyLink,
    Obstacle,
    body_links,
    matrix,
    robot_spheres,
)
from hcsp.domains.manipulation.pair_tables import PairTable, PairTables, TableSet
from hcsp.domains.manipulation.quiet_pybullet import pb
from hcsp.domains.manipulation.sphere_cover import Spheres

#: static pairs must be this far apart in pybullet's exact distance (m)
EXACT_MARGIN = 5e-4
#: a tabulated self-pair's lower bound must exceed this (m)
TABLE_MARGIN = 1e-3


@dataclass
class _Part:
    """A moving or fixed part: balls in its slot's frame (slot -1: world)."""

    name: str
    slot: int
    balls: Spheres
    center: np.ndarray  # bounding ball in the slot frame
    radius: float


def _part(name: str, slot: int, T_slot_link: np.ndarray, balls: Spheres) -> _Part:
    b = balls.transformed(T_slot_link)
    c, r = b.bounding()
    return _Part(name, slot, b, c, r)


def _sphere_obstacle_distance(x: np.ndarray, r: np.ndarray, ob: Obstacle) -> np.ndarray:
    """Least signed distance ``(...,)`` of balls (centres ``x`` ``(..., k, 3)``, radii
    ``r`` ``(k,)`` or ``(..., k)``) to an obstacle's geometry (m), over the k balls."""
    best = np.full(x.shape[:-2], np.inf)
    if len(ob.spheres):
        d = np.linalg.norm(x[..., :, None, :] - ob.spheres.centers, axis=-1)
        d = d - r[..., None] - ob.spheres.radii
        best = np.minimum(best, d.min(axis=(-1, -2)))
    for c, R, h in ob.boxes:
        local = np.abs((x - c) @ R) - h
        out = np.linalg.norm(np.maximum(local, 0.0), axis=-1)
        inside = np.minimum(local.max(axis=-1), 0.0)
        best = np.minimum(best, (out + inside - r).min(axis=-1))
    for c, R, rad, hl in ob.cylinders:
        local = (x - c) @ R
        dr = np.hypot(local[..., 0], local[..., 1]) - rad
        dz = np.abs(local[..., 2]) - hl
        out = np.hypot(np.maximum(dr, 0.0), np.maximum(dz, 0.0))
        best = np.minimum(best, (out + np.minimum(np.maximum(dr, dz), 0.0) - r).min(axis=-1))
    for n, off in ob.planes:
        best = np.minimum(best, (x @ n - off - r).min(axis=-1))
    return best


class BroadPhase:
    """Certainly-free test for ``group`` configurations, the rest as in ``state``.

    Args:
        world: the :class:`~hcsp.domains.manipulation.world.PybulletWorld`
            (its client is used at construction only: the state is placed,
            geometry and poses read back).
        state: the fixed parts and the attachments.
        group: ``"base"``, ``"arm"`` or ``"gripper"``.
        margin_m: least clearance (m) of every pair for "free".
    """

    def __init__(self, world, state, group: str, *, margin_m: float = 0.003) -> None:
        from hcsp.domains.manipulation.world import GROUPS

        if group not in GROUPS:
            raise ValueError(f"unknown group {group!r} (groups: {', '.join(GROUPS)})")
        self.margin = float(margin_m)
        robot, cid, rid = world.robot, world.client_id, world.robot_id
        world.apply(state)
        values = {name: pb.getJointState(rid, j, physicsClientId=cid)[0]
                  for name, j in world.joint_index.items()}
        joints = {"base": robot.base_joints, "arm": robot.arm_joints}.get(group)
        if group == "gripper":
            moving = {n: (0, float(a), float(b))
                      for n, (a, b) in zip(robot.gripper_joints, robot.gripper_map, strict=True)}
        else:
            moving = {n: (i, 1.0, 0.0) for i, n in enumerate(joints or ())}
        self.dof = max(c for c, _, _ in moving.values()) + 1 if moving else 0
        if group == "gripper":
            lo, hi = (np.array([v]) for v in robot.gripper_range)
        else:
            lo, hi = (np.array([robot.joint_limits[j][k] for j in joints or ()])
                      for k in (0, 1))
        #: the group's joint limits: a configuration outside them is never "free"
        self.lower, self.upper = lo, hi
        rest = State({k: v for k, v in state.parts.items() if k != group})
        geo = _geometry(world)
        self.fk = BatchFK(geo.urdf_text, moving, values)
        parts: list[_Part] = []
        for link, balls in geo.robot.items():
            slot, T = self.fk.anchor(link)
            parts.append(_part(link, slot, T, balls))
        held = dict(state.attachments)
        for name, att in held.items():
            body = world.body_ids[name]
            T_link_world = np.linalg.inv(world.link_transform(att.link))
            balls = [bl.as_part.transformed(T_link_world @ _com_pose(cid, body, bl.link))
                     for bl in geo.bodies[name]]
            slot, T = self.fk.anchor(att.link)
            parts.append(_part(name, slot, T, Spheres.concat(balls)))
        obstacles = [bl.as_obstacle.transformed(_com_pose(cid, world.body_ids[name], bl.link))
                     for name, links in geo.bodies.items() if name not in held for bl in links]
        self.parts, self.obstacles = parts, obstacles
        self._ids = [(rid, world.link_index[p.name]) if p.name not in held
                     else (world.body_ids[p.name], None) for p in parts]
        self._obstacle_ids = [(world.body_ids[name], bl.link) for name, links
                              in geo.bodies.items() if name not in held for bl in links]
        self._pairs(world, robot, held, geo)
        self._moving_map, self._values = moving, values
        self.tables = [(t, self._table_columns(t)) for t in self._table_list]
        self._grid = TableSet(self.tables, self.dof) if self.tables else None
        self.enabled = (world.limit_violation(rest) is None and self._static_clear(cid))
        self._prepare()

    # -- which pairs -------------------------------------------------------------------

    def _pairs(self, world, robot, held: dict, geo: _Geometry) -> None:
        allowed = {frozenset(p) for p in world.allowed_pairs}
        parent_child = geo.parent_child
        self._table_list: list[PairTable] = []
        holding = set(robot.gripper_links)
        names = [p.name for p in self.parts]
        pp = []
        for i, a in enumerate(names):
            for j in range(i + 1, len(names)):
                b = names[j]
                if a in held or b in held:
                    other = b if a in held else a
                    if other not in held and other in holding:
                        continue
                elif frozenset((a, b)) in allowed or frozenset((a, b)) in parent_child:
                    continue
                elif not (self._static(i, j) or (self._static(i) and self._static(j))):
                    table = geo.tables.table(*sorted((a, b)))
                    if table is not None:
                        self._table_list.append(table)
                        continue
                pp.append((i, j))
        self.part_pairs = pp
        self.obstacle_pairs = [(i, k) for i in range(len(self.parts))
                               for k in range(len(self.obstacles))]

    def _static(self, i: int, j: int | None = None) -> bool:
        si = self.parts[i].slot
        return si < 0 if j is None else (si == self.parts[j].slot)

    def _table_columns(self, table: PairTable) -> list[tuple[int, float, float]]:
        """Per table joint ``(column, a, b)``: its value is ``a * q[:, column] + b``
        (column -1: the constant ``b``)."""
        return [self._moving_map.get(j, (-1, 0.0, self._values.get(j, 0.0)))
                for j in table.joints]

    def _static_clear(self, client: int) -> bool:
        """Are the pairs that do not change with the group clear? pybullet's exact
        distances (the state is placed), more than :data:`EXACT_MARGIN` apart."""
        queries = [(self._ids[i], self._ids[j]) for i, j in self.part_pairs
                   if self._static(i, j) or (self._static(i) and self._static(j))]
        queries += [(self._ids[i], self._obstacle_ids[k]) for i, k in self.obstacle_pairs
                    if self._static(i)]
        for (ba, la), (bb, lb) in queries:
            links = {k: v for k, v in (("linkIndexA", la), ("linkIndexB", lb)) if v is not None}
            if pb.getClosestPoints(ba, bb, EXACT_MARGIN, physicsClientId=client, **links):
                return False
        return True

    # -- the batch test ------------------------------------------------------------------

    def _prepare(self) -> None:
        """Index arrays of the pairs that change with the group (level 1 and 2)."""
        moving = [i for i, part in enumerate(self.parts) if part.slot >= 0]
        self._moving = moving
        slot_of = {i: self.parts[i].slot for i in moving}
        self._m_slots = np.array([slot_of[i] for i in moving], dtype=int)
        self._m_centers = np.array([self.parts[i].center for i in moving]).reshape(-1, 3)
        row = {i: k for k, i in enumerate(moving)}
        # level-1 "other" balls: moving parts first, then fixed parts and obstacles
        fixed_c, fixed_r, fixed_of = [], [], {}
        for i, part in enumerate(self.parts):
            if part.slot < 0:
                fixed_of[("p", i)] = len(moving) + len(fixed_c)
                fixed_c.append(part.center)
                fixed_r.append(part.radius)
        for k, ob in enumerate(self.obstacles):
            c, r = ob.bounding()
            fixed_of[("o", k)] = len(moving) + len(fixed_c)
            fixed_c.append(c)
            fixed_r.append(r)
        self._fixed_c = np.array(fixed_c).reshape(-1, 3)
        radii = np.array([self.parts[i].radius for i in moving] + fixed_r)
        a, b, level2 = [], [], []
        for i, j in self.part_pairs:
            if self._static(i, j) or (self._static(i) and self._static(j)):
                continue
            if self._static(i):
                i, j = j, i
            a.append(row[i])
            b.append(row[j] if j in row else fixed_of[("p", j)])
            level2.append(("p", i, j))
        for i, k in self.obstacle_pairs:
            if not self._static(i):
                a.append(row[i])
                b.append(fixed_of[("o", k)])
                level2.append(("o", i, k))
        self._a, self._b = np.array(a, dtype=int), np.array(b, dtype=int)
        self._rab = radii[self._a] + radii[self._b] if a else np.zeros(0)
        self._l_obstacle = np.array([k == "o" for k, _, _ in level2], dtype=bool)
        self._l_i = np.array([i for _, i, _ in level2], dtype=int)
        self._l_j = np.array([j for _, _, j in level2], dtype=int)
        # every part's balls, padded to one count: padding balls sit 1 km away, with
        # radius -1e6 against obstacles (_br) and 0 against other parts (_br0)
        k_max = max((len(part.balls) for part in self.parts), default=1)
        self._bc = np.full((len(self.parts), k_max, 3), 1e3)
        self._br = np.full((len(self.parts), k_max), -1e6)
        self._br0 = np.zeros((len(self.parts), k_max))
        for i, part in enumerate(self.parts):
            self._bc[i, : len(part.balls)] = part.balls.centers
            self._br[i, : len(part.balls)] = part.balls.radii
            self._br0[i, : len(part.balls)] = part.balls.radii
        # a fixed part's balls are in the world frame: slot `slots` is the identity
        self._p_slot = np.array([part.slot if part.slot >= 0 else self.fk.slots
                                 for part in self.parts], dtype=int)

    def certainly_free(self, q: np.ndarray) -> np.ndarray:
        """``(n,)`` bool for group configurations ``q`` ``(n, d)``: True = pybullet finds
        no contact for certain (see the module's guarantees)."""
        q = np.asarray(q, dtype=float).reshape(len(q), -1)
        n = len(q)
        if not self.enabled:
            return np.zeros(n, dtype=bool)
        inside = ((q >= self.lower) & (q <= self.upper)).all(axis=1)
        if not inside.all():
            out = np.zeros(n, dtype=bool)
            if inside.any():
                out[inside] = self.certainly_free(q[inside])
            return out
        free = self._grid.clear(q, TABLE_MARGIN) if self._grid is not None else np.ones(n, bool)
        if not len(self._a) or not free.any():
            return free
        R, p = self.fk.frames(q[:, : self.dof])
        Rs = R[:, self._m_slots]
        mc = (Rs @ self._m_centers[:, :, None])[..., 0] + p[:, self._m_slots]
        allc = np.concatenate([mc, np.broadcast_to(self._fixed_c, (n, *self._fixed_c.shape))],
                              axis=1)
        d1 = np.linalg.norm(allc[:, self._a] - allc[:, self._b], axis=-1) - self._rab
        near = (d1 <= self.margin) & free[:, None]
        rows, cols = np.nonzero(near)
        if not len(rows):
            return free
        Rx = np.concatenate([R, np.broadcast_to(np.eye(3), (n, 1, 3, 3))], axis=1)
        px = np.concatenate([p, np.zeros((n, 1, 3))], axis=1)
        pairs = ~self._l_obstacle[cols]
        parts = np.unique(np.concatenate([self._l_i[cols], self._l_j[cols[pairs]]]))
        slots = self._p_slot[parts]
        W = np.zeros((n, len(self.parts), *self._bc.shape[1:]))
        W[:, parts] = (self._bc[parts][None] @ Rx[:, slots].transpose(0, 1, 3, 2)
                       + px[:, slots, None, :])  # (n, parts, balls, 3) world centres
        obst = self._l_obstacle[cols]
        if not obst.all():
            c, i, j = rows[~obst], self._l_i[cols[~obst]], self._l_j[cols[~obst]]
            o = W[c, i, :1]  # a local origin (a real ball of i) against rounding
            X, Y = W[c, i] - o, W[c, j] - o
            d2 = ((X * X).sum(axis=-1)[:, :, None] + (Y * Y).sum(axis=-1)[:, None, :]
                  - 2.0 * (X @ Y.transpose(0, 2, 1)))  # squared centre distances (m^2)
            rr = self._br0[i][:, :, None] + self._br0[j][:, None, :] + self.margin
            free[c[(d2 <= rr * rr).any(axis=(1, 2))]] = False
        if obst.any():
            rows, cols = rows[obst], cols[obst]
            ks = self._l_j[cols]
            for k in np.unique(ks):
                sel = ks == k
                c, i = rows[sel], self._l_i[cols[sel]]
                d = _sphere_obstacle_distance(W[c, i], self._br[i], self.obstacles[int(k)])
                free[c[d <= self.margin]] = False
        return free


@dataclass(frozen=True)
class _Geometry:
    """What a world's broad phases share: read from its pybullet client once."""

    urdf_text: str
    robot: dict[str, Spheres]
    bodies: dict[str, list[BodyLink]]
    parent_child: frozenset
    tables: PairTables


_GEOMETRY: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()


def _geometry(world) -> _Geometry:
    geo = _GEOMETRY.get(world)
    if geo is None:
        robot, cid = world.robot, world.client_id
        with open(robot.urdf_path, encoding="utf-8") as f:
            text = f.read()
        joints = urdf_joints(text)
        geo = _Geometry(
            text,
            robot_spheres(cid, world.robot_id, robot.urdf_path, world.link_index),
            {name: body_links(cid, body, name) for name, body in world.body_ids.items()},
            frozenset(frozenset((j.parent, j.child)) for j in joints.values()),
            PairTables(robot.urdf_path, text, joints, robot.joint_limits),
        )
        weakref.finalize(world, geo.tables.close)
        _GEOMETRY[world] = geo
    return geo


def broad_phase(world, state, group: str) -> BroadPhase:
    """A :class:`BroadPhase` for ``state`` and ``group`` (the world's geometry read once)."""
    return BroadPhase(world, state, group)


def _com_pose(client: int, body: int, link: int) -> np.ndarray:
    if link < 0:
        return matrix(*pb.getBasePositionAndOrientation(body, physicsClientId=client))
    ls = pb.getLinkState(body, link, computeForwardKinematics=1, physicsClientId=client)
    return matrix(ls[0], ls[1])
