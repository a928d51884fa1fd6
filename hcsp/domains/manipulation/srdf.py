"""MoveIt's semantic robot description (SRDF), read for what hcsp needs of it.

An SRDF names a URDF's *planning groups* (``<group>`` of ``<chain>``,
``<joint>``, ``<link>`` or nested ``<group>`` entries), *end effectors*
(``<end_effector name parent_link group>``), *named group states*
(``<group_state name group>`` with ``<joint name value>``) and *disabled
collision pairs* (``<disable_collisions link1 link2 reason>``). Reading it
checks only that it is well-formed; :func:`check_against_urdf` checks it
against the URDF it describes.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from dataclasses import dataclass, field
from pathlib import Path


@dataclass(frozen=True)
class SrdfGroup:
    """A planning group: its chain ``(base_link, tip_link)`` or its joints, links, subgroups."""

    name: str
    chain: tuple[str, str] | None = None
    joints: tuple[str, ...] = ()
    links: tuple[str, ...] = ()
    subgroups: tuple[str, ...] = ()


@dataclass(frozen=True)
class Srdf:
    """The parts of an SRDF hcsp uses.

    Attributes:
        path: the file.
        robot_name: ``<robot name>``.
        groups: group name -> :class:`SrdfGroup`.
        end_effectors: ``(name, parent_link, group)`` per end effector.
        group_states: ``(group, state name)`` -> joint name -> value (rad or m).
        disabled_collisions: ``(link1, link2, reason)`` per pair.
    """

    path: str
    robot_name: str
    groups: dict[str, SrdfGroup] = field(default_factory=dict)
    end_effectors: tuple[tuple[str, str, str], ...] = ()
    group_states: dict[tuple[str, str], dict[str, float]] = field(default_factory=dict)
    disabled_collisions: tuple[tuple[str, str, str], ...] = ()

    def group_joints(self, name: str, urdf_joints_of_chain) -> tuple[str, ...]:
        """The joints of a group, in order: a chain's through ``urdf_joints_of_chain(base,
        tip)``, then listed joints, then subgroups' joints."""
        group = self.groups[name]
        out: list[str] = []
        if group.chain is not None:
            out.extend(urdf_joints_of_chain(*group.chain))
        out.extend(group.joints)
        for sub in group.subgroups:
            out.extend(self.group_joints(sub, urdf_joints_of_chain))
        return tuple(dict.fromkeys(out))


def _attr(el: ET.Element, name: str, where: str) -> str:
    value = el.get(name)
    if not value:
        raise ValueError(f"<{el.tag}> in {where} has no {name!r}")
    return value


def read_srdf(path: str | Path) -> Srdf:
    """Read an SRDF file.

    Raises:
        FileNotFoundError: the file does not exist.
        ValueError: not XML, not an SRDF ``<robot>``, or an element lacks a required
            attribute (one line naming the file).
    """
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"SRDF {str(path)!r} not found")
    try:
        root = ET.parse(path).getroot()
    except ET.ParseError as exc:
        raise ValueError(f"{path}: not a readable SRDF: {exc}") from None
    if root.tag != "robot":
        raise ValueError(f"{path}: not an SRDF (root element <{root.tag}>, expected <robot>)")
    where = str(path)
    groups: dict[str, SrdfGroup] = {}
    for g in root.findall("group"):
        name = _attr(g, "name", where)
        chain = None
        for c in g.findall("chain"):
            chain = (_attr(c, "base_link", where), _attr(c, "tip_link", where))
        groups[name] = SrdfGroup(
            name,
            chain,
            tuple(_attr(j, "name", where) for j in g.findall("joint")),
            tuple(_attr(k, "name", where) for k in g.findall("link")),
            tuple(_attr(s, "name", where) for s in g.findall("group")),
        )
    effectors = tuple(
        (_attr(e, "name", where), _attr(e, "parent_link", where), _attr(e, "group", where))
        for e in root.findall("end_effector")
    )
    states: dict[tuple[str, str], dict[str, float]] = {}
    for s in root.findall("group_state"):
        key = (_attr(s, "group", where), _attr(s, "name", where))
        values: dict[str, float] = {}
        for j in s.findall("joint"):
            try:
                values[_attr(j, "name", where)] = float(_attr(j, "value", where))
            except ValueError as exc:
                raise ValueError(f"{path}: group_state {key[1]!r}: {exc}") from None
        states[key] = values
    disabled = tuple(
        (_attr(d, "link1", where), _attr(d, "link2", where), d.get("reason", "srdf"))
        for d in root.findall("disable_collisions")
    )
    return Srdf(str(path), root.get("name", ""), groups, effectors, states, disabled)


def check_against_urdf(srdf: Srdf, links: set[str], joints: set[str]) -> None:
    """Raise ValueError (one line naming the SRDF) if it names a link, joint or group
    the URDF (or the SRDF itself) lacks."""
    where = srdf.path

    def need(kind: str, name: str, known: set[str], context: str) -> None:
        if name not in known:
            raise ValueError(f"{where}: {context} names {kind} {name!r}, which the URDF lacks")

    for g in srdf.groups.values():
        ctx = f"group {g.name!r}"
        if g.chain is not None:
            need("link", g.chain[0], links, ctx)
            need("link", g.chain[1], links, ctx)
        for j in g.joints:
            need("joint", j, joints, ctx)
        for k in g.links:
            need("link", k, links, ctx)
        for s in g.subgroups:
            if s not in srdf.groups:
                raise ValueError(f"{where}: {ctx} names group {s!r}, which the SRDF lacks")
    for name, parent, group in srdf.end_effectors:
        need("link", parent, links, f"end effector {name!r}")
        if group not in srdf.groups:
            raise ValueError(f"{where}: end effector {name!r} names group {group!r}, "
                             f"which the SRDF lacks")
    for (group, state), values in srdf.group_states.items():
        if group not in srdf.groups:
            raise ValueError(f"{where}: group_state {state!r} names group {group!r}, "
                             f"which the SRDF lacks")
        for j in values:
            need("joint", j, joints, f"group_state {state!r}")
    for a, b, _ in srdf.disabled_collisions:
        need("link", a, links, "disable_collisions")
        need("link", b, links, "disable_collisions")
