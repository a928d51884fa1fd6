"""Links and joints of a URDF tree, read with :mod:`xml.etree`, for checking names.

What a robot description (:mod:`.robot_description`) is checked against: which
links and joints exist, which joints move, the movable joints of a chain, limits.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path

import numpy as np


@dataclass
class UrdfFacts:
    """Links and joints of a URDF tree (the robot and its parts), for checking names."""

    links: set[str]
    joints: dict[str, ET.Element]
    by_child: dict[str, ET.Element]

    @classmethod
    def of(cls, roots: list[ET.Element]) -> UrdfFacts:
        links = {link.get("name", "") for r in roots for link in r.findall("link")}
        joints = {j.get("name", ""): j for r in roots for j in r.findall("joint")}
        by_child = {}
        for j in joints.values():
            child = j.find("child")
            if child is not None:
                by_child[child.get("link", "")] = j
        return cls(links, joints, by_child)

    def movable(self, name: str) -> bool:
        return self.joints[name].get("type") not in ("fixed", None)

    def chain(self, base: str, tip: str) -> tuple[str, ...]:
        """Movable joints from ``base`` to ``tip`` in order; ValueError if not serial."""
        for link in (base, tip):
            if link not in self.links:
                raise ValueError(f"the URDF has no link {link!r}")
        path: list[str] = []
        link = tip
        while link != base:
            joint = self.by_child.get(link)
            if joint is None:
                raise ValueError(f"not a serial chain: {tip!r} does not descend from {base!r}")
            path.append(joint.get("name", ""))
            parent = joint.find("parent")
            link = "" if parent is None else parent.get("link", "")
        return tuple(j for j in reversed(path) if self.movable(j))

    def children(self) -> dict[str, list[str]]:
        """Link -> the links its joints carry."""
        out: dict[str, list[str]] = {}
        for child, joint in self.by_child.items():
            parent = joint.find("parent")
            out.setdefault("" if parent is None else parent.get("link", ""), []).append(child)
        return out

    def joint_limits(self) -> dict[str, tuple[float, float]]:
        """Position limits of every revolute, prismatic and continuous joint (rad or m;
        continuous ±inf)."""
        return {name: self.limits(name) for name, j in self.joints.items()
                if j.get("type") in ("revolute", "prismatic", "continuous")}

    def limits(self, name: str) -> tuple[float, float]:
        joint = self.joints[name]
        if joint.get("type") == "continuous":
            return (-np.inf, np.inf)
        lim = joint.find("limit")
        if lim is None:
            raise ValueError(f"joint {name!r} has no <limit>")
        return float(lim.get("lower", "0")), float(lim.get("upper", "0"))


def parse_robot_xml(path: Path, what: str) -> ET.Element:
    try:
        root = ET.parse(path).getroot()
    except ET.ParseError as exc:
        raise ValueError(f"{path}: not a readable {what}: {exc}") from None
    if root.tag != "robot":
        raise ValueError(f"{path}: not a {what} (root element <{root.tag}>)")
    return root


def root_link(robot: ET.Element, where: str) -> str:
    """The one link of a URDF ``<robot>`` no joint carries.

    Raises:
        ValueError: not one tree (``where`` names the file).
    """
    children = {c.get("link") for j in robot.findall("joint") for c in j.findall("child")}
    roots = [k.get("name", "") for k in robot.findall("link") if k.get("name") not in children]
    if len(roots) != 1:
        raise ValueError(f"{where}: not one tree: root links {roots}")
    return roots[0]
