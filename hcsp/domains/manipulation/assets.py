"""Object models (glass, plate, block, bin) built with trimesh, and model lookup.

Every object is one link whose frame — the *origin* of the model — is at the
centre of its bottom face, z up, so an object standing on a surface at height
``h`` has the pose ``(x, y, h, 0, 0, 0, 1)``. Each generator returns the visual
mesh (metres); :func:`write_assets` writes ``<name>/<name>.obj`` and
``<name>/<name>.urdf`` (visual = the OBJ, referenced by relative filename;
collision = convex primitives; mass and inertia from the mesh). The committed
files under ``assets/objects/`` are exactly what :func:`write_assets` writes
(a test regenerates and compares them byte for byte); regenerate with
``python -m hcsp.domains.manipulation.assets``.

Scene files name models as ``pybullet_data:table/table.urdf`` (a file inside
the installed ``pybullet_data``), ``assets:glass`` (``assets/objects/glass/
glass.urdf``) or a repository-relative path: see :func:`resolve_urdf`.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import trimesh

REPO_ROOT = Path(__file__).resolve().parents[3]
#: The committed object models: ``assets/objects`` of the repository.
ASSETS_DIR = REPO_ROOT / "assets" / "objects"

# dimensions (metres)
GLASS_RADIUS, GLASS_HEIGHT, GLASS_WALL, GLASS_BOTTOM = 0.03, 0.12, 0.003, 0.008
PLATE_RADIUS, PLATE_THICKNESS = 0.11, 0.02
BLOCK_SIZE = 0.05
BIN_SIZE, BIN_WALL = (0.40, 0.30, 0.25), 0.01
_SECTIONS = 48  # facets around revolved shapes


@dataclass(frozen=True)
class _Primitive:
    """A collision primitive: ``kind`` box (size x y z) or cylinder (radius, length)."""

    kind: str
    dims: tuple[float, ...]
    xyz: tuple[float, float, float]


@dataclass(frozen=True)
class _Model:
    mesh: trimesh.Trimesh
    collision: tuple[_Primitive, ...]
    mass: float  # kg
    rgba: tuple[float, float, float, float]


def glass_mesh() -> trimesh.Trimesh:
    """A tumbler: outer radius 0.03 m, height 0.12 m, 3 mm wall, 8 mm bottom, open top.

    Origin at the centre of the bottom face, z up along the axis.
    """
    r, h, w, b = GLASS_RADIUS, GLASS_HEIGHT, GLASS_WALL, GLASS_BOTTOM
    profile = [[0, 0], [r, 0], [r, h], [r - w, h], [r - w, b], [0, b]]
    return trimesh.creation.revolve(np.array(profile, dtype=float), sections=_SECTIONS)


def plate_mesh() -> trimesh.Trimesh:
    """A shallow plate: radius 0.11 m, 0.02 m overall, a 6 mm floor rising to a rim.

    Origin at the centre of the bottom face, z up.
    """
    r, t = PLATE_RADIUS, PLATE_THICKNESS
    profile = [[0, 0], [0.08, 0], [r, t * 0.8], [r, t], [r - 0.006, t], [0.076, 0.006], [0, 0.006]]
    return trimesh.creation.revolve(np.array(profile, dtype=float), sections=_SECTIONS)


def block_mesh() -> trimesh.Trimesh:
    """A 0.05 m cube; origin at the centre of the bottom face, z up."""
    s = BLOCK_SIZE
    return trimesh.creation.box(extents=(s, s, s), transform=_translation(0, 0, s / 2))


def _bin_boxes() -> tuple[_Primitive, ...]:
    """Bottom and four walls of the bin, as boxes (size, centre) in the bin frame."""
    sx, sy, sz = BIN_SIZE
    w = BIN_WALL
    wall_h = sz - w
    zc = w + wall_h / 2
    return (
        _Primitive("box", (sx, sy, w), (0.0, 0.0, w / 2)),
        _Primitive("box", (sx, w, wall_h), (0.0, (sy - w) / 2, zc)),
        _Primitive("box", (sx, w, wall_h), (0.0, -(sy - w) / 2, zc)),
        _Primitive("box", (w, sy - 2 * w, wall_h), ((sx - w) / 2, 0.0, zc)),
        _Primitive("box", (w, sy - 2 * w, wall_h), (-(sx - w) / 2, 0.0, zc)),
    )


def bin_mesh() -> trimesh.Trimesh:
    """An open box 0.40 × 0.30 × 0.25 m with 0.01 m walls and bottom.

    Origin at the centre of the bottom face, z up; the opening faces +z.
    The mesh is the five non-overlapping boxes of the collision model.
    """
    parts = [
        trimesh.creation.box(extents=b.dims, transform=_translation(*b.xyz)) for b in _bin_boxes()
    ]
    return trimesh.util.concatenate(parts)


def _translation(x: float, y: float, z: float) -> np.ndarray:
    T = np.eye(4)
    T[:3, 3] = (x, y, z)
    return T


def _models() -> dict[str, _Model]:
    gh, pr, pt, bs = GLASS_HEIGHT, PLATE_RADIUS, PLATE_THICKNESS, BLOCK_SIZE
    return {
        "glass": _Model(
            glass_mesh(),
            (_Primitive("cylinder", (GLASS_RADIUS, gh), (0.0, 0.0, gh / 2)),),
            0.20,
            (0.70, 0.85, 0.95, 0.6),
        ),
        "plate": _Model(
            plate_mesh(),
            (_Primitive("cylinder", (pr, pt), (0.0, 0.0, pt / 2)),),
            0.35,
            (0.95, 0.95, 0.92, 1.0),
        ),
        "block": _Model(
            block_mesh(),
            (_Primitive("box", (bs, bs, bs), (0.0, 0.0, bs / 2)),),
            0.09,
            (0.80, 0.25, 0.20, 1.0),
        ),
        "bin": _Model(bin_mesh(), _bin_boxes(), 1.20, (0.30, 0.45, 0.65, 1.0)),
    }


#: Names of the generated object models.
ASSET_NAMES: tuple[str, ...] = ("bin", "block", "glass", "plate")


# -- writing ---------------------------------------------------------------------


def num_text(v: float) -> str:
    """A fixed, platform-independent spelling of a float (no ``-0``)."""
    text = f"{round(float(v), 9) + 0.0:.9g}"
    return "0" if text in ("-0", "0") else text


def obj_text(mesh: trimesh.Trimesh, *, name: str) -> str:
    """Wavefront OBJ text of ``mesh``: vertices (m, 6 decimals) and triangles, no normals."""
    lines = [f"# {name}: generated by hcsp.domains.manipulation.assets (metres, z up)", f"o {name}"]
    verts = np.round(np.asarray(mesh.vertices, dtype=float), 6) + 0.0
    lines += [f"v {x:.6f} {y:.6f} {z:.6f}" for x, y, z in verts]
    lines += [f"f {a + 1} {b + 1} {c + 1}" for a, b, c in np.asarray(mesh.faces)]
    return "\n".join(lines) + "\n"


def _inertia(model: _Model) -> tuple[np.ndarray, np.ndarray]:
    """Centre of mass (m) and inertia tensor about it (kg m²) for the model's mass."""
    mesh = model.mesh.copy()
    mesh.density = model.mass / mesh.volume
    com = np.asarray(mesh.center_mass, dtype=float)
    inertia = np.asarray(mesh.moment_inertia, dtype=float)
    scale = np.abs(inertia).max()
    inertia = np.where(np.abs(inertia) < 1e-9 * scale, 0.0, inertia)
    com = np.where(np.abs(com) < 1e-12, 0.0, com)
    return com, inertia


def urdf_text(name: str, model: _Model) -> str:
    """URDF text of one object model (visual mesh ``<name>.obj`` beside the URDF)."""
    robot = ET.Element("robot", name=name)
    robot.append(ET.Comment(" generated by hcsp.domains.manipulation.assets; "
                            "origin: bottom centre "))
    link = ET.SubElement(robot, "link", name="base_link")
    com, inertia = _inertia(model)
    inertial = ET.SubElement(link, "inertial")
    ET.SubElement(inertial, "origin", rpy="0 0 0", xyz=" ".join(num_text(v) for v in com))
    ET.SubElement(inertial, "mass", value=num_text(model.mass))
    keys = {
        "ixx": (0, 0),
        "ixy": (0, 1),
        "ixz": (0, 2),
        "iyy": (1, 1),
        "iyz": (1, 2),
        "izz": (2, 2),
    }
    ET.SubElement(inertial, "inertia", {k: num_text(inertia[i, j]) for k, (i, j) in keys.items()})
    visual = ET.SubElement(link, "visual")
    ET.SubElement(visual, "origin", rpy="0 0 0", xyz="0 0 0")
    ET.SubElement(ET.SubElement(visual, "geometry"), "mesh", filename=f"{name}.obj")
    material = ET.SubElement(visual, "material", name=f"{name}_color")
    ET.SubElement(material, "color", rgba=" ".join(num_text(v) for v in model.rgba))
    for prim in model.collision:
        collision = ET.SubElement(link, "collision")
        ET.SubElement(collision, "origin", rpy="0 0 0", xyz=" ".join(num_text(v) for v in prim.xyz))
        geometry = ET.SubElement(collision, "geometry")
        if prim.kind == "box":
            ET.SubElement(geometry, "box", size=" ".join(num_text(v) for v in prim.dims))
        else:
            ET.SubElement(
                geometry, "cylinder", radius=num_text(prim.dims[0]), length=num_text(prim.dims[1])
            )
    ET.indent(robot, space="  ")
    return '<?xml version="1.0" ?>\n' + ET.tostring(robot, encoding="unicode") + "\n"


def write_assets(out_dir: Path) -> list[Path]:
    """Write every object model under ``out_dir/<name>/``; the written paths, sorted.

    Deterministic: the same code and library versions write the same bytes.
    """
    out_dir = Path(out_dir)
    written: list[Path] = []
    for name, model in _models().items():
        folder = out_dir / name
        folder.mkdir(parents=True, exist_ok=True)
        obj = folder / f"{name}.obj"
        urdf = folder / f"{name}.urdf"
        with open(obj, "w", encoding="utf-8", newline="\n") as f:
            f.write(obj_text(model.mesh, name=name))
        with open(urdf, "w", encoding="utf-8", newline="\n") as f:
            f.write(urdf_text(name, model))
        written += [obj, urdf]
    return sorted(written)


# -- lookup ----------------------------------------------------------------------


def asset_urdf(name: str) -> str:
    """Absolute path of the committed URDF of the object model ``name``."""
    if name not in ASSET_NAMES:
        raise ValueError(f"unknown object model {name!r}; known: {', '.join(ASSET_NAMES)}")
    path = ASSETS_DIR / name / f"{name}.urdf"
    if not path.is_file():
        raise FileNotFoundError(f"object model {name!r} is missing: {path}")
    return str(path)


def pybullet_data_dir() -> Path:
    import pybullet_data

    return Path(pybullet_data.getDataPath())


def resolve_urdf(ref: str, *, repo_root: Path) -> str:
    """Absolute path of the model a scene file refers to.

    ``ref`` is ``pybullet_data:<path inside pybullet_data>``, ``assets:<name>``
    (``<repo_root>/assets/objects/<name>/<name>.urdf``) or a path relative to
    ``repo_root`` (an absolute path is taken as is).

    Raises:
        FileNotFoundError: the referenced file does not exist (one line naming ``ref``).
    """
    if ref.startswith("pybullet_data:"):
        path = pybullet_data_dir() / ref.removeprefix("pybullet_data:")
    elif ref.startswith("assets:"):
        name = ref.removeprefix("assets:")
        path = Path(repo_root) / "assets" / "objects" / name / f"{name}.urdf"
    else:
        path = Path(repo_root) / ref
    if not path.is_file():
        raise FileNotFoundError(f"model {ref!r} not found: {path} does not exist")
    return str(path.resolve())


def urdf_mesh_files(urdf: str | Path) -> list[Path]:
    """The mesh files a URDF references, resolved as pybullet does.

    Absolute names are taken as is; ``package://x`` and relative names are
    relative to the URDF's directory.

    Raises:
        FileNotFoundError: the URDF or one of its meshes is missing (naming the file).
    """
    urdf = Path(urdf)
    if not urdf.is_file():
        raise FileNotFoundError(f"URDF file not found: {urdf}")
    try:
        root = ET.parse(urdf).getroot()
    except ET.ParseError as exc:
        raise ValueError(f"{urdf}: not valid XML ({exc})") from None
    meshes: list[Path] = []
    for mesh in root.iter("mesh"):
        fname = mesh.get("filename", "")
        path = Path(fname.removeprefix("package://"))
        if not path.is_absolute():
            path = urdf.parent / path
        if not path.is_file():
            raise FileNotFoundError(f"{urdf}: mesh file {fname!r} not found ({path})")
        meshes.append(path)
    return meshes


if __name__ == "__main__":  # pragma: no cover - regeneration entry point
    for written_path in write_assets(ASSETS_DIR):
        print(written_path)
