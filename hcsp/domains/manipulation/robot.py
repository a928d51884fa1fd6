"""The mobile manipulator: a Franka Panda on a planar base, composed at run time.

The Panda model is read from the installed ``pybullet_data`` package
(``franka_panda/panda.urdf``), never copied into the repository, and composed
with :mod:`xml.etree` with a planar base of our own::

    world ─base_x (prismatic, x)─► base_x_link ─base_y (prismatic, y)─► base_y_link
          ─base_theta (continuous, z)─► base_link ─base_to_arm (fixed)─► panda_link0 ─► …
          … panda_hand ─hcsp_tool_joint (fixed, z = +0.1034 m)─► hcsp_tool

``base_link`` is a 0.56 × 0.56 × 0.30 m box whose bottom is on the floor (z = 0)
when the base joints are zero; ``panda_link0`` sits on top of it at
``(0.12, 0, 0.30)`` in ``base_link``. All Panda links and joints are kept as
they are, with the ``package://meshes/...`` filenames rewritten to absolute
paths inside ``pybullet_data/franka_panda``, so both pybullet and yourdfpy (the
viser workbench) load the same file.

The composed URDF is written to ``$HCSP_CACHE/robots/mobile_panda.urdf``
(``~/.cache/hcsp`` when ``HCSP_CACHE`` is unset), rewritten only when its
content changes, atomically.
"""

from __future__ import annotations

import math
import os
import tempfile
import xml.etree.ElementTree as ET
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from hcsp.domains.manipulation.transforms import xyzrpy_to_matrix

#: Tool frame offset along ``panda_hand``'s z axis (metres): the point midway
#: between the fingertip pads, as MoveIt's ``panda_hand_tcp``.
TOOL_OFFSET_Z = 0.1034
#: Base box size (x, y, z) in metres.
BASE_SIZE = (0.56, 0.56, 0.30)
#: Position of ``panda_link0`` in ``base_link`` (metres).
ARM_MOUNT_XYZ = (0.12, 0.0, 0.30)
#: Mass of the base box (kg).
BASE_MASS = 40.0
#: Half-range of the prismatic base joints (metres).
BASE_RANGE = 10.0

ARM_JOINTS = tuple(f"panda_joint{i}" for i in range(1, 8))
BASE_JOINTS = ("base_x", "base_y", "base_theta")
FINGER_JOINTS = ("panda_finger_joint1", "panda_finger_joint2")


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


def panda_urdf_source() -> Path:
    """Path of ``franka_panda/panda.urdf`` inside the installed ``pybullet_data``."""
    import pybullet_data

    path = Path(pybullet_data.getDataPath()) / "franka_panda" / "panda.urdf"
    if not path.is_file():
        raise FileNotFoundError(f"pybullet_data has no Panda model: {path} is missing")
    return path


# -- URDF composition --------------------------------------------------------


def _fmt(values: tuple[float, ...]) -> str:
    return " ".join(f"{v:g}" for v in values)


def _inertial(
    parent: ET.Element, mass: float, diag: tuple[float, float, float], xyz=(0.0, 0.0, 0.0)
) -> None:
    inertial = ET.SubElement(parent, "inertial")
    ET.SubElement(inertial, "origin", rpy="0 0 0", xyz=_fmt(xyz))
    ET.SubElement(inertial, "mass", value=f"{mass:g}")
    ET.SubElement(
        inertial,
        "inertia",
        ixx=f"{diag[0]:g}",
        ixy="0",
        ixz="0",
        iyy=f"{diag[1]:g}",
        iyz="0",
        izz=f"{diag[2]:g}",
    )


def _tiny_link(robot: ET.Element, name: str) -> None:
    """A link without geometry and with a small inertial (pybullet wants one)."""
    link = ET.SubElement(robot, "link", name=name)
    _inertial(link, 0.01, (1e-5, 1e-5, 1e-5))


def _joint(
    robot: ET.Element,
    name: str,
    kind: str,
    parent: str,
    child: str,
    *,
    xyz: tuple[float, float, float] = (0.0, 0.0, 0.0),
    axis: tuple[float, float, float] | None = None,
    limits: tuple[float, float] | None = None,
) -> None:
    joint = ET.SubElement(robot, "joint", name=name, type=kind)
    ET.SubElement(joint, "origin", rpy="0 0 0", xyz=_fmt(xyz))
    ET.SubElement(joint, "parent", link=parent)
    ET.SubElement(joint, "child", link=child)
    if axis is not None:
        ET.SubElement(joint, "axis", xyz=_fmt(axis))
    if kind == "continuous":
        ET.SubElement(joint, "limit", effort="1000", velocity="1.0")
    elif limits is not None:
        ET.SubElement(
            joint,
            "limit",
            effort="1000",
            lower=f"{limits[0]:g}",
            upper=f"{limits[1]:g}",
            velocity="1.0",
        )


def _base_link(robot: ET.Element) -> None:
    sx, sy, sz = BASE_SIZE
    link = ET.SubElement(robot, "link", name="base_link")
    m = BASE_MASS
    _inertial(
        link,
        m,
        (m / 12 * (sy * sy + sz * sz), m / 12 * (sx * sx + sz * sz), m / 12 * (sx * sx + sy * sy)),
        xyz=(0.0, 0.0, sz / 2),
    )
    for tag in ("visual", "collision"):
        el = ET.SubElement(link, tag)
        ET.SubElement(el, "origin", rpy="0 0 0", xyz=_fmt((0.0, 0.0, sz / 2)))
        geom = ET.SubElement(el, "geometry")
        ET.SubElement(geom, "box", size=_fmt(BASE_SIZE))
        if tag == "visual":
            mat = ET.SubElement(el, "material", name="hcsp_base_grey")
            ET.SubElement(mat, "color", rgba="0.35 0.37 0.40 1")


def compose_urdf(panda_urdf: Path, *, with_base: bool = True) -> str:
    """The mobile-Panda URDF text composed from the Panda model at ``panda_urdf``.

    Mesh references ``package://meshes/...`` (and plain relative names) are
    rewritten to absolute paths relative to the Panda file's directory. With
    ``with_base=False`` the result is the arm alone (root ``panda_link0``) plus
    the tool frame, for a fixed-base IK solver.
    """
    panda = ET.parse(panda_urdf).getroot()
    mesh_root = panda_urdf.parent
    robot = ET.Element("robot", name="mobile_panda" if with_base else "panda_arm")
    robot.append(ET.Comment(f" composed by hcsp.domains.manipulation.robot from {panda_urdf} "))

    if with_base:
        _tiny_link(robot, "world")
        _tiny_link(robot, "base_x_link")
        _tiny_link(robot, "base_y_link")
        _base_link(robot)
        lim = (-BASE_RANGE, BASE_RANGE)
        _joint(robot, "base_x", "prismatic", "world", "base_x_link", axis=(1, 0, 0), limits=lim)
        _joint(
            robot, "base_y", "prismatic", "base_x_link", "base_y_link", axis=(0, 1, 0), limits=lim
        )
        _joint(robot, "base_theta", "continuous", "base_y_link", "base_link", axis=(0, 0, 1))
        _joint(robot, "base_to_arm", "fixed", "base_link", "panda_link0", xyz=ARM_MOUNT_XYZ)

    for el in panda:
        if el.tag not in ("link", "joint", "material"):
            continue
        for mesh in el.iter("mesh"):
            fname = mesh.get("filename", "")
            rel = fname.removeprefix("package://")
            mesh.set("filename", str((mesh_root / rel).resolve()))
        robot.append(el)

    _tiny_link(robot, "hcsp_tool")
    _joint(
        robot, "hcsp_tool_joint", "fixed", "panda_hand", "hcsp_tool", xyz=(0.0, 0.0, TOOL_OFFSET_Z)
    )
    ET.indent(robot, space="  ")
    return '<?xml version="1.0" ?>\n' + ET.tostring(robot, encoding="unicode") + "\n"


def build_urdf(*, with_base: bool = True) -> str:
    """Compose the URDF, write it to the cache if it changed; its absolute path.

    ``robots/mobile_panda.urdf`` (or ``robots/panda_arm.urdf`` without the base).
    """
    text = compose_urdf(panda_urdf_source(), with_base=with_base)
    name = "mobile_panda.urdf" if with_base else "panda_arm.urdf"
    path = (cache_dir() / "robots" / name).resolve()
    write_if_changed(path, text)
    return str(path)


def urdf_joint_limits(urdf_text: str) -> dict[str, tuple[float, float]]:
    """Position limits of every movable joint (rad or m); continuous joints ±inf."""
    root = ET.fromstring(urdf_text)
    limits: dict[str, tuple[float, float]] = {}
    for joint in root.iter("joint"):
        kind = joint.get("type")
        name = joint.get("name", "")
        if kind == "continuous":
            limits[name] = (-math.inf, math.inf)
        elif kind in ("revolute", "prismatic"):
            lim = joint.find("limit")
            if lim is None:
                raise ValueError(f"joint {name} of type {kind} has no <limit>")
            limits[name] = (float(lim.get("lower", "0")), float(lim.get("upper", "0")))
    return limits


def _frozen(a: np.ndarray) -> np.ndarray:
    a = np.array(a, dtype=float)
    a.setflags(write=False)
    return a


# -- the model -----------------------------------------------------------------

#: Arm configuration for driving (rad): the arm folded over the base, the hand
#: above ``panda_link0``; every link within 0.33 m of the base's vertical axis
#: (the base's own corners are 0.396 m out, so yawing in place sweeps no more
#: than the base does) and free of self-collision and of the base, fingers open
#: or closed (checked in the tests).
TUCK_ARM = (0.0, -1.45, 0.0, -2.65, 0.0, 0.8, 0.785)
#: A neutral arm configuration (rad): elbow up, hand in front pointing down.
READY_ARM = (0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785)
#: Arm configurations (rad) for carrying a held object close to the base: the
#: first holds the tool at about (0.36, 0, 1.0) m in ``base_link`` with tool z
#: forward and tool x up (an upright object held from the side); the second is
#: ``READY_ARM`` (tool pointing down, an object held from above).
CARRY_ARMS = ((0.0, -1.6, 0.0, -2.87, 0.0, 2.8, 0.785), READY_ARM)
#: Links that touch a held object: it may be in contact with these.
GRIPPER_LINKS = (
    "panda_link7",
    "panda_link8",
    "panda_hand",
    "panda_leftfinger",
    "panda_rightfinger",
    "hcsp_tool",
)


@dataclass(frozen=True, eq=False)
class RobotModel:
    """Names, limits and canonical configurations of the mobile Panda.

    Attributes:
        urdf_path: absolute path of the composed URDF.
        base_joints: ``(x, y, theta)`` joints of the planar base (m, m, rad),
            the pose of ``base_link`` in the world, about world z.
        arm_joints: the Panda's seven revolute joints (rad).
        finger_joints: the two prismatic finger joints; each one's value is
            that finger's opening in metres, 0 (closed) .. ``gripper_max``.
        hand_link: the hand link (fingers attach to it).
        tool_link: the grasp/tool frame, fixed on the hand at z = +0.1034 m:
            between the fingertip pads, z pointing out of the hand, the fingers
            closing along its **y** axis (finger 1 moves along +y, finger 2
            along −y: the finger joint axes are (0, ±1, 0) in ``panda_hand``,
            whose orientation the tool frame shares).
        arm_base_link: the arm's first link, fixed on the base.
        T_base_arm: 4x4 transform of ``arm_base_link`` in ``base_link``.
        joint_limits: joint name -> (lower, upper) from the URDF (rad or m);
            ``base_theta`` is (-inf, inf).
        gripper_max: largest opening of each finger (m).
        tuck_arm: 7 arm joint values (rad) for driving around.
        ready_arm: 7 arm joint values (rad) of a neutral pose.
        carry_arms: arm configurations (rad) for carrying a held object.
        gripper_links: links a held object may touch (hand, fingers, wrist, tool).
        arm_urdf: absolute path of the arm alone (root ``panda_link0``, with
            ``hcsp_tool``), for a fixed-base IK solver.
        T_hand_tool: 4x4 transform of ``tool_link`` in ``hand_link``.
        base_half_extent: half the side of the square base (m).
    """

    urdf_path: str
    base_joints: tuple[str, ...] = BASE_JOINTS
    arm_joints: tuple[str, ...] = ARM_JOINTS
    finger_joints: tuple[str, ...] = FINGER_JOINTS
    hand_link: str = "panda_hand"
    tool_link: str = "hcsp_tool"
    arm_base_link: str = "panda_link0"
    T_base_arm: np.ndarray = field(
        default_factory=lambda: _frozen(xyzrpy_to_matrix((*ARM_MOUNT_XYZ, 0.0, 0.0, 0.0)))
    )
    joint_limits: dict[str, tuple[float, float]] = field(default_factory=dict)
    gripper_max: float = 0.04
    tuck_arm: tuple[float, ...] = TUCK_ARM
    ready_arm: tuple[float, ...] = READY_ARM
    carry_arms: tuple[tuple[float, ...], ...] = CARRY_ARMS
    gripper_links: tuple[str, ...] = GRIPPER_LINKS
    arm_urdf: str = ""
    T_hand_tool: np.ndarray = field(
        default_factory=lambda: _frozen(xyzrpy_to_matrix((0.0, 0.0, TOOL_OFFSET_Z, 0.0, 0.0, 0.0)))
    )
    base_half_extent: float = BASE_SIZE[0] / 2

    @property
    def movable_joints(self) -> tuple[str, ...]:
        """Base, arm and finger joints, in that order."""
        return self.base_joints + self.arm_joints + self.finger_joints


def mobile_panda() -> RobotModel:
    """Compose (or reuse) the cached mobile-Panda URDF and describe it."""
    path = build_urdf()
    limits = urdf_joint_limits(Path(path).read_text(encoding="utf-8"))
    return RobotModel(urdf_path=path, joint_limits=limits, arm_urdf=build_urdf(with_base=False))
