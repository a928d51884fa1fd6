"""An independent check that a ``hcsp plan --json`` solution ends with goal atoms true.

Run as ``python check_goal_atoms.py RESULT.json 'On(A,T)' 'NextTo(C,A)' ...``
(``--at K`` first: decide them at waypoint ``K`` instead of the last).
It imports nothing of hcsp: the collision replay is :mod:`replay_solution`
(beside this file), and the atoms are decided here with this file's own
geometry, from the final waypoint's object poses, the movable blocks' URDF
collision boxes and the static bodies' pybullet bounding boxes. Prints one
JSON line: the replay's findings plus ``{"atoms": {"On(A,T)": true, ...},
"all_hold": bool}``.

Definitions (deliberately written apart from ``hcsp.domains.manipulation.predicates``):

* ``On(a, s)``: ``a`` is free (not attached) and upright (tilt < 0.1 rad);
  its collision box's bottom face is within 5 mm of ``s``'s top; its centre
  lies over ``s``'s top: a static body's top is its bounding box's top face
  less pybullet's 1 mm margin (``table.urdf``'s slab is at 0.625 m), a
  block's top is its box's top face and its footprint the box in its frame.
* ``NextTo(a, b)``: ``a`` and ``b`` are both ``On`` one support and their
  centres are at most 0.15 m (three 5 cm block widths) apart horizontally.
"""

from __future__ import annotations

import json
import math
import re
import sys
import xml.etree.ElementTree as ET
from pathlib import Path

from replay_solution import _path
from replay_solution import main as replay

ON_GAP_M = 0.005
TILT_RAD = 0.1
NEXT_TO_M = 0.15
AABB_MARGIN_M = 0.001


def _box(urdf: str) -> tuple[list[float], list[float]]:
    """Size and centre (in the link frame) of the first collision box of a URDF."""
    for coll in ET.parse(urdf).getroot().iter("collision"):
        box = coll.find("geometry/box")
        if box is not None:
            origin = coll.find("origin")
            xyz = [0.0, 0.0, 0.0] if origin is None else [
                float(v) for v in origin.get("xyz", "0 0 0").split()]
            return [float(v) for v in box.get("size").split()], xyz
    raise ValueError(f"{urdf}: no collision box")


def _rot(q: list[float]) -> list[list[float]]:
    x, y, z, w = q
    n = math.sqrt(x * x + y * y + z * z + w * w)
    x, y, z, w = x / n, y / n, z / n, w / n
    return [
        [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
        [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
        [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
    ]


def _to_world(pose: list[float], local: list[float]) -> list[float]:
    R = _rot(pose[3:])
    return [pose[i] + sum(R[i][j] * local[j] for j in range(3)) for i in range(3)]


def _to_local(pose: list[float], point: list[float]) -> list[float]:
    R = _rot(pose[3:])
    d = [point[i] - pose[i] for i in range(3)]
    return [sum(R[j][i] * d[j] for j in range(3)) for i in range(3)]


def evaluate(result_path: str, atoms: list[str], *, at: int = -1) -> dict:
    report = replay(result_path)
    sol = json.loads(Path(result_path).read_text())["solution"]
    last = sol["waypoints"][at]
    boxes = {b["name"]: _box(_path(b["urdf"])) for b in sol["world"] if b["movable"]}

    def on(a: str, s: str) -> bool:
        if a not in boxes or last["attached"][a]:
            return False
        pose = last["objects"][a]
        if _rot(pose[3:])[2][2] < math.cos(TILT_RAD):
            return False
        size, centre = boxes[a]
        bottom = _to_world(pose, [centre[0], centre[1], centre[2] - size[2] / 2])
        if s in boxes:
            if last["attached"][s]:
                return False
            s_size, s_centre = boxes[s]
            spose = last["objects"][s]
            local = _to_local(spose, bottom)
            rel = [local[i] - s_centre[i] for i in range(3)]
            return (abs(rel[2] - s_size[2] / 2) <= ON_GAP_M
                    and abs(rel[0]) <= s_size[0] / 2 and abs(rel[1]) <= s_size[1] / 2)
        top = report["tops"][s]
        return (abs(bottom[2] - (top["top"] - AABB_MARGIN_M)) <= ON_GAP_M
                and top["x"][0] <= bottom[0] <= top["x"][1]
                and top["y"][0] <= bottom[1] <= top["y"][1])

    def next_to(a: str, b: str) -> bool:
        pa, pb = last["objects"][a], last["objects"][b]
        if a == b or math.hypot(pa[0] - pb[0], pa[1] - pb[1]) > NEXT_TO_M:
            return False
        supports = [w["name"] for w in sol["world"] if w["name"] not in (a, b)]
        return any(on(a, s) and on(b, s) for s in supports)

    tests = {"on": on, "nextto": next_to}
    out = {}
    for text in atoms:
        match = re.fullmatch(r"\s*(\w+)\(([^)]*)\)\s*", text)
        if match is None or match.group(1).lower() not in tests:
            raise SystemExit(f"cannot read atom {text!r} (On(a,b) or NextTo(a,b))")
        args = [a.strip() for a in match.group(2).split(",")]
        out[text] = bool(tests[match.group(1).lower()](*args))
    report["atoms"] = out
    report["all_hold"] = all(out.values())
    return report


if __name__ == "__main__":
    args = sys.argv[1:]
    at = -1
    if args and args[0] == "--at":
        at, args = int(args[1]), args[2:]
    print(json.dumps(evaluate(args[0], args[1:], at=at)))
