"""``hcsp import tamp2018``: a benchmark problem as an hcsp scene file.

:func:`import_problem` reads the XML scene (:mod:`.xml_scene`), the PDDL
domain and problem (repaired where they are not valid PDDL, :mod:`.pddl_text`;
the repaired copies are written beside the scene), matches the PDDL objects to
the XML objects (:mod:`.names`), moves apart objects the XML puts in one another
(:mod:`.overlaps`, reported like the PDDL repairs), places a robot (:mod:`.robot_choice`) and
writes the scene: mesh bodies with their grasps, placement regions and stable
placements; the PDDL action with one sub-hierarchy per operator
(:mod:`.hierarchy`). Paths in the scene are relative to its folder.

The benchmark's hand templates are for the PR2's gripper frame (x: approach,
fingers closing along y); hcsp's tool frame has z as the approach and y as
the closing direction, so ``T_obj_tool = T_obj_gc @ R`` with ``R`` mapping
tool z to gripper x (:data:`PR2_TO_TOOL`).
"""

from __future__ import annotations

import hashlib
import math
import os
from collections.abc import Mapping
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np

from hcsp.importers.tamp2018 import hierarchy as hier
from hcsp.importers.tamp2018.names import match_names
from hcsp.importers.tamp2018.overlaps import separate_overlaps
from hcsp.importers.tamp2018.pddl_text import repair
from hcsp.importers.tamp2018.robot_choice import Choice, Target, choose, robot_order
from hcsp.importers.tamp2018.xml_scene import XmlObject, XmlScene, read_scene

#: tool frame in the PR2 gripper frame: tool z = gripper x, tool y = gripper y
PR2_TO_TOOL = np.array([[0.0, 0.0, 1.0, 0.0], [0.0, 1.0, 0.0, 0.0],
                        [-1.0, 0.0, 0.0, 0.0], [0.0, 0.0, 0.0, 1.0]])
#: predicates with a geometric definition in the manipulation domain
GEOMETRIC = ("on", "on-surface", "clear", "holding", "arm-empty")
#: movable objects within this distance (m, horizontally) of a goal object or a goal
#: support are candidate blockers
BLOCKER_RADIUS_M = 0.15
#: contacts with movable objects shallower than this are not collisions (m): the V-HACD
#: pieces of the benchmark's ring-shaped discs bulge by up to ~2 mm
CONTACT_TOLERANCE_M = 0.003
#: a goal alternative (disjunct) is given up once one step of its plan has failed this
#: often without a success (the PDDL action's ``abandon_after``)
ABANDON_AFTER = 25


class ImportError_(ValueError):
    """One line: ``file: element: what``."""


@dataclass(frozen=True)
class Imported:
    """What :func:`import_problem` wrote and decided."""

    scene: Path
    robot: Choice
    changes: tuple[str, ...]
    objects: dict[str, str]


def _pose(T: np.ndarray) -> list[float]:
    """x y z qx qy qz qw of a 4x4 transform."""
    from hcsp.domains.manipulation.transforms import matrix_to_pose

    return [round(float(v), 6) for v in matrix_to_pose(T)]


def _rel(path: Path, start: Path) -> str:
    return os.path.relpath(path.resolve(), start.resolve())


def _is_convex(mesh_path: Path) -> bool:
    import trimesh

    mesh = trimesh.load(str(mesh_path), force="mesh")
    points, _ = trimesh.sample.sample_surface(mesh, 1000, seed=0)
    inside = trimesh.proximity.signed_distance(mesh.convex_hull, points)
    return bool(np.mean(inside > 3e-3) < 0.05)  # surface within 3 mm of its hull


def _body(obj: XmlObject, out_dir: Path, convex: bool) -> dict[str, Any]:
    body: dict[str, Any] = {"name": obj.name, "mesh": _rel(obj.geom, out_dir),
                            "pose": _pose(obj.T_world_obj), "movable": obj.movable}
    if obj.movable:
        body["collision"] = "hull" if convex else "fine_decomposition"
    else:  # a convex static mesh as its hull: a link wholly inside a thin slab given as
        # triangles touches no triangle, and pybullet would call it free
        body["collision"] = "hull" if convex else "mesh"
    if obj.grasps:
        body["grasps"] = [{"pose": _pose(g.T_obj_hand @ PR2_TO_TOOL),
                           "axis": [float(v) for v in g.axis]} for g in obj.grasps]
    if obj.region is not None:
        body["region"] = {"min": [float(v) for v in obj.region[0]],
                          "max": [float(v) for v in obj.region[1]]}
    if obj.placements:
        places = []
        for p in obj.placements:
            T = np.eye(4)
            T[:3, :3] = p.R
            T[2, 3] = p.distance
            places.append({"pose": _pose(T), "axis": [float(v) for v in p.axis]})
        body["placements"] = places
    return body


def _lift(scene: XmlScene) -> float:
    """How high a held object comes down onto its place from (m): 2 cm above the tallest
    thing that sticks up through a point placement region (a peg, a disc's handle), at
    least 3 cm."""
    import trimesh

    tallest = 0.0
    for obj in scene.objects.values():
        if obj.region is None or not np.allclose(obj.region[0][:2], obj.region[1][:2]):
            continue
        top = float(trimesh.load(str(obj.geom), force="mesh").bounds[1][2])
        tallest = max(tallest, top - float(obj.region[1][2]))
    return round(max(0.03, tallest + 0.02), 3)


def _aside_surface(scene: XmlScene, name: str) -> str | None:
    """Where to set ``name`` aside: the first static object under it at the start
    (through the attachment chain) whose placement region has room, i.e. an area
    (non-monotonic's sticks stand on target plates whose region is a point: they are
    set aside on the table under the plate)."""
    under = {o: s.name for s in scene.objects.values() for o in s.attachments}
    seen = set()
    while name in under and name not in seen:
        seen.add(name)
        name = under[name]
        obj = scene.objects[name]
        if not obj.movable and obj.region is not None and not _is_point(obj):
            return name
    return None


def _is_point(obj: XmlObject) -> bool:
    """Is ``obj``'s placement region a single point horizontally (a target plate)?"""
    return obj.region is not None and not np.all((obj.region[1] - obj.region[0])[:2] > 0.0)


def _targets(scene: XmlScene, goal_supports: set[str]) -> list[Target]:
    from hcsp.domains.manipulation.affordances import axis_rotation

    targets = []
    turns = np.linspace(-math.pi, math.pi, 12, endpoint=False)
    grasping = None
    for obj in scene.objects.values():
        if not obj.movable or not obj.grasps:
            continue
        grasping = grasping or obj
        poses = tuple(obj.T_world_obj @ axis_rotation(g.axis, a) @ g.T_obj_hand @ PR2_TO_TOOL
                      for g in obj.grasps for a in turns)
        targets.append(Target(f"grasp {obj.name}", poses))
    for name in sorted(goal_supports):
        sup = scene.objects[name]
        if sup.region is None or grasping is None:
            continue
        point = np.eye(4)
        point[:3, 3] = (sup.region[0] + sup.region[1]) / 2
        g = grasping.grasps[0]
        poses = tuple(sup.T_world_obj @ point @ axis_rotation(g.axis, a) @ g.T_obj_hand
                      @ PR2_TO_TOOL for a in turns)
        targets.append(Target(f"place on {name}", poses))
    return targets


def _goal_atoms(formula: Any) -> list[tuple[str, tuple[str, ...]]]:
    if formula.op == "atom":
        return [formula.atom]
    return [a for f in formula.args for a in _goal_atoms(f)]


def import_problem(xml: Path, problem: Path, *, out: Path, domain: Path | None = None,
                   robot: str | None = None, base_pose: list[float] | None = None,
                   names: Mapping[str, str] | None = None, seed: int = 0) -> Imported:
    """Write the scene of one benchmark instance to ``out`` (module docstring).

    Raises:
        ImportError_, XmlSceneError, PDDLTextError, PDDLError, NameError_,
        MappingError: one line naming the file and element.
    """
    from hcsp.domains.symbolic.planner import PDDLText, read_task

    scene = read_scene(xml)
    convex: dict[str, bool] = {}
    for obj in scene.objects.values():
        if not obj.geom.is_file():
            raise ImportError_(f"{obj.geom}: obj[{obj.name}]/geom: mesh file not found")
        try:
            convex[obj.name] = _is_convex(obj.geom)
        except Exception as exc:  # trimesh's own errors: any malformed file
            raise ImportError_(f"{obj.geom}: obj[{obj.name}]/geom: cannot read the mesh: "
                               f"{exc}") from None
    domain = domain or _default_domain(problem)
    texts = {}
    for p in (domain, problem):
        try:
            texts[p] = p.read_text(encoding="utf-8")
        except OSError as exc:
            raise ImportError_(f"{p}: file: cannot read: {exc.strerror or exc}") from None
    fixed = repair(texts[domain], domain, texts[problem], problem)
    out_dir = out.resolve().parent
    out_dir.mkdir(parents=True, exist_ok=True)
    dom_out = out.with_name(out.stem + ".domain.pddl")
    prob_out = out.with_name(out.stem + ".problem.pddl")
    header = "".join(f"; repaired: {c}\n" for c in fixed.changes)
    dom_out.write_text(f"; {domain.name}, as imported by hcsp\n{header}{fixed.domain}",
                       encoding="utf-8")
    prob_out.write_text(f"; {problem.name}, as imported by hcsp\n{header}{fixed.problem}",
                        encoding="utf-8")
    task = read_task(PDDLText(fixed.domain, str(domain)), PDDLText(fixed.problem, str(problem)))
    objects = match_names(task.objects, scene.objects, explicit=names)
    static = []
    effected = {p for effects in task.effects.values() for p, _, _ in effects}
    for sig in task.predicates:
        if sig.name in GEOMETRIC:
            continue
        if sig.name in effected or not any(a[0] == sig.name for a in task.init):
            raise ImportError_(f"{domain}: (:predicates ({sig.name} ...)): the predicate has "
                               f"no geometric definition and is not fixed by the problem's "
                               f":init")
        static.append(sig.name)
    #: (object, support) body names of the goal's on / on-surface atoms
    goal_pairs = [(objects[a[1][0]], objects[a[1][1]]) for a in _goal_atoms(task.goal)
                  if a[0] in hier.SUPPORT_PREDICATES]
    goal_objects = {o for o, _ in goal_pairs}
    goal_supports = {s for _, s in goal_pairs}
    changes = (*fixed.changes, *separate_overlaps(scene, goal_objects, xml))
    if not scene.robots:
        raise ImportError_(f"{xml}: robots: no <robot>: give --base-pose")
    T_base = scene.robots[0].T_world_base.copy()
    if base_pose is not None:
        from hcsp.domains.manipulation.transforms import xyzrpy_to_matrix

        T_base = xyzrpy_to_matrix(list(base_pose) + [0.0] * (6 - len(base_pose))) \
            if len(base_pose) == 6 else _se2(base_pose)
    approaches = [(o.T_world_obj[:3, :3] @ g.T_obj_hand[:3, 0]) for o in scene.objects.values()
                  if o.movable for g in o.grasps]  # the PR2 hand approaches along its x
    choice = choose(_targets(scene, goal_supports), T_base, robot=robot,
                    order=robot_order(approaches), seed=seed)
    model = _robot_model(choice.robot)
    drive_min, drive_max = hier.drive_range(choice.reach, float(model.T_base_arm[0, 3]))
    motions = hier.Motions(gripper_open=model.gripper_open, gripper_closed=model.gripper_closed,
                           planar=not choice.fixed, lift=_lift(scene),
                           drive_min=drive_min, drive_max=drive_max,
                           carry="carry" if "carry" in model.configurations else "tuck")
    blockers: dict[str, str] = {}
    #: (goal object, goal place) still to be filled where the place is a point (a target
    #: plate): whatever stands there is a blocker of that object's place
    places: list[tuple[str, str]] = []
    geometric_blocking = "clear" not in {s.name for s in task.predicates}
    if geometric_blocking:
        at_goal = _at_goal(scene, goal_pairs)
        points = sorted({s for _, s in goal_pairs if _is_point(scene.objects[s])})
        places = [(o, s) for o, s in goal_pairs if o not in at_goal and s in points]
        motions = replace(motions, keep_free=(*points, *sorted(goal_objects - at_goal)))

        def close(o: Any, names: set[str]) -> bool:
            return any(np.linalg.norm(o.T_world_obj[:2, 3] - scene.objects[n].T_world_obj[:2, 3])
                       <= BLOCKER_RADIUS_M for n in names)

        for o in scene.objects.values():
            if not o.movable or o.name in goal_objects - at_goal:
                continue
            if close(o, goal_objects | goal_supports):
                support = _aside_surface(scene, o.name)
                if support is not None:
                    blockers[o.name] = support
    operators = {}
    commit_after: list[str] = []
    for sig in task.operators:
        try:
            steps = hier.operator_steps(sig.name, task.effects.get(sig.name, ()))
        except hier.MappingError as exc:
            raise ImportError_(f"{domain}: (:action {sig.name}): {exc}") from None
        operators[sig.name] = hier.operator_template(motions, sig.name, steps, blockers=blockers,
                                                     places=places)
        if geometric_blocking and hier.ends_with_place(steps):
            commit_after.append(sig.name)
    def scene_data(T_mount: np.ndarray, reason: str) -> dict[str, Any]:
        return _scene_data(out, xml, problem, choice.robot, choice.fixed, T_mount, reason,
                           objects, changes, blockers, scene, out_dir, dom_out, prob_out, static,
                           operators, convex, commit_after)

    if choice.fixed and len(choice.mounts) > 1:
        choice = _clear_mount(choice, _targets(scene, goal_supports), out, scene_data)
    _write(out, scene_data(choice.T_world_mount, choice.reason))
    return Imported(out, choice, changes, objects)


def _clear_mount(choice: Choice, targets: list[Target], out: Path, scene_data: Any) -> Choice:
    """Among up to 4 of the mounts IK reaches everything from (evenly spread), the one from
    which most targets have a collision-free IK solution in the imported world (ties: the
    middle)."""
    import dataclasses

    from hcsp.scene import load_scene

    mounts = list(choice.mounts)
    picks = sorted({round(i * (len(mounts) - 1) / 3) for i in range(4)})
    scores = []
    for i in picks:
        _write(out, scene_data(mounts[i], choice.reason))
        loaded = load_scene(str(out))
        try:
            rng = np.random.default_rng(0)
            start = loaded.start_state
            scores.append(sum(
                any(loaded.world.tool_pose_problem(start, T, rng, restarts=3) is None
                    for T in t.poses[::3]) for t in targets))
        finally:
            loaded.world.close()
    middle = (len(mounts) - 1) / 2
    best = max(range(len(picks)), key=lambda k: (scores[k], -abs(picks[k] - middle)))
    T = mounts[picks[best]]
    return dataclasses.replace(choice, T_world_mount=T, reason=(
        f"{choice.robot} fixed at the benchmark's base x, y, heading, mounted at z = "
        f"{T[2, 3]:.2f} m: of the mounts from {mounts[0][2, 3]:.2f} to {mounts[-1][2, 3]:.2f} m "
        f"that IK reaches every target from, the one with the most collision-free "
        f"({scores[best]} of {len(targets)})"))


def _scene_data(out: Path, xml: Path, problem: Path, robot: str, fixed_base: bool,
                T_mount: np.ndarray, reason: str, objects: Mapping[str, str],
                changes: tuple[str, ...],
                blockers: Mapping[str, str], scene: XmlScene, out_dir: Path, dom_out: Path,
                prob_out: Path, static: list[str], operators: Mapping[str, Any],
                convex: Mapping[str, bool], commit_after: list[str]) -> dict[str, Any]:
    yaw = math.atan2(T_mount[1, 0], T_mount[0, 0])
    m = T_mount[:3, 3]
    robot_params: dict[str, Any] = {"model": robot}
    if fixed_base:
        robot_params = {"description": _fixed_description(robot, T_mount)}
    else:
        robot_params["base"] = [round(float(m[0]), 4), round(float(m[1]), 4), round(yaw, 6)]
    return {
        "name": out.stem,
        "description": f"tamp-2018 {problem.stem} on {xml.name}, imported by hcsp import "
                       f"tamp2018. Robot: {reason}.",
        "source": {"format": "tamp2018", "scene": _rel(xml, out_dir),
                   "problem": _rel(problem, out_dir), "objects": dict(sorted(objects.items())),
                   "repairs": list(changes), "robot": reason,
                   "blockers": sorted(blockers)},
        "domain": {"type": "manipulation", "params": {
            "robot": robot_params,
            "bodies": [_body(o, out_dir, convex[o.name]) for o in scene.objects.values()],
            "object_contact_tolerance": CONTACT_TOLERANCE_M,
            "motion": {"planner": "rrtconnect", "max_checks": 20000, "time_limit": 5.0,
                       "simplify": True, "resolution": 0.02, "max_step": 0.05},
        }},
        "hierarchy": {"type": "pddl", "name": problem.stem, "params": {
            "domain": dom_out.name, "problem": prob_out.name,
            "objects": {k: v for k, v in sorted(objects.items())},
            "static_predicates": " ".join(static), "rounds": 3,
            "abandon_after": ABANDON_AFTER, "commit_after": " ".join(commit_after),
            "operators": operators}},
        "defaults": {"strategy": "mcts", "seed": 0, "budget": 100000, "time_limit": 300},
    }


def _at_goal(scene: XmlScene, goal_pairs: list[tuple[str, str]]) -> set[str]:
    """Goal objects whose goal support is already the one under them at the start."""
    under = {o: s.name for s in scene.objects.values() for o in s.attachments}
    return {o for o, s in goal_pairs if under.get(o) == s}


def _se2(v: list[float]) -> np.ndarray:
    T = np.eye(4)
    c, s = math.cos(v[2] if len(v) > 2 else 0.0), math.sin(v[2] if len(v) > 2 else 0.0)
    T[:2, :2] = [[c, -s], [s, c]]
    T[:2, 3] = v[:2]
    return T


def _default_domain(problem: Path) -> Path:
    """The family's domain file beside the problem: the one ``.pddl`` without ``_pb``."""
    found = sorted(p for p in problem.parent.glob("*.pddl") if "_pb" not in p.stem)
    if len(found) != 1:
        raise ImportError_(f"{problem}: domain: {len(found)} domain files beside the problem "
                           f"({', '.join(p.name for p in found) or 'none'}): give --domain")
    return found[0]


def _robot_model(name: str):
    from hcsp.domains.manipulation.robot import load_robot

    return load_robot(name)


def _fixed_description(name: str, T_world_mount: np.ndarray) -> dict[str, Any]:
    """The shipped description of ``name`` with a fixed base at ``T_world_mount``."""
    import yaml

    from hcsp.domains.manipulation.assets import REPO_ROOT
    from hcsp.domains.manipulation.transforms import matrix_to_xyzrpy

    folder = REPO_ROOT / "assets" / "robots"
    desc = yaml.safe_load((folder / f"{name}.yaml").read_text(encoding="utf-8"))
    desc["base"] = {"type": "fixed",
                    "pose": [round(float(v), 6) for v in matrix_to_xyzrpy(T_world_mount)]}
    for part in desc.get("attach", []):
        if not (":" in part["urdf"] or os.path.isabs(part["urdf"])):
            part["urdf"] = str((folder / part["urdf"]).relative_to(REPO_ROOT))
    # the composed URDF is cached under this name: one file per mount, or scenes imported
    # with other mounts would overwrite each other's robot
    tag = hashlib.sha256(np.round(T_world_mount, 6).tobytes()).hexdigest()[:8]
    desc["name"] = f"{desc.get('name', name)}_fixed_{tag}"
    return desc


def _write(out: Path, data: dict[str, Any]) -> None:
    import yaml

    head = ("# Imported from the tamp-2018 benchmark by `hcsp import tamp2018`; plan it with\n"
            f"#     hcsp plan {out.name}\n")
    out.write_text(head + yaml.safe_dump(data, sort_keys=False, width=100), encoding="utf-8")
