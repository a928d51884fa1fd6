"""Collision geometry read back from pybullet, as balls and exact primitives.

What pybullet collides is what it built from a URDF: :func:`link_geometry`
reads a link's collision shapes (``getCollisionShapeData``; mesh vertices via
``getMeshData``, which reports them in the link's centre-of-mass frame, the
hull's own offset included). Two uses:

* a **moving** part (a robot link, a held object) becomes balls covering
  every shape (:func:`part_spheres`): meshes and boxes by
  :func:`~hcsp.domains.manipulation.sphere_cover.cover_convex` of their
  vertices, grown by Bullet's 1 mm convex-hull margin; cylinders through a
  circumscribed prism; spheres as they are;
* a **fixed** obstacle keeps its boxes, spheres and cylinders exact
  (:class:`Obstacle`, world frame) and covers its meshes with balls: convex
  ones as a hull, concave ones (``<collision concave="yes">``, which
  ``getMeshData`` does not report: their triangles are read from the file)
  triangle by triangle (:func:`~.sphere_cover.cover_triangles`), grown by the
  same 1 mm margin.

The robot's balls depend only on its URDF and meshes, so :func:`robot_spheres`
keeps them in memory and as JSON in ``<cache>/spheres/``, keyed by a hash of
the URDF's and its mesh files' bytes (and :data:`SPHERES_VERSION`).
"""

from __future__ import annotations

import hashlib
import json
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import trimesh

from hcsp.domains.manipulation.assets import urdf_mesh_files
from hcsp.domains.manipulation.quiet_pybullet import pb, silenced
from hcsp.domains.manipulation.robot import cache_dir, write_if_changed
from hcsp.domains.manipulation.sphere_cover import (
    Spheres,
    box_points,
    capsule_spheres,
    cover_convex,
    cover_triangles,
    cylinder_points,
)

#: Bump when the covering changes, so cached robot models are recomputed.
SPHERES_VERSION = 4
#: Bullet's collision margin around convex hulls from URDF meshes (m).
HULL_MARGIN = 1e-3
#: Grid cell (m) and most balls per shape of the robot's covers.
ROBOT_CELL = 0.03
ROBOT_MAX_SPHERES = 32


def matrix(pos: object, orn: object) -> np.ndarray:
    """4x4 transform of a pybullet ``(position, quaternion xyzw)`` pair."""
    T = np.eye(4)
    T[:3, :3] = np.array(pb.getMatrixFromQuaternion(orn)).reshape(3, 3)
    T[:3, 3] = pos
    return T


@dataclass(frozen=True)
class Shape:
    """One collision shape of a link, in the link's centre-of-mass frame.

    ``kind``: "box" (``size`` = half extents), "sphere" (``size[0]`` radius),
    "cylinder" / "capsule" (``size`` = (radius, length), axis z), "mesh"
    (``points``: the vertices of every piece of the file, whose hull holds
    what pybullet collides; ``faces`` ``(f, 3)`` vertex indices when the
    mesh is concave, None for a convex hull), "plane" (normal z through the
    frame's origin). ``T``: the shape's frame in the COM frame (identity for
    meshes: their points are in the COM frame).
    """

    kind: str
    T: np.ndarray
    size: np.ndarray = field(default_factory=lambda: np.zeros(3))
    points: np.ndarray | None = None
    faces: np.ndarray | None = None


def link_geometry(client: int, body: int, link: int) -> list[Shape]:
    """The collision shapes of ``body``'s ``link`` (-1: the base) in its COM frame."""
    out = []
    for k, d in enumerate(pb.getCollisionShapeData(body, link, physicsClientId=client)):
        geom, dims, T = d[2], np.array(d[3], dtype=float), matrix(d[5], d[6])
        if geom == pb.GEOM_BOX:
            out.append(Shape("box", T, 0.5 * dims))
        elif geom == pb.GEOM_SPHERE:
            out.append(Shape("sphere", T, dims))
        elif geom in (pb.GEOM_CYLINDER, pb.GEOM_CAPSULE):
            kind = "cylinder" if geom == pb.GEOM_CYLINDER else "capsule"
            out.append(Shape(kind, T, np.array([dims[1], dims[0], 0.0])))
        elif geom == pb.GEOM_MESH:
            with silenced():  # it prints "?" for a concave mesh
                _, verts = pb.getMeshData(body, link, collisionShapeIndex=k,
                                          physicsClientId=client)
            what = f"body {body} link {link}"
            if verts:  # a convex hull: pybullet reports the first piece's vertices only,
                # so the file's pieces (a V-HACD .obj has many) are added
                pts = np.array(verts, dtype=float)
                if Path(d[4].decode(errors="replace")).is_file():
                    pts = np.concatenate([pts, _concave_mesh(d[4], dims, T, what).points])
                out.append(Shape("mesh", np.eye(4), points=pts))
            else:  # a concave (triangle) mesh: pybullet does not report its vertices
                out.append(_concave_mesh(d[4], dims, T, what))
        elif geom == pb.GEOM_PLANE:
            out.append(Shape("plane", T))
        else:
            raise ValueError(f"body {body} link {link}: unsupported collision shape type {geom}")
    return out


def _concave_mesh(file_name: bytes, scale: np.ndarray, T: np.ndarray, what: str) -> Shape:
    """A concave mesh shape read from its file, scaled and placed in the COM frame."""
    path = file_name.decode() if isinstance(file_name, bytes) else str(file_name)
    try:
        mesh = trimesh.load(path, force="mesh", process=False)
    except (OSError, ValueError) as exc:
        raise ValueError(f"{what}: cannot read the collision mesh {path}: {exc}") from None
    v = np.asarray(mesh.vertices, dtype=float) * scale
    faces = np.asarray(mesh.faces, dtype=int)
    if not len(faces):
        raise ValueError(f"{what}: the collision mesh {path} has no triangles")
    return Shape("mesh", np.eye(4), points=v @ T[:3, :3].T + T[:3, 3], faces=faces)


def part_spheres(shapes: list[Shape], *, cell: float = 0.05, max_spheres: int = 10) -> Spheres:
    """Balls covering ``shapes`` (their common frame), meshes grown by :data:`HULL_MARGIN`."""
    parts = []
    for s in shapes:
        if s.kind == "mesh":
            assert s.points is not None
            parts.append(cover_convex(s.points, cell=cell, max_spheres=max_spheres)
                         .padded(HULL_MARGIN))
        elif s.kind == "box":
            pts = box_points(s.size) @ s.T[:3, :3].T + s.T[:3, 3]
            parts.append(cover_convex(pts, cell=cell, max_spheres=max_spheres))
        elif s.kind == "cylinder":
            pts = cylinder_points(s.size[0], s.size[1]) @ s.T[:3, :3].T + s.T[:3, 3]
            parts.append(cover_convex(pts, cell=cell, max_spheres=max_spheres))
        elif s.kind == "capsule":
            parts.append(capsule_spheres(s.size[0], s.size[1]).transformed(s.T))
        elif s.kind == "sphere":
            parts.append(Spheres(s.T[:3, 3][None], np.array([s.size[0]])))
        else:
            raise ValueError(f"a moving part cannot have a {s.kind} collision shape")
    return Spheres.concat(parts)


@dataclass
class Obstacle:
    """A fixed body link's collision geometry in the world frame (m).

    ``boxes``: ``(centre (3,), rotation (3, 3), half extents (3,))``;
    ``cylinders``: ``(centre, rotation, radius, half length)`` about the local z;
    ``spheres``: exact spheres and the balls covering meshes; ``planes``:
    ``(unit normal, offset)`` with the free side ``n . x > offset``.
    """

    name: str
    boxes: list[tuple[np.ndarray, np.ndarray, np.ndarray]] = field(default_factory=list)
    cylinders: list[tuple[np.ndarray, np.ndarray, float, float]] = field(default_factory=list)
    spheres: Spheres = field(default_factory=lambda: Spheres(np.zeros((0, 3)), np.zeros(0)))
    planes: list[tuple[np.ndarray, float]] = field(default_factory=list)

    def transformed(self, T: np.ndarray) -> Obstacle:
        """The same geometry moved by the 4x4 rigid transform ``T``."""
        Rt, pt = T[:3, :3], T[:3, 3]
        return Obstacle(
            self.name,
            [(Rt @ c + pt, Rt @ R, h) for c, R, h in self.boxes],
            [(Rt @ c + pt, Rt @ R, r, hl) for c, R, r, hl in self.cylinders],
            self.spheres.transformed(T),
            [(Rt @ n, float(off + (Rt @ n) @ pt)) for n, off in self.planes],
        )

    def bounding(self) -> tuple[np.ndarray, float]:
        """A ball ``(centre, radius)`` holding all finite geometry (inf radius with planes)."""
        balls = [self.spheres]
        for c, _rot, h in self.boxes:
            balls.append(Spheres(c[None], np.array([np.linalg.norm(h)])))
        for c, _rot, r, hl in self.cylinders:
            balls.append(Spheres(c[None], np.array([np.hypot(r, hl)])))
        ball = Spheres.concat(balls)
        if self.planes or not len(ball):
            return np.zeros(3), np.inf
        return ball.bounding()


def obstacle(name: str, shapes: list[Shape], T_world_com: np.ndarray) -> Obstacle:
    """An :class:`Obstacle` from a link's shapes and the COM frame's world pose."""
    ob = Obstacle(name)
    meshes = []
    for s in shapes:
        T = T_world_com @ s.T
        if s.kind == "box":
            ob.boxes.append((T[:3, 3].copy(), T[:3, :3].copy(), s.size.copy()))
        elif s.kind == "cylinder":
            ob.cylinders.append((T[:3, 3].copy(), T[:3, :3].copy(), float(s.size[0]),
                                 0.5 * float(s.size[1])))
        elif s.kind == "plane":
            n = T[:3, 2].copy()
            ob.planes.append((n, float(n @ T[:3, 3])))
        elif s.faces is not None:
            assert s.points is not None
            meshes.append(cover_triangles(s.points, s.faces).padded(HULL_MARGIN)
                          .transformed(T_world_com))
        else:
            meshes.append(part_spheres([s]).transformed(T_world_com))
    ob.spheres = Spheres.concat([ob.spheres, *meshes])
    return ob


@dataclass(frozen=True)
class BodyLink:
    """One link of a body with collision shapes, read once per world.

    ``link``: pybullet link index (-1: base). ``shapes`` in its COM frame;
    ``as_obstacle``: those shapes as an :class:`Obstacle` in the COM frame;
    ``as_part``: balls covering them in the COM frame (for a held object).
    """

    link: int
    shapes: list[Shape]
    as_obstacle: Obstacle
    as_part: Spheres


def body_links(client: int, body: int, name: str) -> list[BodyLink]:
    """The links of ``body`` that have collision shapes (see :class:`BodyLink`)."""
    out = []
    for li in range(-1, pb.getNumJoints(body, physicsClientId=client)):
        shapes = link_geometry(client, body, li)
        if shapes:
            out.append(BodyLink(li, shapes, obstacle(name, shapes, np.eye(4)),
                                part_spheres(shapes)))
    return out


_MEMORY: dict[str, dict[str, Spheres]] = {}


def _cache_key(urdf_path: str, cell: float, max_spheres: int) -> str:
    """A hash of the URDF's and its meshes' bytes and the covering's settings."""
    h = hashlib.sha256(f"{SPHERES_VERSION}|{cell!r}|{max_spheres}".encode())
    for path in (Path(urdf_path), *urdf_mesh_files(urdf_path)):
        h.update(b"|")
        h.update(path.read_bytes())
    return h.hexdigest()[:24]


def robot_spheres(client: int, robot: int, urdf_path: str,
                  link_index: dict[str, int], *, cell: float = ROBOT_CELL,
                  max_spheres: int = ROBOT_MAX_SPHERES) -> dict[str, Spheres]:
    """Link name -> balls covering its collision geometry, in the URDF **link** frame.

    ``cell`` (m) and ``max_spheres`` per shape: see
    :func:`~hcsp.domains.manipulation.sphere_cover.cover_convex`. Links without
    collision geometry are left out. Cached per URDF (module doc).
    """
    key = _cache_key(urdf_path, cell, max_spheres)
    hit = _MEMORY.get(key)
    if hit is not None:
        return hit
    path = cache_dir() / "spheres" / f"{Path(urdf_path).stem}-{key}.json"
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
        out = {k: Spheres(np.array(v["c"]), np.array(v["r"])) for k, v in data.items()}
        _MEMORY[key] = out
        return out
    except (FileNotFoundError, ValueError, KeyError):
        pass
    out = {}
    for name, li in link_index.items():
        shapes = link_geometry(client, robot, li)
        if not shapes:
            continue
        dyn = pb.getDynamicsInfo(robot, li, physicsClientId=client)
        T_link_com = matrix(dyn[3], dyn[4])
        out[name] = part_spheres(shapes, cell=cell, max_spheres=max_spheres).transformed(
            T_link_com)
    text = json.dumps({k: {"c": v.centers.tolist(), "r": v.radii.tolist()}
                       for k, v in sorted(out.items())})
    write_if_changed(path, text)
    _MEMORY[key] = out
    return out
