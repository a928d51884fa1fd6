"""Composing a robot's URDF from its description: base, parts, tool frame.

:func:`compose_urdf` writes one URDF text holding the robot as pybullet,
yourdfpy (the workbench) and the recorder load it::

    planar:  world ─base_x (prismatic x)─► base_x_link ─base_y (prismatic y)─► base_y_link
             ─base_theta (continuous z)─► <base link> ─base_to_arm (fixed, mount)─► <URDF root> …
    fixed:   world ─base_to_arm (fixed, pose)─► <URDF root> …
    parts:   <parent link> ─hcsp_attach_<i> (fixed, pose)─► <part's root> …
    tool:    <tool parent> ─hcsp_tool_joint (fixed, offset)─► hcsp_tool

The planar base link is a box standing on the floor (its bottom at z = 0 when
the base joints are zero) when the description gives one. All links and
joints of the URDF and its parts are kept; mesh file names are rewritten to
absolute paths (``package://<pkg>/<path>`` is looked up next to the URDF file
and in the folders above it, ``pybullet_data:<path>`` in pybullet_data). With
``arm_only`` the result is the subtree below the arm's base link plus the tool
frame: the fixed-base model the IK solver loads.
"""

from __future__ import annotations

import copy
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np

from hcsp.domains.manipulation.assets import pybullet_data_dir
from hcsp.domains.manipulation.robot_description import RobotDescription
from hcsp.domains.manipulation.transforms import matrix_to_xyzrpy
from hcsp.domains.manipulation.urdf_facts import root_link

TOOL_LINK = "hcsp_tool"
BASE_JOINTS = ("base_x", "base_y", "base_theta")


def _fmt(values) -> str:
    return " ".join(f"{float(v):g}" for v in values)


def _inertial(parent: ET.Element, mass: float, diag, xyz=(0.0, 0.0, 0.0)) -> None:
    inertial = ET.SubElement(parent, "inertial")
    ET.SubElement(inertial, "origin", rpy="0 0 0", xyz=_fmt(xyz))
    ET.SubElement(inertial, "mass", value=f"{mass:g}")
    ET.SubElement(inertial, "inertia", ixx=f"{diag[0]:g}", ixy="0", ixz="0", iyy=f"{diag[1]:g}",
                  iyz="0", izz=f"{diag[2]:g}")


def _tiny_link(robot: ET.Element, name: str) -> None:
    """A link without geometry and with a small inertial (pybullet wants one)."""
    _inertial(ET.SubElement(robot, "link", name=name), 0.01, (1e-5, 1e-5, 1e-5))


def _joint(robot: ET.Element, name: str, kind: str, parent: str, child: str, *,
           T: np.ndarray | None = None, axis=None, limits=None) -> None:
    joint = ET.SubElement(robot, "joint", name=name, type=kind)
    xyzrpy = np.zeros(6) if T is None else matrix_to_xyzrpy(T)
    ET.SubElement(joint, "origin", rpy=_fmt(np.where(np.abs(xyzrpy[3:]) < 1e-12, 0.0,
                                                     xyzrpy[3:])),
                  xyz=_fmt(np.where(np.abs(xyzrpy[:3]) < 1e-12, 0.0, xyzrpy[:3])))
    ET.SubElement(joint, "parent", link=parent)
    ET.SubElement(joint, "child", link=child)
    if axis is not None:
        ET.SubElement(joint, "axis", xyz=_fmt(axis))
    if kind == "continuous":
        ET.SubElement(joint, "limit", effort="1000", velocity="1.0")
    elif limits is not None:
        ET.SubElement(joint, "limit", effort="1000", lower=f"{limits[0]:g}",
                      upper=f"{limits[1]:g}", velocity="1.0")


def _base_box(robot: ET.Element, name: str, size, mass: float) -> None:
    sx, sy, sz = size
    link = ET.SubElement(robot, "link", name=name)
    _inertial(link, mass, (mass / 12 * (sy * sy + sz * sz), mass / 12 * (sx * sx + sz * sz),
                           mass / 12 * (sx * sx + sy * sy)), xyz=(0.0, 0.0, sz / 2))
    for tag in ("visual", "collision"):
        el = ET.SubElement(link, tag)
        ET.SubElement(el, "origin", rpy="0 0 0", xyz=_fmt((0.0, 0.0, sz / 2)))
        ET.SubElement(ET.SubElement(el, "geometry"), "box", size=_fmt(size))
        if tag == "visual":
            mat = ET.SubElement(el, "material", name="hcsp_base_grey")
            ET.SubElement(mat, "color", rgba="0.35 0.37 0.40 1")


def mesh_path(filename: str, urdf: Path) -> str:
    """Absolute path of a URDF mesh reference (see the module docstring).

    Raises:
        FileNotFoundError: no such file (one line naming the URDF and the reference).
    """
    if filename.startswith("pybullet_data:"):
        candidates = [pybullet_data_dir() / filename.removeprefix("pybullet_data:")]
    elif filename.startswith("package://"):
        rel = filename.removeprefix("package://")
        candidates = [d / rel for d in (urdf.parent, *urdf.parent.parents)][:5]
        candidates.append(urdf.parent / rel.partition("/")[2])
    elif filename.startswith("file://"):
        candidates = [Path(filename.removeprefix("file://"))]
    else:
        candidates = [urdf.parent / filename]
    for path in candidates:
        if path.is_file():
            return str(path.resolve())
    raise FileNotFoundError(f"{urdf}: mesh {filename!r} not found")


def _elements(urdf: Path) -> tuple[str, list[ET.Element]]:
    """The URDF's root link name and its link/joint/material elements, meshes rewritten."""
    root = ET.parse(urdf).getroot()
    out = []
    for el in root:
        if el.tag not in ("link", "joint", "material"):
            continue
        el = copy.deepcopy(el)
        for mesh in el.iter("mesh"):
            mesh.set("filename", mesh_path(mesh.get("filename", ""), urdf))
        out.append(el)
    return root_link(root, str(urdf)), out


def _subtree(elements: list[ET.Element], top: str) -> list[ET.Element]:
    """The elements of the links below ``top`` (itself included) and their joints."""
    children: dict[str, list[str]] = {}
    for el in elements:
        if el.tag == "joint":
            children.setdefault(el.find("parent").get("link", ""), []).append(  # type: ignore[union-attr]
                el.find("child").get("link", ""))  # type: ignore[union-attr]
    keep, todo = set(), [top]
    while todo:
        link = todo.pop()
        keep.add(link)
        todo.extend(children.get(link, []))
    return [el for el in elements if el.tag == "material"
            or (el.tag == "link" and el.get("name") in keep)
            or (el.tag == "joint" and el.find("parent").get("link") in keep)]  # type: ignore[union-attr]


def compose_urdf(desc: RobotDescription, *, arm_only: bool = False) -> str:
    """The composed URDF text of ``desc`` (see the module docstring)."""
    urdf = Path(desc.urdf)
    root_link, elements = _elements(urdf)
    names = {el.get("name") for el in elements if el.tag == "link"}
    robot = ET.Element("robot", name=f"{desc.name}_arm" if arm_only else desc.name)
    robot.append(ET.Comment(f" composed by hcsp from {urdf} "))
    for i, part in enumerate(desc.parts):
        part_root, part_elements = _elements(Path(part.urdf))
        clash = names & {el.get("name") for el in part_elements if el.tag == "link"}
        if clash:
            raise ValueError(f"{part.urdf}: link names {sorted(clash)} clash with the robot's")
        elements += part_elements
        holder = ET.Element("robot")
        _joint(holder, f"hcsp_attach_{i}", "fixed", part.parent, part_root, T=part.T_parent_root)
        elements.append(holder[0])
    if arm_only:
        elements = _subtree(elements, desc.arm_base_link)
    else:
        world = "world" if "world" not in names else "hcsp_world"
        _tiny_link(robot, world)
        if desc.base_type == "planar":
            _tiny_link(robot, "base_x_link")
            _tiny_link(robot, "base_y_link")
            if desc.base_box is not None:
                _base_box(robot, desc.base_link, desc.base_box, desc.base_mass)
            else:
                _tiny_link(robot, desc.base_link)
            lim = (-desc.base_range, desc.base_range)
            _joint(robot, "base_x", "prismatic", world, "base_x_link", axis=(1, 0, 0),
                   limits=lim)
            _joint(robot, "base_y", "prismatic", "base_x_link", "base_y_link", axis=(0, 1, 0),
                   limits=lim)
            _joint(robot, "base_theta", "continuous", "base_y_link", desc.base_link,
                   axis=(0, 0, 1))
            _joint(robot, "base_to_arm", "fixed", desc.base_link, root_link, T=desc.T_base_root)
        else:
            _joint(robot, "base_to_arm", "fixed", world, root_link, T=desc.T_world_root)
    robot.extend(elements)
    _tiny_link(robot, TOOL_LINK)
    _joint(robot, "hcsp_tool_joint", "fixed", desc.tool_parent, TOOL_LINK, T=desc.T_parent_tool)
    ET.indent(robot, space="  ")
    return '<?xml version="1.0" ?>\n' + ET.tostring(robot, encoding="unicode") + "\n"
