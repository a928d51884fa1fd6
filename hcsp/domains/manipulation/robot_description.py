"""A robot described as data: its URDF, and an SRDF or the same facts in YAML.

A description names the robot's URDF and says which joints are the arm (a
chain ``base_link`` → ``tip_link``), where the tool frame is (a link and an
offset), which joints are the gripper (a *drive* joint and the joints that
follow it, with their open and closed values), named arm configurations
(``tuck`` is required: the start arm unless the scene gives one), and how the
robot stands: a ``fixed`` base at a pose, or a ``planar`` base (x, y, θ joints
composed around the arm's root link, with an optional box for a body). An
SRDF (MoveIt's semantic description) may give the arm (a planning group), the
tool link (an end effector's parent link), the gripper (the end effector's
group, its ``open``/``closed`` group states), named configurations (the arm
group's states) and disabled collision pairs; keys given in YAML win.

Tool frame convention (the grasp samplers rely on it): z points out of the
hand (the approach direction) and the fingers close along y.

Built-in descriptions live in ``assets/robots/<name>.yaml``; a scene names one
(``robot.model: panda``), a description file of its own, or gives one inline
(``robot.description``). Paths in a description are ``pybullet_data:<path>``,
absolute, or relative to the file that holds the description (for an inline one
or a scene's description file: the scene file's folder, else the repository
root).
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from hcsp.core.errors import ParamError
from hcsp.core.params import check_fields
from hcsp.domains.manipulation.assets import REPO_ROOT, pybullet_data_dir
from hcsp.domains.manipulation.robot_fields import DESCRIPTION_FIELDS
from hcsp.domains.manipulation.srdf import Srdf, check_against_urdf, read_srdf
from hcsp.domains.manipulation.transforms import xyzrpy_to_matrix
from hcsp.domains.manipulation.urdf_facts import UrdfFacts, parse_robot_xml, root_link

ROBOTS_DIR = REPO_ROOT / "assets" / "robots"

@dataclass(frozen=True)
class GripperJoint:
    """A gripper joint and how it follows the drive: ``value = a * drive + b``."""

    name: str
    a: float
    b: float


@dataclass(frozen=True)
class Part:
    """A URDF fixed onto a link of the robot (e.g. a gripper on a flange)."""

    urdf: str
    parent: str
    T_parent_root: np.ndarray


@dataclass(frozen=True, eq=False)
class RobotDescription:
    """A resolved, checked robot description (see the module docstring).

    Attributes:
        name: the composed model's name (file names in the cache).
        urdf: absolute path of the robot's URDF.
        source: where the description came from (for messages).
        base_type: ``"fixed"`` or ``"planar"``.
        T_world_root: fixed: the URDF root's pose in the world (4x4).
        T_base_root: planar: the URDF root's pose in the base link (4x4).
        base_box, base_mass, base_range, base_link: the planar base.
        arm_base_link, arm_tip_link, arm_joints: the arm chain.
        tool_parent: the link the tool frame is fixed to; ``T_parent_tool`` its pose there.
        gripper_open, gripper_closed: the drive joint's values (rad or m).
        gripper: every gripper joint (the drive first) and its affine map.
        configurations: name -> arm configurations (rad).
        acm_configuration: the named configuration of the default contacts.
        parts: URDFs fixed onto links.
        disabled_collisions: SRDF link pairs never checked, with their reasons.
    """

    name: str
    urdf: str
    source: str
    base_type: str
    T_world_root: np.ndarray
    T_base_root: np.ndarray
    base_box: tuple[float, float, float] | None
    base_mass: float
    base_range: float
    base_link: str
    arm_base_link: str
    arm_tip_link: str
    arm_joints: tuple[str, ...]
    tool_parent: str
    T_parent_tool: np.ndarray
    gripper_open: float
    gripper_closed: float
    gripper: tuple[GripperJoint, ...]
    configurations: dict[str, tuple[tuple[float, ...], ...]]
    acm_configuration: str
    parts: tuple[Part, ...]
    disabled_collisions: tuple[tuple[str, str, str], ...]


def resolve_path(ref: str, base_dir: Path | tuple[Path, ...]) -> Path:
    """The file a description names (see the module docstring); it must exist.

    ``base_dir``: the folder a relative path starts from, or folders tried in turn.
    """
    if ref.startswith("pybullet_data:"):
        candidates = [pybullet_data_dir() / ref.removeprefix("pybullet_data:")]
    elif Path(ref).is_absolute():
        candidates = [Path(ref)]
    else:
        dirs = base_dir if isinstance(base_dir, tuple) else (base_dir,)
        candidates = [Path(d) / ref for d in dict.fromkeys(dirs)]
    for path in candidates:
        if path.is_file():
            return path.resolve()
    tried = " or ".join(str(c) for c in candidates)
    raise FileNotFoundError(f"{ref!r} not found: {tried} does not exist")


def load_description(ref: Any, *, key: str, scene_dir: Path | None = None
                     ) -> RobotDescription:
    """The description a scene names: a built-in name, a ``.yaml`` path, or a mapping.

    ``key`` is the key path of ``ref`` below the domain's params (for errors).
    Relative paths (of a description file; inside an inline description) start
    from ``scene_dir``, the scene file's folder, else the repository root.
    """
    dirs = (REPO_ROOT,) if scene_dir is None else (Path(scene_dir), REPO_ROOT)
    if isinstance(ref, str):
        path = ROBOTS_DIR / f"{ref}.yaml" if "/" not in ref and not ref.endswith(
            (".yaml", ".yml")) else None
        if path is None or not path.is_file():
            try:
                path = resolve_path(ref, dirs)
            except FileNotFoundError:
                known = ", ".join(sorted(p.stem for p in ROBOTS_DIR.glob("*.yaml")))
                raise ParamError(key, f"unknown robot model {ref!r} (built in: {known}; "
                                      f"or a description .yaml file)") from None
        try:
            raw = yaml.safe_load(path.read_text(encoding="utf-8"))
        except (OSError, yaml.YAMLError) as exc:
            raise ParamError(key, f"{path}: not a readable description: "
                                  f"{' '.join(str(exc).split())}") from None
        try:
            return describe(raw, base_dir=path.parent, source=str(path))
        except ParamError as exc:
            raise ParamError(key, f"{path}: {exc.key}: {exc.message}") from None
    try:
        return describe(ref, base_dir=dirs, source="inline")
    except ParamError as exc:
        raise ParamError(f"{key}.{exc.key}", exc.message) from None


def describe(raw: Any, *, base_dir: Path | tuple[Path, ...], source: str
             ) -> RobotDescription:
    """Check a description mapping against :data:`DESCRIPTION_FIELDS`, its URDF and SRDF.

    Raises:
        ParamError: at the key path (below the description) of the first problem.
    """
    d = check_fields(DESCRIPTION_FIELDS, raw, "")
    try:
        urdf = resolve_path(d["urdf"], base_dir)
        root = parse_robot_xml(urdf, "URDF")
    except (FileNotFoundError, ValueError) as exc:
        raise ParamError("urdf", str(exc)) from None
    srdf: Srdf | None = None
    if d["srdf"] is not None:
        try:
            srdf = read_srdf(resolve_path(d["srdf"], base_dir))
        except (FileNotFoundError, ValueError) as exc:
            raise ParamError("srdf", str(exc)) from None
    parts, roots = [], [root]
    for i, entry in enumerate(d["attach"]):
        try:
            part_path = resolve_path(entry["urdf"], base_dir)
            roots.append(parse_robot_xml(part_path, "URDF"))
        except (FileNotFoundError, ValueError) as exc:
            raise ParamError(f"attach[{i}].urdf", str(exc)) from None
        parts.append(Part(str(part_path), entry["parent"], xyzrpy_to_matrix(entry["pose"])))
        # the fixed joint the composition adds, so chains may run into the part
        try:
            part_root = root_link(roots[-1], str(part_path))
        except ValueError as exc:
            raise ParamError(f"attach[{i}].urdf", str(exc)) from None
        joint = ET.SubElement(ET.Element("robot"), "joint", name=f"hcsp_attach_{i}", type="fixed")
        ET.SubElement(joint, "parent", link=entry["parent"])
        ET.SubElement(joint, "child", link=part_root)
        roots.append(ET.Element("robot"))
        roots[-1].append(joint)
    facts = UrdfFacts.of(roots)
    for i, part in enumerate(parts):
        if part.parent not in facts.links:
            raise ParamError(f"attach[{i}].parent", f"the URDF has no link {part.parent!r}")
    if srdf is not None:
        try:
            check_against_urdf(srdf, facts.links, set(facts.joints))
        except ValueError as exc:
            raise ParamError("srdf", str(exc)) from None

    arm_base, arm_tip, arm_joints = _arm(d["arm"], srdf, facts)
    tool_parent = d["tool"]["link"]
    if tool_parent is None:
        tool_parent = srdf.end_effectors[0][1] if srdf and srdf.end_effectors else arm_tip
    if tool_parent != arm_tip:
        try:
            moving = facts.chain(arm_tip, tool_parent)
        except ValueError:
            moving = None
        if moving is None or moving:
            raise ParamError("tool.link", f"{tool_parent!r} must be {arm_tip!r} or fixed "
                                          f"below it (no joint may move it relative to the arm)")
    gripper, g_open, g_closed = _gripper(d["gripper"], srdf, facts, arm_joints)
    configurations = _configurations(d["configurations"], srdf, d["arm"]["group"], arm_joints,
                                     facts)
    base = d["base"]
    if base["type"] == "planar" and base["link"] in facts.links:
        raise ParamError("base.link", f"the URDF already has a link {base['link']!r}: "
                                      f"name the planar base's link otherwise")
    name = d["name"] or root.get("name") or urdf.stem
    box = base["box"]
    if box is not None and min(box) <= 0:
        raise ParamError("base.box", "sizes must be > 0")
    disabled = srdf.disabled_collisions if srdf is not None else ()
    return RobotDescription(
        name=name, urdf=str(urdf), source=source, base_type=base["type"],
        T_world_root=xyzrpy_to_matrix(base["pose"]), T_base_root=xyzrpy_to_matrix(base["mount"]),
        base_box=None if box is None else (box[0], box[1], box[2]), base_mass=base["mass"],
        base_range=base["range"], base_link=base["link"], arm_base_link=arm_base,
        arm_tip_link=arm_tip, arm_joints=arm_joints, tool_parent=tool_parent,
        T_parent_tool=xyzrpy_to_matrix(d["tool"]["offset"]), gripper_open=g_open,
        gripper_closed=g_closed, gripper=gripper, configurations=configurations,
        acm_configuration=(d["acm_configuration"] if d["acm_configuration"] in configurations
                           else "tuck"),
        parts=tuple(parts), disabled_collisions=disabled,
    )


def _arm(arm: dict[str, Any], srdf: Srdf | None, facts: UrdfFacts
         ) -> tuple[str, str, tuple[str, ...]]:
    """(base link, tip link, joints) of the arm chain."""
    base, tip = arm["base_link"], arm["tip_link"]
    where = "arm"
    if base is None or tip is None:
        if srdf is None:
            raise ParamError("arm", "give base_link and tip_link (or an SRDF with a chain group)")
        chains = {n: g for n, g in srdf.groups.items() if g.chain is not None}
        name = arm["group"]
        if name is None:
            if len(chains) != 1:
                raise ParamError("arm.group", f"the SRDF has {len(chains)} chain groups "
                                              f"({', '.join(chains) or 'none'}): name one")
            name = next(iter(chains))
        if name not in srdf.groups:
            raise ParamError("arm.group", f"the SRDF has no group {name!r} (groups: "
                                          f"{', '.join(srdf.groups)})")
        if srdf.groups[name].chain is None:
            raise ParamError("arm.group", f"SRDF group {name!r} is not a <chain>")
        base, tip = srdf.groups[name].chain  # type: ignore[misc]
        where = "srdf"
    try:
        joints = facts.chain(base, tip)
    except ValueError as exc:
        raise ParamError(where, f"arm {base!r} -> {tip!r}: {exc}") from None
    if not joints:
        raise ParamError(where, f"arm {base!r} -> {tip!r} has no movable joint")
    for j in joints:
        el = facts.joints[j]
        if el.get("type") not in ("revolute", "continuous", "prismatic"):
            raise ParamError(where, f"arm joint {j!r} is {el.get('type')}: only revolute, "
                                    f"continuous and prismatic joints can be planned")
        if el.find("mimic") is not None:
            raise ParamError(where, f"arm joint {j!r} is a mimic joint")
    return base, tip, joints


def _gripper(g: dict[str, Any], srdf: Srdf | None, facts: UrdfFacts,
             arm_joints: tuple[str, ...]) -> tuple[tuple[GripperJoint, ...], float, float]:
    """The gripper's joints with their maps from the drive, and the drive's open/closed."""
    where = "gripper.joints"
    given: dict[str, tuple[float, float]] = {}
    if g["joints"] is not None:
        for name, values in g["joints"].items():
            ok = isinstance(values, list) and len(values) == 2 and all(
                isinstance(v, int | float) and not isinstance(v, bool) for v in values)
            if not ok:
                raise ParamError(f"{where}.{name}", "expected [open, closed] (two numbers)")
            given[str(name)] = (float(values[0]), float(values[1]))
    elif srdf is not None and srdf.end_effectors:
        where = "srdf"
        group = srdf.end_effectors[0][2]
        joints = srdf.group_joints(group, facts.chain)
        states = [srdf.group_states.get((group, s)) for s in (g["open_state"], g["closed_state"])]
        for state, label in zip(states, ("open_state", "closed_state"), strict=True):
            if state is None:
                raise ParamError(f"gripper.{label}", f"the SRDF has no group_state "
                                                     f"{g[label]!r} of group {group!r}")
        for j in joints:
            if j in states[0] and j in states[1]:  # type: ignore[operator]
                given[j] = (states[0][j], states[1][j])  # type: ignore[index]
    if not given:
        raise ParamError("gripper", "give gripper.joints (joint: [open, closed]) or an SRDF "
                                    "end effector with open and closed states")
    for name in given:
        if name not in facts.joints:
            raise ParamError(f"{where}", f"gripper joint {name!r}: the URDF has no such joint")
        if not facts.movable(name) or name in arm_joints:
            raise ParamError(f"{where}", f"gripper joint {name!r} is fixed or an arm joint")
    names = list(given)
    drive = names[0]
    o0, c0 = given[drive]
    if o0 == c0:
        raise ParamError(where, f"drive joint {drive!r}: open and closed are equal")
    out = [GripperJoint(drive, 1.0, 0.0)]
    for name in names[1:]:
        o, c = given[name]
        a = (o - c) / (o0 - c0)
        out.append(GripperJoint(name, a, c - a * c0))
    for name, joint in facts.joints.items():  # the URDF's mimics of the drive follow it
        mimic = joint.find("mimic")
        if name not in given and mimic is not None and mimic.get("joint") == drive:
            out.append(GripperJoint(name, float(mimic.get("multiplier", "1")),
                                    float(mimic.get("offset", "0"))))
    for gj in out:
        lo, hi = facts.limits(gj.name)
        for v in (gj.a * o0 + gj.b, gj.a * c0 + gj.b):
            if not lo - 1e-9 <= v <= hi + 1e-9:
                raise ParamError(where, f"gripper joint {gj.name!r} = {v:.4g} is outside its "
                                        f"URDF limits [{lo:.4g}, {hi:.4g}]")
    return tuple(out), o0, c0


def _configurations(given: dict[str, Any], srdf: Srdf | None, group: str | None,
                    arm_joints: tuple[str, ...], facts: UrdfFacts,
                    ) -> dict[str, tuple[tuple[float, ...], ...]]:
    out: dict[str, tuple[tuple[float, ...], ...]] = {}
    if srdf is not None:
        for (g, name), values in srdf.group_states.items():
            if set(values) == set(arm_joints) and (group is None or g == group):
                out[name] = (tuple(values[j] for j in arm_joints),)
    limits = [facts.limits(j) for j in arm_joints]
    for name, value in given.items():
        where = f"configurations.{name}"
        configs = value if value and isinstance(value[0], list) else [value]
        parsed = []
        for q in configs:
            if not isinstance(q, list) or len(q) != len(arm_joints) or not all(
                    isinstance(v, int | float) and not isinstance(v, bool) for v in q):
                raise ParamError(where, f"expected {len(arm_joints)} numbers (the arm joints "
                                        f"{', '.join(arm_joints)}) or a list of such lists")
            parsed.append(tuple(float(v) for v in q))
        out[str(name)] = tuple(parsed)
    for name, configs in out.items():
        for q in configs:
            for j, v, (lo, hi) in zip(arm_joints, q, limits, strict=True):
                if not lo - 1e-9 <= v <= hi + 1e-9:
                    raise ParamError(f"configurations.{name}", f"{j} = {v:.4g} is outside its "
                                                               f"URDF limits [{lo:.4g}, {hi:.4g}]")
    if "tuck" not in out:
        raise ParamError("configurations", "name a `tuck` configuration (the start arm unless "
                                           "the scene gives robot.arm)")
    return out
