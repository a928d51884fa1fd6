"""World bodies given without a URDF: primitives (box, cylinder, sphere) and meshes.

A body of a scene's ``domain.params.bodies`` names exactly one of ``urdf``,
``box``, ``cylinder``, ``sphere`` or ``mesh``. This module validates the
primitive and mesh forms into a :class:`ShapeSpec`;
:mod:`hcsp.domains.manipulation.body_urdf` writes the URDF (and collision
meshes) that pybullet, the workbench (yourdfpy) and the Rerun recorder load,
so everything downstream sees an ordinary URDF body.

Frames (metres, z up):

* **primitives** have their origin at the centre of their *bottom* face, like
  the generated objects of :mod:`.assets`: a box ``[sx, sy, sz]`` spans
  ``z = 0 .. sz``, a cylinder (axis along z) ``z = 0 .. length``, a sphere
  ``z = 0 .. 2 radius``. A body standing on a surface at height ``h`` has the
  pose ``[x, y, h, 0, 0, 0]``.
* **meshes** keep the mesh file's own frame (after ``scale``): author a mesh
  meant to stand on surfaces with its bottom centre at the origin.

Collision of a mesh (``collision:``): ``hull`` (one convex hull of the scaled
mesh; the default for movable bodies), ``decomposition`` (pybullet's V-HACD
convex decomposition, computed once and cached) or ``mesh`` (the triangles as
they are, concave; pybullet honours that only for static bodies, so it is the
default for static ones and refused for movable ones). Primitives collide as
the primitive itself (``collision`` must be left out).

Mass: ``mass:`` in kg; left out, a movable body weighs :data:`DEFAULT_DENSITY`
times its (collision) volume and a static one 0 (static bodies are fixed in
pybullet whatever their mass). A movable body needs a mass > 0.
"""

from __future__ import annotations

import math
import os
from collections.abc import Mapping
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

from hcsp.core.errors import ParamError
from hcsp.domains.manipulation.assets import REPO_ROOT

#: the keys of a body entry that say what the body is (exactly one is given).
BODY_KINDS: tuple[str, ...] = ("urdf", "box", "cylinder", "sphere", "mesh")
#: kg/m³ of a movable primitive or mesh without a ``mass`` (water).
DEFAULT_DENSITY = 1000.0
#: colour (RGBA, 0..1) of a primitive without a ``color``.
DEFAULT_RGBA: tuple[float, float, float, float] = (0.6, 0.6, 0.6, 1.0)
#: mesh file formats a ``mesh`` body may name (read with trimesh).
MESH_SUFFIXES: tuple[str, ...] = (".obj", ".stl", ".dae")
#: collision kinds of a mesh body.
MESH_COLLISIONS: tuple[str, ...] = ("hull", "decomposition", "fine_decomposition", "mesh")


@dataclass(frozen=True)
class ShapeSpec:
    """The geometry, colour and mass of a primitive or mesh body.

    Attributes:
        kind: ``box``, ``cylinder``, ``sphere`` or ``mesh``.
        size: full sizes ``(sx, sy, sz)`` of a box, ``(radius, length)`` of a
            cylinder, ``(radius,)`` of a sphere (m); ``()`` for a mesh.
        rgba: colour, 0..1; None: the mesh file's own materials.
        mass: kg; 0 for a static body without a mass; None for a movable mesh
            without one until its volume is known (:mod:`.body_urdf` sets it).
        collision: ``primitive`` for primitives; ``hull``, ``decomposition`` or
            ``mesh`` for meshes.
        mesh: absolute path of the mesh file (meshes only).
        mesh_ref: the mesh as the scene names it (for messages).
        scale: per-axis factors applied to the mesh's vertices (meshes only).
        collision_file: absolute path of the generated collision mesh (OBJ, m,
            scale applied) once :func:`~.body_urdf.write_body_urdf` wrote it.
    """

    kind: str
    size: tuple[float, ...] = ()
    rgba: tuple[float, float, float, float] | None = DEFAULT_RGBA
    mass: float | None = 0.0
    collision: str = "primitive"
    mesh: str | None = None
    mesh_ref: str = ""
    scale: tuple[float, float, float] = (1.0, 1.0, 1.0)
    collision_file: str | None = None

    @property
    def height(self) -> float:
        """Top of a primitive above its origin (m); NaN for a mesh."""
        if self.kind == "box":
            return self.size[2]
        if self.kind == "cylinder":
            return self.size[1]
        if self.kind == "sphere":
            return 2 * self.size[0]
        return math.nan

    def volume(self) -> float:
        """Volume of a primitive (m³); meshes: see :mod:`.body_urdf`."""
        if self.kind == "box":
            return self.size[0] * self.size[1] * self.size[2]
        if self.kind == "cylinder":
            return math.pi * self.size[0] ** 2 * self.size[1]
        if self.kind == "sphere":
            return 4.0 / 3.0 * math.pi * self.size[0] ** 3
        raise ValueError("the volume of a mesh comes from its collision geometry")


def body_kind(entry: Mapping[str, Any], key: str) -> str:
    """Which of :data:`BODY_KINDS` a (checked) body entry gives; exactly one must be."""
    given = [k for k in BODY_KINDS if entry.get(k) is not None]
    if len(given) != 1:
        got = ", ".join(given) if given else "none"
        raise ParamError(key, f"give exactly one of {', '.join(BODY_KINDS)} (got: {got})")
    return given[0]


def check_urdf_entry(entry: Mapping[str, Any], key: str) -> float:
    """The uniform ``globalScaling`` of a URDF body; fields only shapes take are refused."""
    for field in ("color", "mass", "collision"):
        if entry.get(field) is not None:
            raise ParamError(f"{key}.{field}", "applies to primitive and mesh bodies; a URDF "
                                               "body's colours, masses and collision are in "
                                               "its URDF")
    scale = entry["scale"]
    if isinstance(scale, list):
        if len(set(scale)) != 1:
            raise ParamError(f"{key}.scale", "a URDF body is scaled uniformly: give one number")
        scale = scale[0]
    return float(scale)


def _scale3(value: Any, key: str) -> tuple[float, float, float]:
    if isinstance(value, list):
        if len(value) != 3:
            raise ParamError(key, f"expected one number or 3 (x y z), got {len(value)}")
        return (float(value[0]), float(value[1]), float(value[2]))
    return (float(value),) * 3  # type: ignore[return-value]


def shape_from_entry(
    entry: Mapping[str, Any], key: str, kind: str, *, source: str = ""
) -> ShapeSpec:
    """The :class:`ShapeSpec` of a checked primitive or mesh body entry.

    Args:
        entry: the body's parameters as the scene checker filled them in.
        key: its key path below the domain's params, e.g. ``bodies[2]``.
        kind: :func:`body_kind` of it (not ``urdf``).
        source: the scene file, for mesh paths relative to its folder.

    Raises:
        ParamError: naming the offending field (``bodies[2].mesh``, ...).
    """
    movable = bool(entry["movable"])
    rgba = None if entry.get("color") is None else tuple(float(v) for v in entry["color"])
    mass = entry.get("mass")
    if movable and mass is not None and mass <= 0:
        raise ParamError(f"{key}.mass", "a movable body needs a mass > 0 (kg)")
    collision = entry.get("collision")
    if kind != "mesh":
        scale = entry["scale"]
        if scale != 1.0:
            raise ParamError(f"{key}.scale", f"a {kind} is not scaled: give its sizes")
        if collision is not None:
            raise ParamError(f"{key}.collision", f"a {kind} collides as itself; collision "
                                                 f"applies to mesh bodies")
        value = entry[kind]
        if kind == "box":
            size = tuple(float(v) for v in value)
        elif kind == "cylinder":
            size = (float(value["radius"]), float(value["length"]))
        else:
            size = (float(value["radius"]),)
        shape = ShapeSpec(kind, size, rgba or DEFAULT_RGBA)
        if mass is None:
            mass = DEFAULT_DENSITY * shape.volume() if movable else 0.0
        return replace(shape, mass=float(mass))
    if collision is None:
        collision = "hull" if movable else "mesh"
    if movable and collision == "mesh":
        raise ParamError(f"{key}.collision", "a movable body needs a convex collision shape: "
                                             "hull or decomposition (pybullet collides concave "
                                             "meshes only as static bodies)")
    ref = entry["mesh"]
    try:
        path = resolve_mesh(ref, source=source)
    except (FileNotFoundError, ValueError) as exc:
        raise ParamError(f"{key}.mesh", f"cannot read mesh {ref!r}: {exc}") from None
    return ShapeSpec(
        "mesh",
        (),
        rgba,
        None if mass is None and movable else float(mass or 0.0),
        collision,
        str(path),
        ref,
        _scale3(entry["scale"], f"{key}.scale"),
    )


def resolve_mesh(ref: str, *, source: str = "", repo_root: Path = REPO_ROOT) -> Path:
    """Absolute path of the mesh file a scene names.

    ``ref`` is ``pybullet_data:<path inside pybullet_data>``, ``assets:<name>``
    (``<repo_root>/assets/objects/<name>/<name>.obj``), an absolute path, or a
    path relative to the scene file's folder or else to ``repo_root``.

    Raises:
        FileNotFoundError: no such file (naming where it was looked for).
        ValueError: not one of the :data:`MESH_SUFFIXES`.
    """
    if ref.startswith("pybullet_data:"):
        import pybullet_data

        candidates = [Path(pybullet_data.getDataPath()) / ref.removeprefix("pybullet_data:")]
    elif ref.startswith("assets:"):
        name = ref.removeprefix("assets:")
        candidates = [Path(repo_root) / "assets" / "objects" / name / f"{name}.obj"]
    elif os.path.isabs(ref):
        candidates = [Path(ref)]
    else:
        candidates = []
        if source and os.path.isfile(source):
            candidates.append(Path(source).resolve().parent / ref)
        candidates.append(Path(repo_root) / ref)
    suffix = candidates[0].suffix.lower()
    if suffix not in MESH_SUFFIXES:
        raise ValueError(f"unsupported mesh format {suffix or '(no extension)'!r} "
                         f"(use {', '.join(MESH_SUFFIXES)})")
    for path in candidates:
        if path.is_file():
            return path.resolve()
    tried = " or ".join(str(p) for p in dict.fromkeys(candidates))
    raise FileNotFoundError(f"no such file ({tried})")


def shape_record(shape: ShapeSpec, path_text: Any) -> dict[str, Any]:
    """The ``"shape"`` entry of a body in the solution JSON (plain data).

    ``path_text`` turns an absolute path into the text the JSON holds
    (repo-relative inside the repository). Sizes are metres, mass kg, colour
    RGBA 0..1; ``origin`` is ``bottom`` (primitives: the bottom centre) or
    ``mesh`` (the mesh file's frame).
    """
    out: dict[str, Any] = {"kind": shape.kind}
    if shape.kind == "box":
        out["size"] = list(shape.size)
    elif shape.kind == "cylinder":
        out["radius"], out["length"] = shape.size
    elif shape.kind == "sphere":
        out["radius"] = shape.size[0]
    else:
        out["mesh"] = path_text(shape.mesh)
        out["scale"] = list(shape.scale)
    out["origin"] = "mesh" if shape.kind == "mesh" else "bottom"
    out["color"] = None if shape.rgba is None else list(shape.rgba)
    out["mass"] = shape.mass
    out["collision"] = shape.collision
    if shape.collision_file is not None:
        out["collision_file"] = path_text(shape.collision_file)
    return out
