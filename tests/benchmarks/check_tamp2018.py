"""An independent check of a ``hcsp plan --json`` solution of a 2018 TAMP benchmark problem.

Run as ``python check_tamp2018.py SOLUTION.json SCENE.yaml``. It imports nothing of
hcsp: the replay is ``tests/domains/manipulation/replay_solution.py`` (loaded by path),
the benchmark XML and the PDDL problem are read here, from the files the scene's
``source`` record names (``scene``, ``problem``: relative to the scene file's folder
or absolute; ``objects``: PDDL object name -> body name = XML ``obj`` name). Prints one
JSON line of findings (:func:`check`); exit 0 when the solution passes, 1 when it does
not, 2 when an input cannot be read.

Collisions: the replay's rules, except that a contact with a movable body counts only
when it penetrates more than 3 mm (the movable meshes are convex decompositions that
bulge by up to ~2 mm), and two free (not held) movable objects may touch when one rests
on the other: the contact normal is within 30 degrees of vertical (Hanoi discs on discs,
blocks on blocks). Every other contact counts as the replay says (1 mm).

Scene: every XML object must be a body of the solution, its initial pose (static: the
world's; movable: the first waypoint's) the XML pose moved by one common rigid transform
(a static object's, the one most objects agree with) within 1 cm and 0.02 rad, else it is
listed in ``scene_mismatches`` (the ``sssp`` boxes are in the XML's object frames).

A mismatch the scene declares as a repair (its ``source.repairs`` has a line with
``obj[NAME]/pose: overlapped OTHER``: the XML puts the two in one another) is accepted
and listed in ``scene_repairs`` when the claim holds: NAME and OTHER (the solution's own
shapes) interpenetrate by more than 5 mm at their XML poses, and NAME starts at most
:data:`REPAIR_MAX_M` from its XML pose, turned no more than 0.02 rad.

Goal atoms, decided in the final geometry (the last waypoint's object poses, the static
bodies' world poses): ``on-surface(a, s)`` and ``on(a, b)``: ``a`` is not held, its
frame origin (the meshes' bottom centre) in ``b``'s frame lies in ``b``'s ``sssp`` box
widened by 10 mm in x and y and 8 mm in z (the benchmark puts some
objects 5 mm off their region) (no ``sssp``: false), and ``a``'s z axis is
within 0.1 rad of world z; ``clear(x)``: no movable object is on ``x``; ``holding(x)``:
``x`` is attached; ``arm-empty``: nothing is attached; any other predicate (``smaller``)
is true when the problem's ``:init`` has it (atoms naming undeclared objects ignored).
Passes when there are no collisions, no limit violations, no (undeclared) scene mismatches
and the goal (``and``/``or``/``not`` of atoms) holds.
"""

from __future__ import annotations

import importlib.util
import json
import math
import os
import sys
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pybullet as pb
import yaml

REPLAY_PATH = Path(__file__).resolve().parents[1] / "domains/manipulation/replay_solution.py"
MOVABLE_PENETRATION_M = 3e-3
#: a declared repair may move an object this far from its XML pose (m)
REPAIR_MAX_M = 0.3
#: a declared overlap is real when the two XML poses interpenetrate deeper than this (m)
OVERLAP_M = 5e-3
RESTING_COS = math.cos(math.radians(30))
WIDEN_XY_M, WIDEN_Z_M = 0.010, 0.008
TILT_RAD = 0.1
SCENE_POS_M, SCENE_ROT_RAD = 0.01, 0.02
GEOMETRIC = ("on-surface", "on", "clear", "holding", "arm-empty")


def _replay_module():
    spec = importlib.util.spec_from_file_location("_tamp2018_replay", REPLAY_PATH)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


# --- PDDL ---------------------------------------------------------------------------------

def read_sexpr(text: str) -> list:
    """The s-expressions of ``text`` (``;`` comments dropped, lower case) as nested lists;
    forms still open at the end are closed (problems 2-4 lack the last ``)`` of ``define``)."""
    text = "\n".join(line.split(";", 1)[0] for line in text.splitlines()).lower()
    stack: list[list] = [[]]
    for token in text.replace("(", " ( ").replace(")", " ) ").split():
        if token == "(":
            stack.append([])
        elif token == ")":
            if len(stack) == 1:
                raise ValueError("unbalanced ')'")
            stack[-2].append(stack.pop())
        else:
            stack[-1].append(token)
    while len(stack) > 1:
        stack[-2].append(stack.pop())
    return stack[0]


def _atom_text(atom: tuple) -> str:
    return "(" + " ".join(atom) + ")"


def read_problem(path: Path | str) -> dict:
    """A PDDL problem: ``objects`` (declared names), ``init`` (a set of atom tuples naming
    declared objects only), ``ignored_init`` (the others, as text) and ``goal`` (nested lists)."""
    forms = read_sexpr(Path(path).read_text())
    if len(forms) != 1 or forms[0][:1] != ["define"]:
        raise ValueError(f"{path}: not one (define ...)")
    sections = {f[0]: f[1:] for f in forms[0][1:] if isinstance(f, list) and f
                and isinstance(f[0], str) and f[0].startswith(":")}
    if ":goal" not in sections or len(sections[":goal"]) != 1:
        raise ValueError(f"{path}: no single :goal")
    declared, words = [], sections.get(":objects", [])
    for i, word in enumerate(words):
        if not isinstance(word, str):
            raise ValueError(f"{path}: :objects holds {word!r}")
        if word != "-" and (i == 0 or words[i - 1] != "-"):
            declared.append(word)
    init, ignored = set(), []
    for atom in sections.get(":init", []):
        if not isinstance(atom, list) or not all(isinstance(w, str) for w in atom):
            raise ValueError(f"{path}: :init holds {atom!r}")
        (init.add if all(a in declared for a in atom[1:]) else ignored.append)(tuple(atom))
    goal = sections[":goal"][0]
    goal_atoms(goal)  # checks its form
    return {"objects": declared, "init": init, "ignored_init": [_atom_text(a) for a in ignored],
            "goal": goal}


def goal_atoms(goal: list) -> list[tuple]:
    """The atoms of a goal (``and``/``or``/``not`` of atoms), in order, once each."""
    if not isinstance(goal, list) or not goal or not isinstance(goal[0], str):
        raise ValueError(f"not a goal: {goal!r}")
    if goal[0] in ("and", "or", "not"):
        if goal[0] == "not" and len(goal) != 2:
            raise ValueError(f"not takes one argument: {goal!r}")
        return list(dict.fromkeys(a for g in goal[1:] for a in goal_atoms(g)))
    if not all(isinstance(w, str) for w in goal):
        raise ValueError(f"not an atom: {goal!r}")
    return [tuple(goal)]


def goal_value(goal: list, truth: dict[tuple, bool]) -> bool:
    """The goal's value given each atom's."""
    if goal[0] == "and":
        return all(goal_value(g, truth) for g in goal[1:])
    if goal[0] == "or":
        return any(goal_value(g, truth) for g in goal[1:])
    if goal[0] == "not":
        return not goal_value(goal[1], truth)
    return truth[tuple(goal)]


# --- XML and geometry ---------------------------------------------------------------------

def read_xml(path: Path | str) -> dict[str, dict]:
    """Objects by name: ``pose`` (4 x 4 world transform), ``movable`` and ``sssp``
    (``(lo, hi)`` 3-vectors in the object's frame, or None)."""
    out = {}
    for el in ET.parse(path).getroot().iterfind("objects/obj"):
        name = (el.findtext("name") or "").strip()
        values = [float(v) for v in (el.findtext("pose") or "").split()]
        if not name or len(values) != 12 or name in out:
            raise ValueError(f"{path}: obj {name!r}: no name, a second one or not 12 pose numbers")
        pose = np.eye(4)
        pose[:3] = np.reshape(values, (3, 4))
        box = el.find("sssp")
        sssp = None if box is None else tuple(
            np.array([float(box.findtext(f"{axis}{bound}")) for axis in "xyz"])
            for bound in ("min", "max"))
        out[name] = {"pose": pose, "sssp": sssp,
                     "movable": (el.findtext("moveable") or "").strip().lower() == "true"}
    if not out:
        raise ValueError(f"{path}: no objects")
    return out


def pose_matrix(pose: list[float]) -> np.ndarray:
    """``[x, y, z, qx, qy, qz, qw]`` as a 4 x 4 transform."""
    x, y, z, w = np.asarray(pose[3:7], dtype=float) / np.linalg.norm(pose[3:7])
    T = np.eye(4)
    T[:3, :3] = [[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                 [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                 [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]]
    T[:3, 3] = pose[:3]
    return T


def _angle(R: np.ndarray) -> float:
    return math.acos(max(-1.0, min(1.0, (np.trace(R) - 1) / 2)))


def rests_on(a: str, b: str, poses: dict[str, np.ndarray], held: set[str], xml: dict) -> bool:
    """``a`` free, upright and with its origin in ``b``'s widened ``sssp`` box."""
    if a in held or a == b or xml[b]["sssp"] is None:
        return False
    if math.acos(max(-1.0, min(1.0, poses[a][2, 2]))) > TILT_RAD:
        return False
    p = np.linalg.solve(poses[b], np.append(poses[a][:3, 3], 1.0))[:3]
    lo, hi = xml[b]["sssp"]
    widen = np.array([WIDEN_XY_M, WIDEN_XY_M, WIDEN_Z_M]) + 1e-9
    return bool(np.all(p >= lo - widen) and np.all(p <= hi + widen))


def atom_holds(atom: tuple, poses: dict[str, np.ndarray], held: set[str], xml: dict,
               names: dict[str, str], init: set[tuple]) -> bool:
    """One goal atom in the geometry ``poses`` (body name -> 4 x 4) with ``held`` attached;
    ``names``: PDDL object -> body name."""
    pred, args = atom[0], [names.get(a, a) for a in atom[1:]]
    if pred not in GEOMETRIC:
        return atom in init
    if any(a not in xml for a in args):
        raise ValueError(f"{_atom_text(atom)}: {args} are not all objects of the XML")
    if any(a not in poses for a in args):
        return False  # a body missing from the solution (a scene mismatch)
    if pred in ("on-surface", "on") and len(args) == 2:
        return rests_on(args[0], args[1], poses, held, xml)
    if pred == "clear" and len(args) == 1:
        return not any(rests_on(o, args[0], poses, held, xml) for o in poses if xml[o]["movable"])
    if pred == "holding" and len(args) == 1:
        return args[0] in held
    if pred == "arm-empty" and not args:
        return not held
    raise ValueError(f"{_atom_text(atom)}: wrong number of arguments")


# --- the check ----------------------------------------------------------------------------

def _ignore(movable: set[str]):
    def ignore(c: tuple, na: str, nb: str, held: set[str]) -> bool:
        if (na in movable or nb in movable) and c[8] > -MOVABLE_PENETRATION_M:
            return True
        free = {na, nb} <= movable and not {na, nb} & held
        return free and abs(c[7][2]) >= RESTING_COS
    return ignore


def _scene_mismatches(xml: dict, initial: dict[str, np.ndarray]) -> tuple[list[str], dict]:
    missing = [f"{n}: in the XML, not in the solution" for n in xml if n not in initial]
    best: tuple[list[str], dict] = (["no static XML object in the solution"], {})
    for ref in (n for n in xml if not xml[n]["movable"] and n in initial):
        offset, out = initial[ref] @ np.linalg.inv(xml[ref]["pose"]), []
        for n in (n for n in xml if n in initial):
            want = offset @ xml[n]["pose"]
            d = float(np.linalg.norm(initial[n][:3, 3] - want[:3, 3]))
            a = _angle(want[:3, :3].T @ initial[n][:3, :3])
            if d > SCENE_POS_M or a > SCENE_ROT_RAD:
                out.append(f"{n}: initial pose {d:.4f} m, {a:.4f} rad from the XML's")
        if not best[1] or len(out) < len(best[0]):
            best = out, {"xyz": offset[:3, 3].round(6).tolist(),
                         "angle_rad": round(_angle(offset[:3, :3]), 6)}
    return missing + best[0], best[1]


def _declared_repairs(mismatches: list[str], repairs: list[str], xml: dict,
                      initial: dict[str, np.ndarray], offset: dict, world: list[dict],
                      ) -> tuple[list[str], list[str]]:
    """``(mismatches left, repairs accepted)``: a mismatch of object NAME is accepted when
    ``repairs`` declares ``obj[NAME]/pose: overlapped OTHER`` and the claim holds (module
    docstring)."""
    bodies = {b["name"]: b for b in world}
    left, accepted = [], []
    for line in mismatches:
        name = line.split(":", 1)[0]
        claim = next((r for r in repairs if f"obj[{name}]/pose: overlapped " in r), None)
        if claim is None or not offset or name not in bodies:
            left.append(line)
            continue
        other = claim.split(f"obj[{name}]/pose: overlapped ", 1)[1].split()[0]
        T_offset = np.eye(4)
        T_offset[:3, 3] = offset["xyz"]
        xml_pose = {n: T_offset @ xml[n]["pose"] for n in (name, other) if n in xml}
        if len(xml_pose) < 2 or other not in bodies or offset["angle_rad"] > SCENE_ROT_RAD:
            left.append(line)
            continue
        moved = float(np.linalg.norm(initial[name][:3, 3] - xml_pose[name][:3, 3]))
        turned = _angle(xml_pose[name][:3, :3].T @ initial[name][:3, :3])
        depth = _replay_module().penetration(bodies[name], bodies[other],
                                             _pose_list(xml_pose[name]),
                                             _pose_list(xml_pose[other]))
        if depth > OVERLAP_M and moved <= REPAIR_MAX_M and turned <= SCENE_ROT_RAD:
            accepted.append(f"{name}: moved {moved:.3f} m from its XML pose, where it "
                            f"overlaps {other} by {depth * 1000:.0f} mm (declared)")
        else:
            left.append(line)
    return left, accepted


def _pose_list(T: np.ndarray) -> list[float]:
    """A 4 x 4 transform as ``[x, y, z, qx, qy, qz, qw]``."""
    R = T[:3, :3]
    w = math.sqrt(max(0.0, 1 + R[0, 0] + R[1, 1] + R[2, 2])) / 2
    if w > 1e-6:
        q = [(R[2, 1] - R[1, 2]) / (4 * w), (R[0, 2] - R[2, 0]) / (4 * w),
             (R[1, 0] - R[0, 1]) / (4 * w), w]
    else:  # a half turn: the axis from the largest diagonal entry
        i = int(np.argmax(np.diag(R)))
        axis = np.zeros(3)
        axis[i] = math.sqrt(max(0.0, (R[i, i] + 1) / 2))
        for j in range(3):
            if j != i:
                axis[j] = R[i, j] / (2 * axis[i])
        q = [*axis.tolist(), 0.0]
    return [*T[:3, 3].tolist(), *q]


def check(solution_path: Path | str, scene_path: Path | str) -> dict:
    """Replay ``solution_path`` and decide the goal of the benchmark problem ``scene_path``
    imports. Keys: ``passed``, ``goal`` (its text), ``goal_holds``, ``atoms`` (atom text ->
    bool), ``held`` (objects attached at the end), ``collisions``, ``limit_violations``,
    ``scene_mismatches``, ``scene_repairs``, ``scene_offset``, ``ignored_init``, ``waypoints``,
    ``max_step``,
    ``shape_mismatches`` and ``final`` (object -> ``[x, y, z, qx, qy, qz, qw]``)."""
    scene_path = Path(scene_path)
    source = yaml.safe_load(scene_path.read_text())["source"]
    repairs = [str(r) for r in source.get("repairs") or []]
    if source.get("format") != "tamp2018":
        raise ValueError(f"{scene_path}: source.format is not tamp2018")
    xml = read_xml(scene_path.parent / source["scene"])
    problem = read_problem(scene_path.parent / source["problem"])
    names = {str(k).lower(): str(v) for k, v in (source.get("objects") or {}).items()}
    sol = json.loads(Path(solution_path).read_text())["solution"]
    movable = {b["name"] for b in sol["world"] if b["movable"]}
    report = _replay_module().main(str(solution_path), ignore=_ignore(movable))
    first, last = sol["waypoints"][0], sol["waypoints"][-1]
    initial = {b["name"]: pose_matrix(first["objects"].get(b["name"], b["pose"]))
               for b in sol["world"]}
    final = {b["name"]: last["objects"].get(b["name"], b["pose"]) for b in sol["world"]}
    poses = {n: pose_matrix(p) for n, p in final.items()}
    held = {n for n, link in last["attached"].items() if link}
    truth = {a: atom_holds(a, poses, held, xml, names, problem["init"])
             for a in goal_atoms(problem["goal"])}
    holds = goal_value(problem["goal"], truth)
    mismatches, offset = _scene_mismatches(xml, initial)
    mismatches, repaired = _declared_repairs(mismatches, repairs, xml, initial, offset,
                                             sol["world"])
    passed = holds and not (report["collisions"] or report["limit_violations"] or mismatches)
    return {
        "passed": bool(passed),
        "goal": _sexpr_text(problem["goal"]),
        "goal_holds": bool(holds),
        "atoms": {_atom_text(a): bool(v) for a, v in truth.items()},
        "held": sorted(held),
        "collisions": report["collisions"],
        "limit_violations": report["limit_violations"],
        "scene_mismatches": mismatches,
        "scene_repairs": repaired,
        "scene_offset": offset,
        "ignored_init": problem["ignored_init"],
        "waypoints": report["waypoints"],
        "max_step": report["max_step"],
        "shape_mismatches": report["shape_mismatches"],
        "final": {n: final[n] for n in sorted(movable)},
    }


def _sexpr_text(e: list | str) -> str:
    return e if isinstance(e, str) else "(" + " ".join(_sexpr_text(x) for x in e) + ")"


def main(argv: list[str]) -> int:
    if len(argv) != 2:
        print(json.dumps({"error": "usage: check_tamp2018.py SOLUTION.json SCENE.yaml"}))
        return 2
    sys.stdout.flush()
    saved = os.dup(1)
    os.dup2(2, 1)  # pybullet's C code prints its warnings on fd 1: send them to stderr
    try:
        result = check(argv[0], argv[1])
    except (OSError, ValueError, KeyError, TypeError, IndexError, AttributeError,
            yaml.YAMLError, ET.ParseError, pb.error) as exc:
        result = {"error": f"{type(exc).__name__}: {exc}"}
    finally:
        os.dup2(saved, 1)
        os.close(saved)
    print(json.dumps(result))
    return 2 if "error" in result else 0 if result["passed"] else 1


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
