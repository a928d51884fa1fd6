"""An independent replay of a ``hcsp plan --json`` solution, in a fresh pybullet.

Run as ``python replay_solution.py RESULT.json``. It imports nothing of hcsp:
it loads only the URDFs and poses the JSON names, sets every waypoint, and
prints one JSON line of findings::

    {"waypoints": N, "collisions": [...], "limit_violations": [...],
     "max_step": x, "final": {"glass": {...}}}

Collision rules (its own, not the planner's): the robot against every body;
a held object against every body but the robot's holding links (the record's
``robot_holding_links``; without them, links named like a hand or finger); a
free object against the robot and against other movable objects (free objects
may only rest on static bodies); robot self-collision between links more than
two joints apart in the kinematic tree, unless the record's
``robot_allowed_pairs`` (the robot's declared allowed-collision set) lists the
pair. A contact counts when it penetrates more than 1 mm.
"""

from __future__ import annotations

import json
import math
import sys
import xml.etree.ElementTree as ET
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


def main(result_path: str) -> dict:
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
    bodies = {}
    for b in sol["world"]:
        bodies[b["name"]] = pb.loadURDF(
            _path(b["urdf"]), b["pose"][:3], b["pose"][3:], useFixedBase=True,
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
            na, nb = names[a], names[b]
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
    }


if __name__ == "__main__":
    print(json.dumps(main(sys.argv[1])))
