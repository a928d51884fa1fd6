"""An independent replay of a ``hcsp plan --json`` solution, in a fresh pybullet.

Run as ``python replay_solution.py RESULT.json``. It imports nothing of hcsp:
it loads only the URDFs and poses the JSON names, sets every waypoint, and
prints one JSON line of findings::

    {"waypoints": N, "collisions": [...], "limit_violations": [...],
     "max_step": x, "final": {"glass": {...}}}

Bodies: a URDF body from its ``urdf``; a primitive or mesh body (``shape``) is
built here with ``createCollisionShape``/``createMultiBody`` from its description:
a box, cylinder or sphere of the given sizes whose origin is its bottom centre,
or a mesh's ``collision_file`` (the collision geometry the planner checked: a
convex hull, a compound of convex parts, or a concave triangle mesh for
``collision: mesh``). Each shape body's bounds are compared with what its
description implies (primitive sizes; an OBJ mesh's vertices times ``scale``),
listed under ``shape_mismatches``. Movable bodies are dynamic (mass > 0) so that
pybullet reports their contacts with the static bodies.

Collision rules (its own, not the planner's): the robot against every body;
a held object against every body but the robot's holding links (the record's
``robot_holding_links``; without them, links named like a hand or finger); a
free object against the robot and against other movable objects (free objects
may only rest on static bodies); robot self-collision between links more than
two joints apart in the kinematic tree, unless the record's
``robot_allowed_pairs`` (the robot's declared allowed-collision set) lists the
pair. A contact counts when it penetrates more than 1 mm, measured afresh for that pair of
links (``getClosestPoints``): pybullet's persistent contact manifolds keep a point found at an
earlier waypoint and re-project it along its old normal when a body is moved, so that a ring
lowered over a peg after touching its top reads ever deeper. A caller of :func:`main`
may pass ``ignore(contact, name_a, name_b, held)``: a contact for which it returns
true is dropped before these rules (``tests/benchmarks/check_tamp2018.py``'s rules
for stacked objects); without it the rules are exactly the above.
"""

from __future__ import annotations

import json
import math
import sys
import xml.etree.ElementTree as ET
from collections.abc import Callable
from pathlib import Path

import pybullet as pb

PENETRATION_M = 1e-3
REPO = Path(__file__).resolve().parents[3]


def _path(p: str) -> str:
    return p if Path(p).is_absolute() else str(REPO / p)


def _urdf_limits(urdf: str) -> dict[str, tuple[float, float]]:
    out = {}
    for joint in ET.parse(urdf).getroot().iter("joint"):
        if joint.get("type") in ("revolute", "prismatic"):
            lim = joint.find("limit")
            out[joint.get("name")] = (float(lim.get("lower")), float(lim.get("upper")))
    return out


def _shape_body(b: dict, cid: int) -> int:
    """A primitive or mesh body built from its description, placed at its pose."""
    shape = b["shape"]
    kind = shape["kind"]
    if kind == "box":
        sx, sy, sz = shape["size"]
        col = pb.createCollisionShape(pb.GEOM_BOX, halfExtents=[sx / 2, sy / 2, sz / 2],
                                      collisionFramePosition=[0, 0, sz / 2], physicsClientId=cid)
    elif kind == "cylinder":
        r, h = shape["radius"], shape["length"]
        col = pb.createCollisionShape(pb.GEOM_CYLINDER, radius=r, height=h,
                                      collisionFramePosition=[0, 0, h / 2], physicsClientId=cid)
    elif kind == "sphere":
        r = shape["radius"]
        col = pb.createCollisionShape(pb.GEOM_SPHERE, radius=r, collisionFramePosition=[0, 0, r],
                                      physicsClientId=cid)
    else:  # the planner's collision mesh: metres, scale already applied
        flags = pb.GEOM_FORCE_CONCAVE_TRIMESH if shape["collision"] == "mesh" else 0
        col = pb.createCollisionShape(pb.GEOM_MESH, fileName=_path(shape["collision_file"]),
                                      flags=flags, physicsClientId=cid)
    mass = shape["mass"] if b["movable"] else 0.0
    if b["movable"] and not mass > 0:
        raise ValueError(f"movable body {b['name']!r} has mass {mass}")
    return pb.createMultiBody(baseMass=mass, baseCollisionShapeIndex=col,
                              basePosition=b["pose"][:3], baseOrientation=b["pose"][3:],
                              physicsClientId=cid)


def penetration(a: dict, b: dict, pose_a: list[float], pose_b: list[float]) -> float:
    """How deep (m, >= 0) shape bodies ``a`` and ``b`` (world descriptions of a solution
    record) interpenetrate at the poses ``[x, y, z, qx, qy, qz, qw]`` given, in a fresh
    pybullet of their own."""
    cid = pb.connect(pb.DIRECT)
    try:
        ids = [_shape_body({**body, "pose": list(pose)}, cid)
               for body, pose in ((a, pose_a), (b, pose_b))]
        points = pb.getClosestPoints(ids[0], ids[1], 0.0, physicsClientId=cid)
        return max([0.0] + [-float(c[8]) for c in points])
    finally:
        pb.disconnect(cid)


def _obj_vertices(path: str) -> list[tuple[float, float, float]]:
    out = []
    for line in Path(path).read_text(errors="replace").splitlines():
        if line.startswith("v "):
            x, y, z = (float(v) for v in line.split()[1:4])
            out.append((x, y, z))
    return out


def _shape_mismatches(b: dict, body: int, cid: int) -> list[str]:
    """Differences (> 2 mm for primitives, 5 mm for meshes: pybullet's bounds of convex
    meshes include its collision margin; 1 cm for a decomposition) between the body's bounds in its
    own frame and the bounds its description implies."""
    shape = b["shape"]
    kind = shape["kind"]
    if kind == "box":
        sx, sy, sz = shape["size"]
        lo, hi = [-sx / 2, -sy / 2, 0.0], [sx / 2, sy / 2, sz]
    elif kind == "cylinder":
        r, h = shape["radius"], shape["length"]
        lo, hi = [-r, -r, 0.0], [r, r, h]
    elif kind == "sphere":
        r = shape["radius"]
        lo, hi = [-r, -r, 0.0], [r, r, 2 * r]
    elif shape["mesh"].lower().endswith(".obj"):
        scaled = [[v[i] * shape["scale"][i] for i in range(3)]
                  for v in _obj_vertices(_path(shape["mesh"]))]
        lo = [min(v[i] for v in scaled) for i in range(3)]
        hi = [max(v[i] for v in scaled) for i in range(3)]
    else:
        return []  # .stl / .dae: not parsed here
    # bounds in the body frame: place the body at the origin for a moment
    pos, orn = pb.getBasePositionAndOrientation(body, physicsClientId=cid)
    pb.resetBasePositionAndOrientation(body, [0, 0, 0], [0, 0, 0, 1], physicsClientId=cid)
    got_lo, got_hi = pb.getAABB(body, physicsClientId=cid)
    pb.resetBasePositionAndOrientation(body, pos, orn, physicsClientId=cid)
    tol = {"decomposition": 0.01, "primitive": 0.002}.get(shape["collision"], 0.005)
    out = []
    for axis in range(3):
        for want, got, side in ((lo, got_lo, "min"), (hi, got_hi, "max")):
            if abs(want[axis] - got[axis]) > tol:
                out.append(f"{b['name']}: {side} {'xyz'[axis]} {got[axis]:.4f} "
                           f"!= {want[axis]:.4f} from its description")
    return out


def main(result_path: str, *, ignore: Callable[..., bool] | None = None) -> dict:
    sol = json.loads(Path(result_path).read_text())["solution"]
    cid = pb.connect(pb.DIRECT)
    robot_urdf = _path(sol["robot_urdf"])
    robot = pb.loadURDF(robot_urdf, useFixedBase=True, flags=pb.URDF_USE_SELF_COLLISION,
                        physicsClientId=cid)
    joints, links, parent = {}, {-1: "root"}, {}
    for i in range(pb.getNumJoints(robot, physicsClientId=cid)):
        info = pb.getJointInfo(robot, i, physicsClientId=cid)
        joints[info[1].decode()] = i
        links[i] = info[12].decode()
        parent[i] = info[16]
    bodies, mismatches = {}, []
    for b in sol["world"]:
        if "shape" in b:
            bodies[b["name"]] = _shape_body(b, cid)
            mismatches += _shape_mismatches(b, bodies[b["name"]], cid)
        else:
            bodies[b["name"]] = pb.loadURDF(
                _path(b["urdf"]), b["pose"][:3], b["pose"][3:], useFixedBase=not b["movable"],
                globalScaling=b["scale"], physicsClientId=cid,
            )
    names = {v: k for k, v in bodies.items()}
    names[robot] = "robot"
    movable = {b["name"] for b in sol["world"] if b["movable"]}

    def chain(i: int) -> list[int]:
        out = [i]
        while i != -1:
            i = parent[i]
            out.append(i)
        return out

    def joint_distance(a: int, b: int) -> int:
        ca, cb = chain(a), chain(b)
        common = next(x for x in ca if x in cb)
        return ca.index(common) + cb.index(common)

    allowed = {tuple(sorted(p)) for p in sol.get("robot_allowed_pairs", [])}
    holding = set(sol.get("robot_holding_links", []))
    limits = _urdf_limits(robot_urdf)
    collisions, violations = [], []
    max_step = 0.0
    prev = None
    wps = sol["waypoints"]
    for k, wp in enumerate(wps):
        for name, value in wp["joints"].items():
            pb.resetJointState(robot, joints[name], value, physicsClientId=cid)
            if name in limits:
                lo, hi = limits[name]
                if not lo - 1e-9 <= value <= hi + 1e-9:
                    violations.append(f"waypoint {k}: {name}={value} outside [{lo}, {hi}]")
            if prev is not None:
                max_step = max(max_step, abs(value - prev["joints"][name]))
        for name, pose in wp["objects"].items():
            # poses are of the URDF frame; pybullet's base pose is the COM frame
            com_pos, com_orn = pb.getDynamicsInfo(bodies[name], -1, physicsClientId=cid)[3:5]
            pos, orn = pb.multiplyTransforms(pose[:3], pose[3:], com_pos, com_orn)
            pb.resetBasePositionAndOrientation(bodies[name], pos, orn, physicsClientId=cid)
        pb.performCollisionDetection(physicsClientId=cid)
        held = {n for n, link in wp["attached"].items() if link}
        for c in pb.getContactPoints(physicsClientId=cid):
            if c[8] > -PENETRATION_M:
                continue
            a, b, la, lb = c[1], c[2], c[3], c[4]
            fresh = pb.getClosestPoints(a, b, 0.0, linkIndexA=la, linkIndexB=lb,
                                        physicsClientId=cid)
            if not fresh or min(f[8] for f in fresh) > -PENETRATION_M:
                continue  # a stale manifold point (module docstring)
            c = min(fresh, key=lambda f: f[8])  # the same fields, measured now
            na, nb = names[a], names[b]
            if ignore is not None and ignore(c, na, nb, held):
                continue
            if a == b == robot:
                if joint_distance(la, lb) <= 2 or tuple(sorted((links[la], links[lb]))) in allowed:
                    continue
            elif "robot" not in (na, nb):
                if not (na in held or nb in held) and not (na in movable and nb in movable):
                    continue  # free objects resting on tables
            else:
                other = nb if na == "robot" else na
                link = links[la if na == "robot" else lb]
                if other in held and (link in holding or (not holding and (
                        "finger" in link or "hand" in link or link in (
                        "panda_link7", "panda_link8", "hcsp_tool")))):
                    continue
            collisions.append(f"waypoint {k}: {na}:{links.get(la, la) if a == robot else la}"
                              f" / {nb}:{links.get(lb, lb) if b == robot else lb} {c[8]:.4f}")
        prev = wp
    final = {}
    for name, pose in wps[-1]["objects"].items():
        qx, qy = pose[3], pose[4]
        # angle between the object's z axis and world z
        zz = 1 - 2 * (qx * qx + qy * qy)
        final[name] = {
            "pose": pose,
            "attached": wps[-1]["attached"][name],
            "tilt_rad": math.acos(max(-1.0, min(1.0, zz))),
        }
    tops = {}
    for b in sol["world"]:
        if not b["movable"]:
            lo, hi = pb.getAABB(bodies[b["name"]], physicsClientId=cid)
            tops[b["name"]] = {"x": [lo[0], hi[0]], "y": [lo[1], hi[1]], "top": hi[2]}
    pb.disconnect(physicsClientId=cid)
    return {
        "waypoints": len(wps),
        "collisions": collisions,
        "limit_violations": violations,
        "max_step": max_step,
        "final": final,
        "tops": tops,
        "shape_mismatches": mismatches,
    }


if __name__ == "__main__":
    print(json.dumps(main(sys.argv[1])))
