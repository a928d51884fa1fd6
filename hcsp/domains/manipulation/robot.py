"""The robot model the planner uses, built from a description of any robot.

A :class:`~hcsp.domains.manipulation.robot_description.RobotDescription`
(a URDF plus an SRDF or the same facts in YAML) is composed into one URDF
(:mod:`.robot_compose`: the base, attached parts, the tool frame ``hcsp_tool``)
written to ``$HCSP_CACHE/robots/<name>.urdf`` (``~/.cache/hcsp`` when
``HCSP_CACHE`` is unset), rewritten only when its content changes,
atomically; the arm alone goes to ``<name>_arm.urdf`` for the IK solver.
:class:`RobotModel` holds the names, limits, frames and named configurations
the rest of the domain uses. The default robot is ``assets/robots/panda.yaml``:
pybullet_data's Franka Panda on a planar box base.
"""

from __future__ import annotations

import os
import tempfile
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path
from typing import TypeVar

import numpy as np

from hcsp.domains.manipulation.transforms import xyzrpy_to_matrix

#: a drive value: one float, or an array of them
G = TypeVar("G", float, np.ndarray)


def cache_dir() -> Path:
    """The cache directory: ``$HCSP_CACHE`` if set, else ``~/.cache/hcsp``."""
    env = os.environ.get("HCSP_CACHE")
    return Path(env).expanduser() if env else Path.home() / ".cache" / "hcsp"


def write_if_changed(path: Path, text: str) -> None:
    """Write ``text`` to ``path`` unless it already holds exactly that text.

    The write goes through a temporary file in the same directory and
    :func:`os.replace`, so concurrent writers (parallel test processes) never
    leave a half-written file: readers see the old or the new content.
    """
    path.parent.mkdir(parents=True, exist_ok=True)
    try:
        if path.read_text(encoding="utf-8") == text:
            return
    except (FileNotFoundError, UnicodeDecodeError):
        pass
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "w", encoding="utf-8") as f:
            f.write(text)
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def _frozen(a) -> np.ndarray:
    a = np.array(a, dtype=float)
    a.setflags(write=False)
    return a


def _origin(joint: ET.Element) -> np.ndarray:
    origin = joint.find("origin")
    if origin is None:
        return np.eye(4)
    xyz = [float(v) for v in origin.get("xyz", "0 0 0").split()]
    rpy = [float(v) for v in origin.get("rpy", "0 0 0").split()]
    return xyzrpy_to_matrix([*xyz, *rpy])


@dataclass(frozen=True, eq=False)
class RobotModel:
    """Names, limits, frames and named configurations of the robot.

    Attributes:
        name: the model's name.
        urdf_path: absolute path of the composed URDF.
        base_joints: ``(x, y, theta)`` joints of a planar base (m, m, rad): the
            base link's pose in the world about world z; empty for a fixed base.
        arm_joints: the arm chain's joints (rad, or m for prismatic ones).
        gripper_joints: every gripper joint, the drive first.
        gripper_map: per gripper joint ``(a, b)``: its value is ``a * g + b`` for
            the drive value ``g`` (the state's ``gripper`` part).
        gripper_open, gripper_closed: the drive's open and closed values.
        hand_link: the arm chain's tip; the tool frame is fixed to it.
        tool_link: the grasp/tool frame ``hcsp_tool``: z out of the hand, the
            fingers closing along its y axis.
        arm_base_link: the arm chain's root link.
        T_base_arm: 4x4 pose of ``arm_base_link`` in the base link (planar) or
            in the world (fixed).
        joint_limits: joint name -> (lower, upper) from the URDF; continuous ±inf.
        configurations: name -> arm configurations (rad); ``tuck`` is one.
        acm_configuration: the configuration whose contacts are allowed.
        disabled_collisions: link pairs an SRDF disables, with reasons.
        gripper_links: links a held object may touch (the hand, what hangs
            below it, and the links fixed between it and the arm's last joint).
        arm_urdf: absolute path of the arm alone (root ``arm_base_link``).
        T_hand_tool: 4x4 pose of ``tool_link`` in ``hand_link``.
        base_half_extent: half the larger side of the planar base box (m); 0 without one.
    """

    name: str
    urdf_path: str
    base_joints: tuple[str, ...]
    arm_joints: tuple[str, ...]
    gripper_joints: tuple[str, ...]
    gripper_map: tuple[tuple[float, float], ...]
    gripper_open: float
    gripper_closed: float
    hand_link: str
    tool_link: str
    arm_base_link: str
    T_base_arm: np.ndarray
    joint_limits: dict[str, tuple[float, float]]
    configurations: dict[str, tuple[tuple[float, ...], ...]]
    acm_configuration: str
    disabled_collisions: tuple[tuple[str, str, str], ...]
    gripper_links: tuple[str, ...]
    arm_urdf: str
    T_hand_tool: np.ndarray
    base_half_extent: float

    @property
    def movable_joints(self) -> tuple[str, ...]:
        """Base, arm and gripper joints, in that order."""
        return self.base_joints + self.arm_joints + self.gripper_joints

    @property
    def fixed_base(self) -> bool:
        return not self.base_joints

    @property
    def tuck_arm(self) -> tuple[float, ...]:
        """The ``tuck`` configuration (rad): the start arm unless the scene gives one."""
        return self.configurations["tuck"][0]

    @property
    def ready_arm(self) -> tuple[float, ...]:
        """The ``ready`` configuration, else ``tuck``."""
        return self.configurations.get("ready", self.configurations["tuck"])[0]

    @property
    def gripper_range(self) -> tuple[float, float]:
        """(lowest, highest) drive value."""
        return (min(self.gripper_open, self.gripper_closed),
                max(self.gripper_open, self.gripper_closed))

    def gripper_problem(self, g: float) -> str | None:
        """Why the drive value ``g`` is outside the gripper's range, or None."""
        lo, hi = self.gripper_range
        if lo - 1e-12 <= g <= hi + 1e-12:
            return None
        return (f"{g:g} is outside the gripper's range [{lo:g}, {hi:g}] "
                f"({self.gripper_joints[0]} of {self.name!r}; open {self.gripper_open:g}, "
                f"closed {self.gripper_closed:g})")

    def gripper_values(self, g: G) -> dict[str, G]:
        """Every gripper joint's value for the drive value ``g`` (a float, or an array of
        drive values: arrays of the same shape)."""
        return {n: a * g + b for n, (a, b) in zip(self.gripper_joints, self.gripper_map,
                                                   strict=True)}


def _gripper_links(facts, hand: str, arm_joints: tuple[str, ...]) -> tuple[str, ...]:
    """``hand``, the links fixed between it and the arm's last joint, and all below it."""
    out = [hand]
    link = hand
    while link in facts.by_child and facts.by_child[link].get("name") not in arm_joints:
        link = facts.by_child[link].find("parent").get("link", "")
        out.append(link)
    children = facts.children()
    todo = list(children.get(hand, []))
    while todo:
        link = todo.pop(0)
        out.append(link)
        todo.extend(children.get(link, []))
    return tuple(out)


def build_robot(desc, *, file_name: str | None = None) -> RobotModel:
    """Compose (or reuse) the cached URDFs of a description and describe the model.

    The files are ``robots/<file_name>.urdf`` and ``robots/<file_name>_arm.urdf`` in
    the cache (``file_name`` defaults to the description's name).

    Raises:
        ValueError, FileNotFoundError: the description cannot be composed (a mesh
            is missing, part names clash): one line.
    """
    from hcsp.domains.manipulation.robot_compose import BASE_JOINTS, TOOL_LINK, compose_urdf
    from hcsp.domains.manipulation.urdf_facts import UrdfFacts

    text = compose_urdf(desc)
    stem = file_name or desc.name
    path = (cache_dir() / "robots" / f"{stem}.urdf").resolve()
    write_if_changed(path, text)
    arm = (cache_dir() / "robots" / f"{stem}_arm.urdf").resolve()
    write_if_changed(arm, compose_urdf(desc, arm_only=True))
    facts = UrdfFacts.of([ET.fromstring(text)])
    T_root_arm = np.eye(4)
    link = desc.arm_base_link
    while link in facts.by_child and facts.by_child[link].get("name") != "base_to_arm":
        joint = facts.by_child[link]
        if joint.get("type") != "fixed":
            raise ValueError(f"{desc.urdf}: joint {joint.get('name')!r} moves the arm's base "
                             f"link {desc.arm_base_link!r}: it is neither base nor arm")
        T_root_arm = _origin(joint) @ T_root_arm
        link = joint.find("parent").get("link", "")  # type: ignore[union-attr]
    T_mount = desc.T_base_root if desc.base_type == "planar" else desc.T_world_root
    box = desc.base_box
    return RobotModel(
        name=desc.name,
        urdf_path=str(path),
        base_joints=BASE_JOINTS if desc.base_type == "planar" else (),
        arm_joints=desc.arm_joints,
        gripper_joints=tuple(g.name for g in desc.gripper),
        gripper_map=tuple((g.a, g.b) for g in desc.gripper),
        gripper_open=desc.gripper_open,
        gripper_closed=desc.gripper_closed,
        hand_link=desc.tool_parent,
        tool_link=TOOL_LINK,
        arm_base_link=desc.arm_base_link,
        T_base_arm=_frozen(T_mount @ T_root_arm),
        joint_limits=facts.joint_limits(),
        configurations=dict(desc.configurations),
        acm_configuration=desc.acm_configuration,
        disabled_collisions=desc.disabled_collisions,
        gripper_links=_gripper_links(facts, desc.tool_parent, desc.arm_joints),
        arm_urdf=str(arm),
        T_hand_tool=_frozen(desc.T_parent_tool),
        base_half_extent=0.0 if box is None or desc.base_type != "planar" else max(box[:2]) / 2,
    )


def load_robot(ref="panda", *, key: str = "robot.model",
               base: list[float] | None = None,
               scene_dir: Path | None = None) -> RobotModel:
    """The model of a built-in robot name, a description file or an inline mapping.

    ``base`` is the scene's ``robot.base``: for a fixed base, where its URDF root
    stands instead of where the description says (x y theta on the floor, or x y z
    roll pitch yaw; the composed files then carry a suffix naming the pose); a
    planar base's start is x y theta and leaves the model alone.
    ``scene_dir``: where the scene's relative paths start (else the repository root).

    Raises:
        ParamError: at ``key`` (and the key path inside the description), or at
            ``robot.base``.
    """
    import dataclasses
    import hashlib

    from hcsp.core.errors import ParamError
    from hcsp.domains.manipulation.robot_description import load_description
    if base is not None and len(base) not in (3, 6):
        raise ParamError("robot.base", f"expected x y theta (3 numbers) or, for a fixed base, "
                                       f"x y z roll pitch yaw (6), got {len(base)}")
    desc = load_description(ref, key=key, scene_dir=scene_dir)
    file_name = None
    if base is not None and desc.base_type == "planar" and len(base) == 6:
        raise ParamError("robot.base", f"the robot {desc.name!r} has a planar base: give "
                                       f"x y theta of its start")
    if base is not None and desc.base_type == "fixed":
        xyzrpy = base if len(base) == 6 else [base[0], base[1], 0.0, 0.0, 0.0, base[2]]
        pose = np.round(xyzrpy_to_matrix(xyzrpy), 9)
        if not np.allclose(pose, desc.T_world_root):
            tag = hashlib.sha256(pose.tobytes()).hexdigest()[:8]
            desc = dataclasses.replace(desc, T_world_root=pose)
            file_name = f"{desc.name}-{tag}"
    try:
        return build_robot(desc, file_name=file_name)
    except (FileNotFoundError, ValueError) as exc:
        raise ParamError(key, str(exc)) from None


def mobile_panda() -> RobotModel:
    """The default robot: the Panda on a planar base (``assets/robots/panda.yaml``)."""
    return load_robot("panda")
