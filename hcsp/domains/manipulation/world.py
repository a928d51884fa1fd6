"""Collision checking for the mobile Panda and the scene's bodies in pybullet DIRECT.

:class:`PybulletWorld` owns one pybullet client. It places the robot and the
bodies from a :class:`~hcsp.core.state.State` and answers "is this state in
collision, and why?" with one ``performCollisionDetection`` +
``getContactPoints`` pass. What is *not* a collision is encoded once in
pybullet's pair filters, so the hot path filters almost nothing in Python:

* robot self-pairs in the computed allowed-collision set (:mod:`.acm`);
* pairs of two non-robot bodies neither of which is attached (objects rest on
  tables; static bodies never collide with each other in Bullet anyway);
* an attached object against the holding links (hand, fingers, ``panda_link7``,
  ``panda_link8``, the tool frame);
* contacts shallower than ``penetration_tolerance_m`` (``object_tolerance_m`` when one
  side is a movable object: convex decompositions of meshes bulge).

An attached object does collide with the rest of the robot and the world.

The robot is loaded with ``useFixedBase=True`` and ``URDF_USE_SELF_COLLISION``
alone, which checks every link pair except direct parent/child; the
``..._EXCLUDE_ALL_PARENTS`` variant would also skip e.g. ``panda_hand`` against
``base_link`` (an ancestor), so it is not used. Bullet's default contact
breaking threshold is kept: it makes the reported contacts match
``getClosestPoints`` exactly and independent of the order of queries (a zero
threshold misses penetrations after teleporting).

State parts read (all optional): ``"base"`` = ``(x, y, theta)`` (m, m, rad);
``"arm"`` = 7 joint angles (rad); ``"gripper"`` = ``(w,)``, the opening of
*each* finger (m, both finger joints set to ``w``); ``<body name>`` = the
7-vector world pose of a movable body. An attached object is placed at
``T_world_link @ T_link_obj``; its own pose part is ignored while attached.
"""

from __future__ import annotations

import time
import weakref
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from hcsp.core.state import Attachment, State
from hcsp.domains.manipulation.acm import ContactFilters, compute_allowed_collisions
from hcsp.domains.manipulation.affordances import Affordances
from hcsp.domains.manipulation.assets import urdf_mesh_files
from hcsp.domains.manipulation.bodies import ShapeSpec
from hcsp.domains.manipulation.edges import check_path
from hcsp.domains.manipulation.quiet_pybullet import pb
from hcsp.domains.manipulation.robot import RobotModel
from hcsp.domains.manipulation.transforms import matrix_to_pose, pose_to_matrix

GROUPS = ("base", "arm", "gripper")


@dataclass(frozen=True)
class BodySpec:
    """A body of the scene.

    Attributes:
        name: unique name (the state part holding its pose when movable).
        urdf: absolute path of its URDF.
        pose: 7-vector ``(x, y, z, qx, qy, qz, qw)`` of the body's base frame
            in the world (m), where it is first placed.
        scale: pybullet ``globalScaling`` of the model.
        movable: movable objects can be grasped and are state parts; they are
            loaded as free bodies (pybullet never lets two fixed bodies
            collide, and a held object must collide with tables) and teleported.
        shape: a primitive or mesh body's description
            (:class:`~hcsp.domains.manipulation.bodies.ShapeSpec`; ``urdf`` is
            then the URDF generated for it); None for a URDF body.
        affordances: grasp templates, placement region and stable placements
            (:class:`~hcsp.domains.manipulation.affordances.Affordances`), or None.
    """

    name: str
    urdf: str
    pose: tuple[float, ...]
    scale: float = 1.0
    movable: bool = False
    shape: ShapeSpec | None = None
    affordances: Affordances | None = None


def _disconnect(client: int) -> None:
    try:
        pb.disconnect(physicsClientId=client)
    except pb.error:  # already gone
        pass


class PybulletWorld:
    """The robot and the scene's bodies in a private pybullet DIRECT client.

    Args:
        robot: the composed robot model.
        bodies: the scene's bodies (names unique, not ``base``/``arm``/``gripper``).
        acm_samples: random configurations for the allowed-collision set.
        acm_seed: seed of their generator.
        penetration_tolerance_m: contacts shallower than this (m) are ignored.
        object_tolerance_m: the same for contacts with a movable object (None: the same).

    Attributes:
        allowed_pairs: robot link pairs (sorted names) never reported as self-collision.
        acm_reasons: pair -> why it is allowed ("adjacent", "default", "always (..)").
        checks: number of collision queries so far (:meth:`reset_counters`).
        check_seconds: wall time spent in them (s).
        last_contact: pybullet's deepest contact point (``getContactPoints`` tuple)
            of the last query that found a collision, None after any other query.
    """

    def __init__(
        self,
        robot: RobotModel,
        bodies: Sequence[BodySpec],
        *,
        acm_samples: int = 1000,
        acm_seed: int = 0,
        penetration_tolerance_m: float = 1e-3,
        object_tolerance_m: float | None = None,
    ) -> None:
        names = [b.name for b in bodies]
        for name in names:
            if names.count(name) > 1:
                raise ValueError(f"body name {name!r} is used twice")
            if name in GROUPS:
                raise ValueError(f"body name {name!r} clashes with a robot group name")
        for spec in bodies:
            if len(spec.pose) != 7:
                raise ValueError(f"body {spec.name!r}: pose needs 7 numbers, got {len(spec.pose)}")
        urdf_mesh_files(robot.urdf_path)
        for spec in bodies:
            urdf_mesh_files(spec.urdf)
        self.robot = robot
        self.tolerance = float(penetration_tolerance_m)
        self.object_tolerance = (self.tolerance if object_tolerance_m is None
                                 else float(object_tolerance_m))
        self.checks = 0
        self.check_seconds = 0.0
        self.last_contact: tuple | None = None
        acm = compute_allowed_collisions(robot, samples=acm_samples, seed=acm_seed)
        self.acm_reasons: dict[tuple[str, str], str] = dict(acm.reasons)
        self.allowed_pairs: frozenset[tuple[str, str]] = acm.pairs
        self.acm_from_cache = acm.from_cache

        cid = pb.connect(pb.DIRECT)
        self._cid = cid
        self._finalizer = weakref.finalize(self, _disconnect, cid)
        try:
            self._load(robot, bodies)
        except BaseException:
            self.close()
            raise

    # -- construction ------------------------------------------------------------

    def _load_urdf(self, path: str, **kwargs: object) -> int:
        try:
            return pb.loadURDF(path, physicsClientId=self._cid, **kwargs)
        except pb.error as exc:
            raise ValueError(f"pybullet cannot load {path}: {exc}") from None

    def _load(self, robot: RobotModel, bodies: Sequence[BodySpec]) -> None:
        cid = self._cid
        self._robot = self._load_urdf(
            robot.urdf_path, useFixedBase=True, flags=pb.URDF_USE_SELF_COLLISION
        )
        n = pb.getNumJoints(self._robot, physicsClientId=cid)
        infos = [pb.getJointInfo(self._robot, j, physicsClientId=cid) for j in range(n)]
        self.joint_index: dict[str, int] = {info[1].decode(): j for j, info in enumerate(infos)}
        self.link_index: dict[str, int] = {info[12].decode(): j for j, info in enumerate(infos)}
        root = pb.getBodyInfo(self._robot, physicsClientId=cid)[0].decode()
        self.link_index[root] = -1
        self._link_name = {i: name for name, i in self.link_index.items()}
        limits = robot.joint_limits
        groups = {"base": list(robot.base_joints), "arm": list(robot.arm_joints)}
        if not robot.base_joints:  # a fixed base: no base group
            del groups["base"]
        self._groups: tuple[str, ...] = (*groups, "gripper")
        self._group_idx: dict[str, list[int]] = {}
        self._group_lo: dict[str, np.ndarray] = {}
        self._group_hi: dict[str, np.ndarray] = {}
        for group, joints in groups.items():
            missing = [j for j in joints if j not in self.joint_index]
            if missing:
                raise ValueError(f"{robot.urdf_path}: no joints {missing}")
            self._group_lo[group] = np.array([limits[j][0] for j in joints])
            self._group_hi[group] = np.array([limits[j][1] for j in joints])
            self._group_idx[group] = [self.joint_index[j] for j in joints]
        # the gripper part is the drive's value; every gripper joint follows it
        g_lo, g_hi = robot.gripper_range
        self._group_lo["gripper"], self._group_hi["gripper"] = np.array([g_lo]), np.array([g_hi])
        missing = [j for j in robot.gripper_joints if j not in self.joint_index]
        if missing:
            raise ValueError(f"{robot.urdf_path}: no joints {missing}")
        self._group_idx["gripper"] = [self.joint_index[j] for j in robot.gripper_joints]
        self._gripper_a, self._gripper_b = (np.array(v) for v in zip(*robot.gripper_map,
                                                                     strict=True))
        self._last: dict[str, bytes | None] = dict.fromkeys(self._groups)

        self.bodies: dict[str, BodySpec] = {}
        #: body name -> (position, orientation) of its COM frame in its URDF frame
        self._com: dict[str, tuple[tuple[float, ...], tuple[float, ...]]] = {}
        self.body_ids: dict[str, int] = {}
        self._body_links: dict[str, list[int]] = {}
        for spec in bodies:
            body = self._load_urdf(
                spec.urdf,
                basePosition=spec.pose[:3],
                baseOrientation=spec.pose[3:],
                useFixedBase=not spec.movable,
                globalScaling=float(spec.scale),
            )
            if spec.movable and pb.getDynamicsInfo(body, -1, physicsClientId=cid)[0] <= 0:
                raise ValueError(f"movable body {spec.name!r} has zero mass in {spec.urdf}")
            self.bodies[spec.name] = spec
            self.body_ids[spec.name] = body
            # pybullet's base pose is the base link's inertial (COM) frame, not
            # the URDF link frame: keep the offset to convert every pose we set
            dyn = pb.getDynamicsInfo(body, -1, physicsClientId=cid)
            self._com[spec.name] = (tuple(dyn[3]), tuple(dyn[4]))
            links = list(range(-1, pb.getNumJoints(body, physicsClientId=cid)))
            self._body_links[spec.name] = links
        self._body_name = {i: name for name, i in self.body_ids.items()}
        self._movable_ids = frozenset(self.body_ids[b.name] for b in bodies if b.movable)
        self.movable: tuple[str, ...] = tuple(s.name for s in bodies if s.movable)
        self._last_pose: dict[str, bytes | None] = dict.fromkeys(self.movable)
        self._filters = ContactFilters(
            cid,
            self._robot,
            self.link_index,
            self.allowed_pairs,
            robot.gripper_links,
            {n: (self.body_ids[n], self._body_links[n]) for n in self.bodies},
        )
        self._attached: frozenset[str] = frozenset()
        self._current: object | None = None  # token of the group checker last in charge
        self._att_cache: dict[int, tuple[Attachment, tuple, tuple]] = {}

    # -- lifetime ----------------------------------------------------------------

    def close(self) -> None:
        """Disconnect the pybullet client (idempotent)."""
        self._finalizer()

    def __enter__(self) -> PybulletWorld:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    @property
    def client_id(self) -> int:
        """The pybullet physics client id."""
        return self._cid

    @property
    def robot_id(self) -> int:
        """The robot's pybullet body id."""
        return self._robot

    @property
    def attached(self) -> frozenset[str]:
        """Names of the objects held in the world as last placed."""
        return self._attached

    def reset_counters(self) -> None:
        """Zero :attr:`checks` and :attr:`check_seconds`."""
        self.checks = 0
        self.check_seconds = 0.0

    # -- placing things ------------------------------------------------------------

    def set_joints(self, values: Mapping[str, float]) -> None:
        """Set robot joints by name (rad or m), as they are, without limit checks."""
        unknown = [n for n in values if n not in self.joint_index]
        if unknown:
            raise KeyError(f"unknown joints {unknown} (robot has {sorted(self.joint_index)})")
        pb.resetJointStatesMultiDof(
            self._robot,
            [self.joint_index[n] for n in values],
            [[float(v)] for v in values.values()],
            physicsClientId=self._cid,
        )
        self._last = dict.fromkeys(self._groups)
        self._current = None

    def _set_group(self, group: str, q: np.ndarray) -> None:
        key = q.tobytes()
        if self._last[group] == key:
            return
        values = q.tolist()
        if len(values) != self._group_lo[group].size:
            raise ValueError(
                f"part {group!r} needs {self._group_lo[group].size} numbers, got {len(values)}"
            )
        if group == "gripper":  # every gripper joint follows the drive
            values = (self._gripper_a * values[0] + self._gripper_b).tolist()
        pb.resetJointStatesMultiDof(
            self._robot, self._group_idx[group], [[v] for v in values], physicsClientId=self._cid
        )
        self._last[group] = key

    def apply(self, state: State) -> None:
        """Place the robot and the bodies as ``state`` says (missing parts stay as they are)."""
        self._current = None
        parts = state.parts
        for group in self._groups:
            q = parts.get(group)
            if q is not None:
                self._set_group(group, q)
        atts = state.attachments
        for name in self.movable:
            pose = parts.get(name)
            if pose is None or name in atts:
                continue
            key = pose.tobytes()
            if self._last_pose[name] != key:
                if pose.shape != (7,):
                    raise ValueError(f"pose of {name!r} needs 7 numbers, got shape {pose.shape}")
                self._set_body_pose(name, pose[:3].tolist(), pose[3:].tolist())
                self._last_pose[name] = key
        if atts or self._attached:
            self._place_attached(atts)

    def _place_attached(self, atts: Mapping[str, Attachment]) -> None:
        if frozenset(atts) != self._attached:
            unknown = sorted(n for n in atts if n not in self._last_pose)
            if unknown:
                raise KeyError(
                    f"attached objects {unknown} are not movable bodies (movable: "
                    f"{', '.join(self.movable) or 'none'})"
                )
            self._filters.set_attached(frozenset(atts))
            self._attached = self._filters.attached
        cid = self._cid
        for name, att in atts.items():
            entry = self._att_cache.get(id(att))
            if entry is None or entry[0] is not att:
                if att.link not in self.link_index:
                    raise ValueError(f"attachment of {name!r}: unknown robot link {att.link!r}")
                pose = matrix_to_pose(att.T_link_obj)
                if len(self._att_cache) > 256:
                    self._att_cache.clear()
                entry = (att, tuple(pose[:3].tolist()), tuple(pose[3:].tolist()))
                self._att_cache[id(att)] = entry
            li = self.link_index[att.link]
            if li < 0:
                pos, orn = pb.getBasePositionAndOrientation(self._robot, physicsClientId=cid)
            else:
                ls = pb.getLinkState(
                    self._robot, li, computeForwardKinematics=1, physicsClientId=cid
                )
                pos, orn = ls[4], ls[5]
            wpos, worn = pb.multiplyTransforms(pos, orn, entry[1], entry[2])
            self._set_body_pose(name, wpos, worn)
            self._last_pose[name] = None

    def _set_body_pose(self, name: str, pos: Sequence[float], orn: Sequence[float]) -> None:
        """Place a body's URDF frame at ``pos``, ``orn`` (world; pybullet wants the COM)."""
        com_pos, com_orn = self._com[name]
        cpos, corn = pb.multiplyTransforms(pos, orn, com_pos, com_orn)
        pb.resetBasePositionAndOrientation(
            self.body_ids[name], cpos, corn, physicsClientId=self._cid
        )

    # -- queries -------------------------------------------------------------------

    def link_transform(self, link: str) -> np.ndarray:
        """4x4 world transform of a robot link frame (the URDF link frame, not the COM)."""
        if link not in self.link_index:
            raise ValueError(f"unknown robot link {link!r}")
        li = self.link_index[link]
        if li < 0:
            pos, orn = pb.getBasePositionAndOrientation(self._robot, physicsClientId=self._cid)
        else:
            ls = pb.getLinkState(
                self._robot, li, computeForwardKinematics=1, physicsClientId=self._cid
            )
            pos, orn = ls[4], ls[5]
        return pose_to_matrix([*pos, *orn])

    def body_pose(self, name: str) -> np.ndarray:
        """Current 7-vector world pose of a body's base frame."""
        if name not in self.body_ids:
            raise KeyError(f"unknown body {name!r} (bodies: {list(self.bodies)})")
        cpos, corn = pb.getBasePositionAndOrientation(
            self.body_ids[name], physicsClientId=self._cid
        )
        com_pos, com_orn = self._com[name]
        ipos, iorn = pb.invertTransform(com_pos, com_orn)
        pos, orn = pb.multiplyTransforms(cpos, corn, ipos, iorn)
        return np.array([*pos, *orn])

    def body_aabb(self, name: str) -> tuple[np.ndarray, np.ndarray]:
        """World axis-aligned bounds ``(lo, hi)`` (m, shape (3,)) of a body where it is now."""
        if name not in self.body_ids:
            raise KeyError(f"unknown body {name!r} (bodies: {list(self.bodies)})")
        boxes = [
            pb.getAABB(self.body_ids[name], li, physicsClientId=self._cid)
            for li in self._body_links[name]
        ]
        lo = np.min([b[0] for b in boxes], axis=0)
        hi = np.max([b[1] for b in boxes], axis=0)
        return lo, hi

    def limit_violation(self, state: State) -> str | None:
        """A reason if a robot part of ``state`` is outside the URDF limits, else None."""
        parts = state.parts
        for group in self._groups:
            q = parts.get(group)
            if q is not None:
                reason = self._group_limits(group, q)
                if reason:
                    return reason
        return None

    def _group_limits(self, group: str, q: np.ndarray) -> str | None:
        lo, hi = self._group_lo[group], self._group_hi[group]
        if q.shape != lo.shape:
            raise ValueError(f"part {group!r} needs {lo.size} numbers, got shape {q.shape}")
        ok = (q >= lo) & (q <= hi)
        if ok.all():
            return None
        i = int(np.argmin(ok))
        names = {
            "base": self.robot.base_joints,
            "arm": self.robot.arm_joints,
            "gripper": ("gripper opening",),
        }[group]
        return f"joint limit: {names[i]} = {q[i]:.4g} outside [{lo[i]:.4g}, {hi[i]:.4g}]"

    def _contact_reason(self) -> str | None:
        cid = self._cid
        pb.performCollisionDetection(physicsClientId=cid)
        worst = None
        depth = -self.tolerance
        lenient = self.object_tolerance != self.tolerance
        for c in pb.getContactPoints(physicsClientId=cid):
            if c[8] < depth:
                if lenient and c[8] >= -self.object_tolerance and (
                        c[1] in self._movable_ids or c[2] in self._movable_ids):
                    continue
                worst, depth = c, c[8]
        self.last_contact = worst
        return None if worst is None else self._describe(worst)

    def _name(self, body: int, link: int) -> tuple[str, bool]:
        """(name, is robot) of a contact side."""
        if body == self._robot:
            return self._link_name[link], True
        return self._body_name[body], False

    def _describe(self, c: tuple) -> str:
        (a, ra), (b, rb) = self._name(c[1], c[3]), self._name(c[2], c[4])
        depth = f"(penetration {-c[8] * 1000:.1f} mm)"
        if ra and rb:
            return f"self-collision {a} / {b} {depth}"
        if ra or (not rb and b in self._attached and a not in self._attached):
            (a, ra), (b, rb) = (b, rb), (a, ra)
        if a in self._attached:
            return f"attached {a} collides with {b} {depth}"
        return f"{b} collides with {a} {depth}" if rb else f"{a} collides with {b} {depth}"

    def collision(self, state: State) -> str | None:
        """None if ``state`` is valid, else a one-line reason (limits, then contacts)."""
        t0 = time.perf_counter()
        self.last_contact = None
        try:
            reason = self.limit_violation(state)
            if reason is None:
                self.apply(state)
                reason = self._contact_reason()
            return reason
        finally:
            self.checks += 1
            self.check_seconds += time.perf_counter() - t0

    def group_checker(self, state: State, group: str) -> Callable[[np.ndarray], str | None]:
        """A fast validity function for ``group``'s configurations, the rest as in ``state``.

        ``check(q)`` sets the group (``q`` as the state part would be: 3, 7 or
        1 numbers), re-places attached objects and returns None or a reason, like
        :meth:`collision` of ``state`` with that part replaced. It is what a
        motion planner calls thousands of times.
        """
        if group not in self._groups:
            raise ValueError(f"unknown group {group!r} (groups: {', '.join(self._groups)})")
        rest = State({k: v for k, v in state.parts.items() if k != group})
        fixed_reason = self.limit_violation(rest)
        atts = state.attachments
        token = object()

        def check(q: np.ndarray) -> str | None:
            t0 = time.perf_counter()
            self.last_contact = None
            try:
                if fixed_reason is not None:
                    return fixed_reason
                q = np.atleast_1d(np.asarray(q, dtype=np.float64))
                bad = self._group_limits(group, q)
                if bad is not None:
                    return bad
                if self._current is not token:
                    self.apply(state)
                    self._current = token
                self._set_group(group, q)
                if atts:
                    self._place_attached(atts)
                return self._contact_reason()
            finally:
                self.checks += 1
                self.check_seconds += time.perf_counter() - t0

        return check

    def path_collision(
        self, state: State, group: str, waypoints: np.ndarray, *, resolution: float = 0.02
    ) -> str | None:
        """Check the straight-line path of one group through ``waypoints``.

        Args:
            state: everything else (and the attachments) during the motion.
            group: ``"base"``, ``"arm"`` or ``"gripper"``.
            waypoints: shape (k, d) group configurations (d = 3, 7 or 1; a 1-D
                array is k gripper openings); taken literally, so a base
                ``theta`` moves the numeric way from one waypoint to the next.
            resolution: largest step of any single joint between checked
                configurations (rad for revolute joints and ``theta``, m for
                ``x``, ``y`` and the gripper). Each segment is cut into
                ``ceil(max |Δq| / resolution)`` equal steps and every step's
                end is checked, plus the first waypoint.

        Returns:
            None when every checked configuration is free, else a reason naming
            the waypoint or segment, the fraction along it, and what collided.
        """
        return check_path(self.group_checker(state, group), waypoints, resolution=resolution)
