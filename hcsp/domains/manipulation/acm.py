"""The robot's allowed-collision set, computed rather than hand-listed.

As MoveIt's setup assistant does, robot link pairs are *allowed* to collide
(never reported as self-collision) when they are

* ``adjacent``: a joint connects them, directly or through links without
  collision geometry (``panda_link7`` – ``panda_link8`` – ``panda_hand`` makes
  ``panda_link7`` / ``panda_hand`` adjacent; ``base_link`` / ``panda_link0``
  through the fixed ``base_to_arm``);
* ``default``: in contact in the default configuration (base at the origin,
  the robot's ``acm_configuration`` arm, the gripper closed). For the Panda
  that is ``ready`` rather than the all-zero arm because its model folds the
  wrist into ``panda_link5`` at zero (4 cm deep), and allowing those pairs
  would hide real wrist collisions;
* ``always``: in contact in at least 95 % of ``samples`` random configurations
  of the arm and the gripper drive (the other gripper joints following it),
  uniform within the joint limits (base fixed), drawn from
  ``numpy.random.default_rng(seed)``;
* ``srdf``: disabled by the robot's SRDF (``<disable_collisions>``).

"In contact" means pybullet reports a contact point with distance < 0 between
the two links (self-collision enabled for every pair except parent/child).
The result depends only on the URDF text, ``samples``, ``seed`` and the
default configuration; it is cached as JSON in ``<cache>/acm/`` keyed by a
hash of those, so a second world builds without sampling.
"""

from __future__ import annotations

import hashlib
import json
import xml.etree.ElementTree as ET
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from hcsp.domains.manipulation.quiet_pybullet import pb
from hcsp.domains.manipulation.robot import RobotModel, cache_dir, write_if_changed

#: Bump when the computation changes, so cached files are recomputed.
ACM_VERSION = 2
#: Fraction of samples in contact for a pair to be "always" in contact.
ALWAYS_FRACTION = 0.95

Pair = tuple[str, str]


def pair(a: str, b: str) -> Pair:
    """A link pair in canonical (sorted) order."""
    return (a, b) if a <= b else (b, a)


@dataclass(frozen=True)
class AllowedCollisions:
    """The allowed robot self-collision pairs and why each is allowed.

    Attributes:
        reasons: sorted link pair -> reason, e.g. ``"adjacent"``,
            ``"default"`` or ``"always (1000/1000 samples)"`` (several joined
            with ``"; "``).
        samples: number of random configurations drawn.
        seed: seed of the sampling generator.
        from_cache: whether the set was read from the cache file.
    """

    reasons: dict[Pair, str]
    samples: int
    seed: int
    from_cache: bool = False

    @property
    def pairs(self) -> frozenset[Pair]:
        return frozenset(self.reasons)


def collision_links(urdf_text: str) -> tuple[set[str], dict[str, str]]:
    """Links with collision geometry, and each child link's parent link."""
    root = ET.fromstring(urdf_text)
    geometric = {
        link.get("name", "") for link in root.iter("link") if link.find("collision") is not None
    }
    parent = {}
    for joint in root.iter("joint"):
        p, c = joint.find("parent"), joint.find("child")
        if p is not None and c is not None:
            parent[c.get("link", "")] = p.get("link", "")
    return geometric, parent


def adjacent_pairs(urdf_text: str) -> set[Pair]:
    """Pairs of collision links joined directly or through geometry-less links.

    Each collision link is paired with its nearest ancestor that has collision
    geometry, and collision links whose nearest such ancestor is reached only
    through geometry-less links are paired with one another too (siblings
    hanging off a geometry-less link).
    """
    geometric, parent = collision_links(urdf_text)
    out: set[Pair] = set()
    hung: dict[str, list[str]] = {}  # geometry-less link -> collision links below it
    for link in geometric:
        up = parent.get(link)
        via_empty: str | None = None
        while up is not None and up not in geometric:
            via_empty = via_empty or up
            up = parent.get(up)
        if up is not None:
            out.add(pair(link, up))
        if via_empty is not None:
            hung.setdefault(via_empty, []).append(link)
    for links in hung.values():
        out.update(pair(a, b) for i, a in enumerate(links) for b in links[i + 1 :])
    return out


def _cache_key(robot: RobotModel, urdf_text: str, samples: int, seed: int,
               default: Mapping[str, float]) -> str:
    blob = json.dumps(
        {
            "version": ACM_VERSION,
            "urdf": hashlib.sha256(urdf_text.encode()).hexdigest(),
            "samples": samples,
            "seed": seed,
            "always": ALWAYS_FRACTION,
            "default": {k: float(v) for k, v in sorted(default.items())},
            "gripper": [list(m) for m in robot.gripper_map],
            "srdf": sorted(map(list, robot.disabled_collisions)),
        },
        sort_keys=True,
    )
    return hashlib.sha256(blob.encode()).hexdigest()[:24]


def default_config(robot: RobotModel) -> dict[str, float]:
    """The default configuration: base at 0, the ``acm_configuration`` arm, gripper closed."""
    out = dict.fromkeys(robot.base_joints, 0.0)
    arm = robot.configurations[robot.acm_configuration][0]
    out.update(zip(robot.arm_joints, arm, strict=True))
    out.update(robot.gripper_values(robot.gripper_closed))
    return out


def _sample_contacts(
    robot: RobotModel, samples: int, seed: int, default: Mapping[str, float]
) -> tuple[set[Pair], dict[Pair, int]]:
    """Self-contact pairs in the default configuration, and per-pair sample counts."""
    client = pb.connect(pb.DIRECT)
    try:
        body = pb.loadURDF(
            robot.urdf_path,
            useFixedBase=True,
            flags=pb.URDF_USE_SELF_COLLISION,
            physicsClientId=client,
        )
        n = pb.getNumJoints(body, physicsClientId=client)
        infos = [pb.getJointInfo(body, j, physicsClientId=client) for j in range(n)]
        joint_index = {info[1].decode(): j for j, info in enumerate(infos)}
        link_name = {j: info[12].decode() for j, info in enumerate(infos)}
        link_name[-1] = pb.getBodyInfo(body, physicsClientId=client)[0].decode()

        def contacts() -> set[Pair]:
            pb.performCollisionDetection(physicsClientId=client)
            return {
                pair(link_name[c[3]], link_name[c[4]])
                for c in pb.getContactPoints(body, body, physicsClientId=client)
                if c[8] < 0.0
            }

        names = list(default)
        pb.resetJointStatesMultiDof(
            body,
            [joint_index[j] for j in names],
            [[float(default[j])] for j in names],
            physicsClientId=client,
        )
        in_default = contacts()

        arm = list(robot.arm_joints)
        g_lo, g_hi = robot.gripper_range
        lo = np.array([robot.joint_limits[j][0] for j in arm] + [g_lo])
        hi = np.array([robot.joint_limits[j][1] for j in arm] + [g_hi])
        rng = np.random.default_rng(seed)
        configs = rng.uniform(lo, hi, size=(samples, len(arm) + 1))
        idx = [joint_index[j] for j in arm + list(robot.gripper_joints)]
        a, b = np.array(robot.gripper_map).T
        counts: dict[Pair, int] = {}
        for q in configs:
            values = q[:-1].tolist() + (a * q[-1] + b).tolist()
            pb.resetJointStatesMultiDof(
                body, idx, [[v] for v in values], physicsClientId=client
            )
            for p in contacts():
                counts[p] = counts.get(p, 0) + 1
        return in_default, counts
    finally:
        pb.disconnect(physicsClientId=client)


def compute_allowed_collisions(
    robot: RobotModel, *, samples: int = 1000, seed: int = 0, use_cache: bool = True
) -> AllowedCollisions:
    """The allowed-collision set of ``robot`` (cached; see the module docstring).

    Args:
        robot: the robot model (its URDF is loaded in a private DIRECT client).
        samples: number of random arm+finger configurations (>= 1).
        seed: seed of the ``numpy`` generator drawing them.
        use_cache: read and write the JSON cache in ``<cache>/acm/``.
    """
    if samples < 1:
        raise ValueError(f"acm_samples must be >= 1, got {samples}")
    urdf_text = Path(robot.urdf_path).read_text(encoding="utf-8")
    default = default_config(robot)
    path = cache_dir() / "acm" / f"{_cache_key(robot, urdf_text, samples, seed, default)}.json"
    if use_cache:
        try:
            data = json.loads(path.read_text(encoding="utf-8"))
            reasons = {pair(a, b): r for a, b, r in data["pairs"]}
            return AllowedCollisions(reasons, samples, seed, from_cache=True)
        except (FileNotFoundError, ValueError, KeyError, TypeError):
            pass

    reasons: dict[Pair, list[str]] = {}
    for p in adjacent_pairs(urdf_text):
        reasons.setdefault(p, []).append("adjacent")
    in_default, counts = _sample_contacts(robot, samples, seed, default)
    for p in in_default:
        reasons.setdefault(p, []).append("default")
    for p, k in counts.items():
        if k >= ALWAYS_FRACTION * samples:
            reasons.setdefault(p, []).append(f"always ({k}/{samples} samples)")
    for a, b, why in robot.disabled_collisions:
        reasons.setdefault(pair(a, b), []).append(f"srdf ({why})")
    joined = {p: "; ".join(r) for p, r in sorted(reasons.items())}
    if use_cache:
        data = {
            "urdf": robot.urdf_path,
            "samples": samples,
            "seed": seed,
            "default": default,
            "pairs": [[a, b, r] for (a, b), r in joined.items()],
        }
        write_if_changed(path, json.dumps(data, indent=1) + "\n")
    return AllowedCollisions(joined, samples, seed)


class ContactFilters:
    """Pybullet pair filters enforcing what may touch what, in one client.

    At construction: the allowed robot self-pairs are switched off, and so are
    all pairs of two non-robot bodies (things resting on tables). While an
    object is attached (:meth:`set_attached`), its pairs with the other bodies
    are switched on and its pairs with the holding links off; detaching
    reverses that. Filtering in pybullet's broadphase means the contact query
    never computes, and Python never sees, the ignored pairs.

    Args:
        client: pybullet physics client id.
        robot: the robot's body id.
        link_index: robot link name -> pybullet link index.
        allowed_pairs: robot link pairs never reported as self-collision.
        holding_links: robot links a held object may touch.
        body_links: body name -> (body id, its link indices, -1 for the base).
    """

    def __init__(
        self,
        client: int,
        robot: int,
        link_index: Mapping[str, int],
        allowed_pairs: frozenset[Pair],
        holding_links: tuple[str, ...],
        body_links: Mapping[str, tuple[int, list[int]]],
    ) -> None:
        self._cid = client
        self._robot = robot
        self._bodies = dict(body_links)
        self._holding = [link_index[n] for n in holding_links if n in link_index]
        self.attached: frozenset[str] = frozenset()
        for a, b in allowed_pairs:
            if a in link_index and b in link_index:
                pb.setCollisionFilterPair(
                    robot, robot, link_index[a], link_index[b], 0, physicsClientId=client
                )
        names = list(self._bodies)
        for i, a in enumerate(names):
            for b in names[i + 1 :]:
                self._pair(a, b, enable=False)

    def _pair(self, a: str, b: str, *, enable: bool) -> None:
        (ia, links_a), (ib, links_b) = self._bodies[a], self._bodies[b]
        for la in links_a:
            for lb in links_b:
                pb.setCollisionFilterPair(ia, ib, la, lb, int(enable), physicsClientId=self._cid)

    def set_attached(self, attached: frozenset[str]) -> None:
        """Make ``attached`` the set of held objects (names of bodies)."""
        unknown = sorted(n for n in attached if n not in self._bodies)
        if unknown:
            raise KeyError(f"attached objects {unknown} are not bodies of the world")
        changed = attached ^ self.attached
        self.attached = attached
        for obj in changed:
            held = obj in attached
            for other in self._bodies:
                if other != obj:
                    self._pair(obj, other, enable=held or other in attached)
            body, links = self._bodies[obj]
            for li in self._holding:
                for lo in links:
                    pb.setCollisionFilterPair(
                        self._robot, body, li, lo, int(not held), physicsClientId=self._cid
                    )
