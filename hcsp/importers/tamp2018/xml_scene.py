"""The benchmark's XML scene, read into plain data.

The format, as far as the files show (the benchmark's README): ``<problem>``
holds ``<objects>`` with one ``<obj>`` each and ``<robots>``. An object has a
``name``, a ``geom`` (an OBJ file in the problem's meshes folder), a ``pose``
(12 numbers: a 3 x 4 ``[R | t]`` matrix, row-major, world frame, metres), a
``moveable`` flag, optional ``<grasps>`` (``<gc type=...>`` with a 3 x 4
``template``, the hand in the object's frame, and an ``axis`` of the object
about which the template may turn), an optional ``<sssp>`` (a box
``xmin..xmax, ymin..ymax, zmin..zmax`` in the object's frame where others may
be placed; a point when min = max), optional ``<sop>`` stable placements (a
3 x 3 rotation ``template``, an ``axis`` and a ``distance``) and optional
``<attachments>`` (names of the objects resting on it at the start). A robot
has a ``basepose`` (3 x 4), ``movebase``, ``torso`` and arm joint values.

Anything malformed is a :class:`XmlSceneError` naming the file and the
element (``obj[disc2]/pose``).
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np


class XmlSceneError(ValueError):
    """A benchmark XML that cannot be read: ``file: element: what``."""

    def __init__(self, path: Path | str, element: str, message: str) -> None:
        self.path, self.element, self.message = str(path), element, message
        super().__init__(f"{path}: {element}: {message}")


@dataclass(frozen=True)
class GraspTemplate:
    """A continuous set of grasps: ``T_obj_hand`` turned about ``axis`` (object frame).

    ``T_obj_hand`` is 4 x 4 in the benchmark's hand convention (the PR2
    gripper: x the approach direction, fingers closing along y).
    """

    kind: str
    T_obj_hand: np.ndarray
    axis: np.ndarray


@dataclass(frozen=True)
class StablePlacement:
    """A stable placement: rotation ``R`` (3 x 3) turned about ``axis``, lifted ``distance`` m."""

    R: np.ndarray
    axis: np.ndarray
    distance: float


@dataclass(frozen=True)
class XmlObject:
    """One ``<obj>``: its mesh, world pose (4 x 4), and what may be done with it."""

    name: str
    geom: Path
    T_world_obj: np.ndarray
    movable: bool
    grasps: tuple[GraspTemplate, ...] = ()
    #: placement box ``(lo, hi)``, each a 3-vector in the object's frame (m), or None
    region: tuple[np.ndarray, np.ndarray] | None = None
    placements: tuple[StablePlacement, ...] = ()
    attachments: tuple[str, ...] = ()


@dataclass(frozen=True)
class XmlRobot:
    """The authors' robot: ``T_world_base`` (4 x 4), whether the base may move, torso (m)."""

    name: str
    T_world_base: np.ndarray
    movebase: bool
    torso: float


@dataclass
class XmlScene:
    """A whole XML scene: objects by name (in file order) and the robots."""

    path: Path
    objects: dict[str, XmlObject] = field(default_factory=dict)
    robots: list[XmlRobot] = field(default_factory=list)


def _numbers(el: ET.Element | None, n: int, path: Path, where: str) -> np.ndarray:
    if el is None:
        raise XmlSceneError(path, where, "missing")
    try:
        values = [float(v) for v in (el.text or "").split()]
    except ValueError:
        raise XmlSceneError(path, where, f"not numbers: {(el.text or '').strip()!r}") from None
    if len(values) != n:
        raise XmlSceneError(path, where, f"{len(values)} numbers, expected {n}")
    if not np.all(np.isfinite(values)):
        raise XmlSceneError(path, where, "not finite")
    return np.asarray(values, dtype=float)


def _frame(el: ET.Element | None, path: Path, where: str) -> np.ndarray:
    """A 4 x 4 transform from 12 numbers (3 x 4 row-major), its rotation checked."""
    T = np.eye(4)
    T[:3, :4] = _numbers(el, 12, path, where).reshape(3, 4)
    R = T[:3, :3]
    if not np.allclose(R @ R.T, np.eye(3), atol=2e-3) or np.linalg.det(R) < 0:
        raise XmlSceneError(path, where, "the 3 x 3 part is not a rotation")
    u, _, vt = np.linalg.svd(R)
    T[:3, :3] = u @ vt
    return T


def _axis(el: ET.Element | None, path: Path, where: str) -> np.ndarray:
    a = _numbers(el, 3, path, where)
    norm = float(np.linalg.norm(a))
    if norm < 1e-9:
        raise XmlSceneError(path, where, "a zero axis")
    return a / norm


def _text(el: ET.Element, tag: str, path: Path, where: str) -> str:
    child = el.find(tag)
    if child is None or not (child.text or "").strip():
        raise XmlSceneError(path, f"{where}/{tag}", "missing")
    return (child.text or "").strip()


def _flag(el: ET.Element, tag: str, path: Path, where: str, default: bool) -> bool:
    child = el.find(tag)
    if child is None:
        return default
    value = (child.text or "").strip().lower()
    if value not in ("true", "false"):
        raise XmlSceneError(path, f"{where}/{tag}", f"{value!r} is not true or false")
    return value == "true"


def _region(el: ET.Element | None, path: Path, where: str) -> tuple[np.ndarray, np.ndarray] | None:
    if el is None:
        return None
    lo, hi = [], []
    for axis in "xyz":
        for bound, out in (("min", lo), ("max", hi)):
            out.append(float(_numbers(el.find(f"{axis}{bound}"), 1, path,
                                      f"{where}/sssp/{axis}{bound}")[0]))
    lo_a, hi_a = np.asarray(lo), np.asarray(hi)
    if np.any(lo_a > hi_a):
        raise XmlSceneError(path, f"{where}/sssp", "a min is above its max")
    return lo_a, hi_a


def _object(el: ET.Element, index: int, path: Path, meshes: Path) -> XmlObject:
    name = _text(el, "name", path, f"obj #{index + 1}")
    where = f"obj[{name}]"
    geom = meshes / _text(el, "geom", path, where)
    grasps = []
    for i, gc in enumerate(el.iterfind("grasps/gc")):
        at = f"{where}/grasps/gc[{i + 1}]"
        grasps.append(GraspTemplate(gc.get("type", ""), _frame(gc.find("template"), path,
                                                               f"{at}/template"),
                                    _axis(gc.find("axis"), path, f"{at}/axis")))
    placements = []
    for i, sop in enumerate(el.iterfind("sop")):
        at = f"{where}/sop[{i + 1}]"
        R = _numbers(sop.find("template"), 9, path, f"{at}/template").reshape(3, 3)
        if not np.allclose(R @ R.T, np.eye(3), atol=2e-3):
            raise XmlSceneError(path, f"{at}/template", "not a rotation")
        dist = sop.find("distance")
        placements.append(StablePlacement(
            R, _axis(sop.find("axis"), path, f"{at}/axis"),
            0.0 if dist is None else float(_numbers(dist, 1, path, f"{at}/distance")[0])))
    attachments = tuple((n.text or "").strip() for n in el.iterfind("attachments/name"))
    return XmlObject(
        name=name, geom=geom, T_world_obj=_frame(el.find("pose"), path, f"{where}/pose"),
        movable=_flag(el, "moveable", path, where, default=False), grasps=tuple(grasps),
        region=_region(el.find("sssp"), path, where), placements=tuple(placements),
        attachments=attachments)


def read_scene(path: Path | str, *, meshes: Path | str | None = None) -> XmlScene:
    """Read a benchmark XML scene.

    Args:
        path: the ``.xml`` file.
        meshes: the folder the ``geom`` names resolve in; default: the
            problem's ``*_meshes`` folder (the only folder beside the XML, or
            beside its parent folder, whose name ends in ``_meshes``).
    """
    path = Path(path)
    try:
        root = ET.parse(path).getroot()
    except FileNotFoundError:
        raise XmlSceneError(path, "file", "not found") from None
    except ET.ParseError as exc:
        raise XmlSceneError(path, f"line {exc.position[0]}",
                            f"not well-formed XML: {exc}") from None
    if root.tag != "problem":
        raise XmlSceneError(path, root.tag, "the root element is not <problem>")
    folder = Path(meshes) if meshes is not None else _meshes_folder(path)
    scene = XmlScene(path)
    objects = root.findall("objects/obj")
    if not objects:
        raise XmlSceneError(path, "objects", "no <obj> elements")
    for i, el in enumerate(objects):
        obj = _object(el, i, path, folder)
        if obj.name in scene.objects:
            raise XmlSceneError(path, f"obj[{obj.name}]", "a second object of this name")
        scene.objects[obj.name] = obj
    for obj in scene.objects.values():
        for other in obj.attachments:
            if other not in scene.objects:
                raise XmlSceneError(path, f"obj[{obj.name}]/attachments",
                                    f"{other!r} is no object of the scene")
    for i, el in enumerate(root.findall("robots/robot")):
        name = (el.findtext("name") or f"robot {i + 1}").strip()
        torso = el.find("torso")
        scene.robots.append(XmlRobot(
            name, _frame(el.find("basepose"), path, f"robot[{name}]/basepose"),
            _flag(el, "movebase", path, f"robot[{name}]", default=True),
            0.0 if torso is None else float(_numbers(torso, 1, path, f"robot[{name}]/torso")[0])))
    return scene


def _meshes_folder(xml: Path) -> Path:
    for folder in (xml.parent, xml.parent.parent):
        found = sorted(p for p in folder.glob("*_meshes") if p.is_dir())
        if len(found) == 1:
            return found[0]
    return xml.parent
