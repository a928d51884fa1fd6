"""The independent replay (``replay_solution.py``) measures every contact it reports afresh.

A held square ring (four convex boxes, its hole 0.3 mm narrower than the pillar) is lowered
over a 2 cm wide pillar in 1 cm steps: measured afresh, its walls touch the pillar's sides
2.3 mm deep (pybullet's margins), which the tamp-2018 checker's 3 mm tolerance for
decompositions allows. pybullet's
persistent manifold keeps the point found where the ring first came within reach of the
pillar's top and re-projects it along the old vertical normal, so that it reads 1 cm deeper
at every step; the replay must not call that a collision, and must still report the ring
lowered off-centre onto the pillar.
"""

from __future__ import annotations

import importlib.util
import json
from pathlib import Path

_spec = importlib.util.spec_from_file_location(
    "replay_solution", Path(__file__).resolve().parent / "replay_solution.py")
replay = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(replay)

ROBOT = (Path(__file__).resolve().parents[2] / "data" / "stub_robot.urdf").read_text()


def _box_obj(parts: list[tuple[float, float, float, float, float, float]]) -> str:
    """An OBJ with one ``o`` group per axis-aligned box (x0, y0, z0, x1, y1, z1)."""
    lines, base = [], 0
    quads = ((1, 2, 4, 3), (5, 7, 8, 6), (1, 5, 6, 2), (3, 4, 8, 7), (1, 3, 7, 5), (2, 6, 8, 4))
    for i, (x0, y0, z0, x1, y1, z1) in enumerate(parts):
        lines.append(f"o part{i}")
        lines += [f"v {x} {y} {z}" for x in (x0, x1) for y in (y0, y1) for z in (z0, z1)]
        lines += ["f " + " ".join(str(base + k) for k in q) for q in quads]
        base += 8
    return "\n".join(lines) + "\n"


def _lowered_ring(tmp_path: Path, dx: float) -> dict:
    """Replay findings of the ring lowered from 2 mm above the pillar to its foot, ``dx`` m
    off the pillar's axis."""
    (tmp_path / "stub.urdf").write_text(ROBOT)
    # the hole's half width (0.3 mm less than the pillar's radius: a decomposition's
    # overhang, as V-HACD leaves over a Hanoi peg), wall thickness, height
    w, t, h = 0.0097, 0.02, 0.06
    ring = _box_obj([(-w - t, -w - t, 0, w + t, -w, h), (-w - t, w, 0, w + t, w + t, h),
                     (-w - t, -w, 0, -w, w, h), (w, -w, 0, w + t, w, h)])
    (tmp_path / "ring.obj").write_text(ring)
    shape = {"kind": "mesh", "mesh": str(tmp_path / "ring.obj"), "scale": [1, 1, 1],
             "collision": "decomposition", "collision_file": str(tmp_path / "ring.obj"),
             "mass": 0.2}
    # the pillar a 16-sided prism of 1 cm radius (a convex mesh, as the benchmark's pegs)
    import math
    ring_pts = [(0.01 * math.cos(a * math.pi / 8), 0.01 * math.sin(a * math.pi / 8))
                for a in range(16)]
    prism = [f"v {px} {py} {pz}" for pz in (0.0, 0.06) for px, py in ring_pts]
    prism += ["f " + " ".join(str(i + 1) for i in range(16)),
              "f " + " ".join(str(32 - i) for i in range(16))]
    prism += [f"f {i + 1} {(i + 1) % 16 + 1} {(i + 1) % 16 + 17} {i + 17}" for i in range(16)]
    (tmp_path / "pillar.obj").write_text("\n".join(prism) + "\n")
    pillar = {"kind": "mesh", "mesh": str(tmp_path / "pillar.obj"), "scale": [1, 1, 1],
              "collision": "hull", "collision_file": str(tmp_path / "pillar.obj"), "mass": 0.0}
    x = 1.0
    world = [{"name": "ring", "pose": [x + dx, 0, 0.2, 0, 0, 0, 1], "movable": True,
              "shape": shape},
             {"name": "pillar", "pose": [x, 0, 0, 0, 0, 0, 1], "movable": False,
              "shape": pillar}]
    zs = [0.062 - 0.01 * k for k in range(7)] + [0.0]
    waypoints = [{"t": float(k), "joints": {"j1": 0.0},
                  "objects": {"ring": [x + dx, 0, z, 0, 0, 0, 1]}, "attached": {"ring": "arm"}}
                 for k, z in enumerate(zs)]
    (tmp_path / "solution.json").write_text(json.dumps({"solution": {
        "robot_urdf": str(tmp_path / "stub.urdf"), "robot_allowed_pairs": [],
        "robot_holding_links": ["arm"], "world": world, "waypoints": waypoints,
        "segments": []}}))
    # contacts up to 3 mm deep dropped, as the tamp-2018 checker does for decompositions
    return replay.main(str(tmp_path / "solution.json"),
                       ignore=lambda c, na, nb, held: c[8] > -0.003)


def test_a_ring_lowered_over_a_pillar_touches_nothing(tmp_path: Path) -> None:
    out = _lowered_ring(tmp_path, 0.0)
    assert out["collisions"] == [] and out["shape_mismatches"] == []
    assert out["waypoints"] == 8


def test_a_ring_lowered_off_centre_hits_the_pillar(tmp_path: Path) -> None:
    out = _lowered_ring(tmp_path, 0.02)  # the wall comes down on the pillar's top
    hits = [c for c in out["collisions"] if "ring" in c and "pillar" in c]
    assert len(hits) >= 5
    assert min(float(c.split()[-1]) for c in hits) < -0.005
