"""URDFs (and collision meshes) for primitive and mesh bodies, written to the cache.

:func:`write_body_urdf` turns a :class:`~hcsp.domains.manipulation.bodies.ShapeSpec`
into one single-link URDF under ``<cache_dir()>/bodies/`` that pybullet, yourdfpy
(the workbench) and the Rerun recorder load like any other body. Every file's
name holds a hash of what it contains (or, for a convex decomposition, of what
it is computed from), and is written atomically
(:func:`~hcsp.domains.manipulation.robot.write_if_changed`), so parallel
processes share the files and a changed shape never reuses a stale one.

* primitive: visual and collision are the URDF primitive, its centre at half
  its height above the origin (the origin is the bottom centre); the inertia is
  the solid's (uniform density).
* mesh: the visual is the mesh file itself (with ``scale``); the collision is a
  generated OBJ of the *scaled* mesh (metres): its convex hull (``hull``),
  pybullet's V-HACD decomposition (``decomposition``: one convex part per
  ``o`` group, which pybullet loads as a compound of hulls) or the triangles
  themselves (``mesh``: the URDF's ``<collision concave="yes">``, a concave
  triangle mesh, static bodies only). Mass and inertia come from the convex
  hull (the mesh's own when it is watertight).
"""

from __future__ import annotations

import hashlib
import os
import tempfile
import xml.etree.ElementTree as ET
from dataclasses import replace
from pathlib import Path

import numpy as np
import trimesh

from hcsp.domains.manipulation.assets import num_text, obj_text
from hcsp.domains.manipulation.bodies import DEFAULT_DENSITY, ShapeSpec

#: V-HACD settings of ``collision: decomposition`` (part of the cache key).
VHACD_ARGS: dict[str, float | int] = {"resolution": 100_000, "concavity": 0.0025,
                                      "maxNumVerticesPerCH": 64}


def bodies_cache_dir() -> Path:
    """Where the generated body files go: ``<cache_dir()>/bodies``."""
    from hcsp.domains.manipulation.robot import cache_dir

    return cache_dir() / "bodies"


def _digest(text: str | bytes) -> str:
    data = text.encode("utf-8") if isinstance(text, str) else text
    return hashlib.sha256(data).hexdigest()[:16]


def _write_keyed(stem: str, suffix: str, text: str) -> Path:
    """``text`` in ``<bodies cache>/<stem>-<hash of text><suffix>`` (atomic, once)."""
    from hcsp.domains.manipulation.robot import write_if_changed

    path = bodies_cache_dir() / f"{stem}-{_digest(text)}{suffix}"
    if not path.is_file():
        write_if_changed(path, text)
    return path


# -- meshes ------------------------------------------------------------------------


def load_mesh(path: str | Path, scale: tuple[float, float, float]) -> trimesh.Trimesh:
    """The mesh file's triangles (all its parts merged), scaled per axis (m).

    Raises:
        ValueError: unreadable, or no triangles / non-finite vertices (one line).
    """
    try:
        mesh = trimesh.load(str(path), force="mesh", process=True)
    except Exception as exc:  # trimesh raises many kinds on corrupt files
        raise ValueError(f"not a readable mesh file ({type(exc).__name__}: {exc})"
                         .splitlines()[0]) from None
    if not isinstance(mesh, trimesh.Trimesh) or len(mesh.faces) == 0:
        raise ValueError("the file holds no triangles")
    vertices = np.asarray(mesh.vertices, dtype=float)
    if not np.isfinite(vertices).all():
        raise ValueError("the file has non-finite vertices")
    mesh = mesh.copy()
    mesh.apply_transform(np.diag([*scale, 1.0]))
    if mesh.volume < 0:  # a negative scale turned it inside out
        mesh.invert()
    return mesh


def convex_hull(mesh: trimesh.Trimesh) -> trimesh.Trimesh:
    """The convex hull of ``mesh`` (raises ValueError for a flat or degenerate mesh)."""
    try:
        hull = mesh.convex_hull
    except Exception as exc:
        raise ValueError(f"no convex hull ({type(exc).__name__}: {exc})".splitlines()[0]) \
            from None
    if hull.volume <= 0:
        raise ValueError("the mesh is flat: its convex hull has no volume")
    return hull


#: V-HACD settings of ``collision: fine_decomposition`` (tight fits: a ring over a peg keeps
#: its hole to about a millimetre; ~10x slower to compute, once)
FINE_VHACD_ARGS: dict[str, float | int] = {"resolution": 1_000_000, "concavity": 0.0002,
                                           "maxNumVerticesPerCH": 64}


def _decomposition(mesh_text: str, args: dict[str, float | int] = VHACD_ARGS) -> Path:
    """The cached V-HACD decomposition (OBJ, one ``o`` group per convex part) of a mesh."""
    from hcsp.domains.manipulation.quiet_pybullet import pb, silenced

    key = _digest(mesh_text + repr(sorted(args.items())))
    out = bodies_cache_dir() / f"decomposition-{key}.obj"
    if out.is_file():
        return out
    out.parent.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(dir=out.parent) as tmp:
        src, dst, log = (os.path.join(tmp, n) for n in ("in.obj", "out.obj", "log.txt"))
        Path(src).write_text(mesh_text, encoding="utf-8")
        with silenced():
            pb.vhacd(src, dst, log, **args)
        if not os.path.isfile(dst) or os.path.getsize(dst) == 0:
            raise ValueError("the convex decomposition (V-HACD) produced nothing")
        os.replace(dst, out)
    return out


def _mesh_mass(shape: ShapeSpec, mesh: trimesh.Trimesh) -> tuple[float, np.ndarray, np.ndarray]:
    """Mass (kg), centre of mass (m) and inertia about it (kg m²) of a mesh body."""
    solid = mesh if mesh.is_watertight and mesh.volume > 0 else convex_hull(mesh)
    mass = DEFAULT_DENSITY * float(solid.volume) if shape.mass is None else float(shape.mass)
    if mass <= 0:
        return 0.0, np.zeros(3), np.zeros((3, 3))
    solid = solid.copy()
    solid.density = mass / solid.volume
    return mass, np.asarray(solid.center_mass, dtype=float), np.asarray(solid.moment_inertia)


# -- primitives --------------------------------------------------------------------


def _primitive_inertia(shape: ShapeSpec) -> np.ndarray:
    """Inertia (kg m²) of a solid primitive about its centre."""
    m = float(shape.mass or 0.0)
    if shape.kind == "box":
        x, y, z = shape.size
        d = (y * y + z * z, x * x + z * z, x * x + y * y)
        return np.diag([m * v / 12 for v in d])
    if shape.kind == "cylinder":
        r, h = shape.size
        side = m * (3 * r * r + h * h) / 12
        return np.diag([side, side, m * r * r / 2])
    r = shape.size[0]
    return np.eye(3) * (0.4 * m * r * r)


def _geometry(parent: ET.Element, shape: ShapeSpec, mesh_file: str | None = None,
              scale: tuple[float, ...] | None = None) -> None:
    geometry = ET.SubElement(parent, "geometry")
    if mesh_file is not None:
        attrs = {"filename": mesh_file}
        if scale is not None:
            attrs["scale"] = " ".join(num_text(v) for v in scale)
        ET.SubElement(geometry, "mesh", attrs)
    elif shape.kind == "box":
        ET.SubElement(geometry, "box", size=" ".join(num_text(v) for v in shape.size))
    elif shape.kind == "cylinder":
        ET.SubElement(geometry, "cylinder", radius=num_text(shape.size[0]),
                      length=num_text(shape.size[1]))
    else:
        ET.SubElement(geometry, "sphere", radius=num_text(shape.size[0]))


def _xyz(v: np.ndarray | tuple[float, ...]) -> str:
    return " ".join(num_text(x) for x in v)


def urdf_text(name: str, shape: ShapeSpec, com: np.ndarray, inertia: np.ndarray) -> str:
    """The URDF of a shape whose collision file (meshes) is already known."""
    robot = ET.Element("robot", name=name)
    origin = "the mesh frame" if shape.kind == "mesh" else "bottom centre"
    robot.append(ET.Comment(f" generated by hcsp.domains.manipulation.body_urdf: "
                            f"a {shape.kind}; origin: {origin} "))
    link = ET.SubElement(robot, "link", name="base_link")
    inertial = ET.SubElement(link, "inertial")
    ET.SubElement(inertial, "origin", rpy="0 0 0", xyz=_xyz(com))
    ET.SubElement(inertial, "mass", value=num_text(shape.mass or 0.0))
    keys = {"ixx": (0, 0), "ixy": (0, 1), "ixz": (0, 2), "iyy": (1, 1), "iyz": (1, 2),
            "izz": (2, 2)}
    ET.SubElement(inertial, "inertia", {k: num_text(inertia[i, j]) for k, (i, j) in keys.items()})
    centre = "0 0 0" if shape.kind == "mesh" else f"0 0 {num_text(shape.height / 2)}"
    visual = ET.SubElement(link, "visual")
    ET.SubElement(visual, "origin", rpy="0 0 0", xyz=centre)
    if shape.kind == "mesh":
        _geometry(visual, shape, shape.mesh, shape.scale)
    else:
        _geometry(visual, shape)
    if shape.rgba is not None:
        material = ET.SubElement(visual, "material", name=f"{name}_color")
        ET.SubElement(material, "color", rgba=_xyz(shape.rgba))
    collision = ET.SubElement(link, "collision")
    if shape.collision == "mesh":
        collision.set("concave", "yes")
    ET.SubElement(collision, "origin", rpy="0 0 0", xyz=centre)
    _geometry(collision, shape, shape.collision_file)
    ET.indent(robot, space="  ")
    return '<?xml version="1.0" ?>\n' + ET.tostring(robot, encoding="unicode") + "\n"


def write_body_urdf(name: str, shape: ShapeSpec) -> tuple[str, ShapeSpec]:
    """Write the URDF of a primitive or mesh body; its path and the completed shape
    (a mesh's ``collision_file`` and mass filled in).

    Raises:
        ValueError: a mesh that cannot be read or has no usable hull (one line).
    """
    if shape.kind == "mesh":
        assert shape.mesh is not None
        mesh = load_mesh(shape.mesh, shape.scale)
        mass, com, inertia = _mesh_mass(shape, mesh)
        stem = Path(shape.mesh).stem
        if shape.collision == "hull":
            collision = _write_keyed(f"{stem}-hull", ".obj", obj_text(convex_hull(mesh),
                                                                       name=f"{stem}_hull"))
        elif shape.collision == "decomposition":
            collision = _decomposition(obj_text(mesh, name=stem))
        elif shape.collision == "fine_decomposition":
            collision = _decomposition(obj_text(mesh, name=stem), FINE_VHACD_ARGS)
        else:
            collision = _write_keyed(f"{stem}-mesh", ".obj", obj_text(mesh, name=stem))
        shape = replace(shape, mass=mass, collision_file=str(collision))
    else:
        com = np.array([0.0, 0.0, shape.height / 2])
        inertia = _primitive_inertia(shape)
    text = urdf_text(name, shape, com, inertia)
    safe = "".join(c if c.isalnum() or c in "-_" else "_" for c in name)
    return str(_write_keyed(f"{safe}-{shape.kind}", ".urdf", text)), shape
