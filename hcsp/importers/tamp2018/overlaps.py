"""Movable objects the XML puts in one another at the start, moved apart (a repair).

Some scenes give two objects (nearly) the same pose — clutter's ``stick_red11`` and
``stick_blue7`` stand at the same point — so the start state is one no robot could
be in: grasping either encloses the other, and lifting it is a collision forever.
The importer repairs this as it repairs the PDDL files, and says so: of each
overlapping pair it moves the object the goal does not name (else the later one in
the file) the least distance on the ground plane to where its box is clear of every
other object and still over what it stood on.

Boxes are world axis-aligned bounding boxes of the meshes; two overlap when their
intersection holds more than :data:`OVERLAP_FRACTION` of the smaller box (objects
side by side touch without overlapping) and the XML does not declare one resting
on the other (``attachments``: Hanoi's discs nest). The moved one keeps
:data:`CLEAR_GAP_M` from every other box.
"""

from __future__ import annotations

import dataclasses
import functools
import math
from collections.abc import Collection
from pathlib import Path

import numpy as np

from hcsp.importers.tamp2018.xml_scene import XmlObject, XmlScene

#: an intersection above this fraction of the smaller box's volume is an overlap
OVERLAP_FRACTION = 0.1
#: displacements tried: 1 cm steps up to this radius (m), in 24 directions
SEARCH_RADIUS_M = 0.3
#: an object stands on a body whose box top is within this of its box bottom (m)
SUPPORT_GAP_M = 0.01
#: a moved object keeps this far (m) from every other box: room for a finger
CLEAR_GAP_M = 0.03


@functools.lru_cache(maxsize=64)
def _vertices(path: Path) -> np.ndarray:
    """The vertices ``(n, 3)`` of a mesh file (objects share meshes: read each once)."""
    import trimesh

    return np.asarray(trimesh.load(str(path), force="mesh").vertices)


def _box(obj: XmlObject) -> np.ndarray:
    """The world AABB ``[[xmin, ymin, zmin], [xmax, ymax, zmax]]`` of ``obj``'s mesh."""
    points = _vertices(obj.geom) @ obj.T_world_obj[:3, :3].T + obj.T_world_obj[:3, 3]
    return np.array([points.min(axis=0), points.max(axis=0)])


def _overlap(a: np.ndarray, b: np.ndarray) -> float:
    """Intersection volume of boxes ``a`` and ``b`` over the smaller one's volume."""
    sides = np.minimum(a[1], b[1]) - np.maximum(a[0], b[0])
    if np.any(sides <= 0):
        return 0.0
    smaller = min(float(np.prod(a[1] - a[0])), float(np.prod(b[1] - b[0])))
    return float(np.prod(sides)) / max(smaller, 1e-12)


def _support(name: str, boxes: dict[str, np.ndarray]) -> str | None:
    """The body whose box top meets ``name``'s box bottom under its centre, if any."""
    box = boxes[name]
    centre = (box[0, :2] + box[1, :2]) / 2
    for other, b in boxes.items():
        if other != name and abs(b[1, 2] - box[0, 2]) <= SUPPORT_GAP_M \
                and np.all(b[0, :2] <= centre) and np.all(centre <= b[1, :2]):
            return other
    return None


def _clear_spot(name: str, boxes: dict[str, np.ndarray]) -> np.ndarray | None:
    """The smallest ground-plane shift (m, 2-vector) that clears ``name``'s box of every
    other box (its support excepted, the box kept over the support); None if none."""
    support = _support(name, boxes)
    box = boxes[name]
    for r in np.arange(0.01, SEARCH_RADIUS_M + 1e-9, 0.01):
        for k in range(24):
            shift = r * np.array([math.cos(k * math.pi / 12), math.sin(k * math.pi / 12)])
            moved = box + np.array([[*shift, 0.0]])
            if support is not None and not (np.all(boxes[support][0, :2] <= moved[0, :2])
                                            and np.all(moved[1, :2] <= boxes[support][1, :2])):
                continue
            grown = moved + np.array([[-CLEAR_GAP_M] * 2 + [0.0], [CLEAR_GAP_M] * 2 + [0.0]])
            if all(_overlap(grown, b) == 0.0 for o, b in boxes.items()
                   if o not in (name, support)):
                return shift
    return None


def separate_overlaps(scene: XmlScene, goal_objects: Collection[str],
                      xml: Path | str) -> list[str]:
    """Move apart the movable objects of ``scene`` that overlap at the start (in place);
    one line per move, naming the file and element, for the repairs list."""
    boxes = {name: _box(o) for name, o in scene.objects.items()}
    changes: list[str] = []
    names = list(scene.objects)
    for i, a in enumerate(names):
        for b in names[i + 1:]:
            oa, ob = scene.objects[a], scene.objects[b]
            if not (oa.movable and ob.movable) or a in ob.attachments or b in oa.attachments:
                continue  # a stack the XML declares is no overlap
            if _overlap(boxes[a], boxes[b]) <= OVERLAP_FRACTION:
                continue
            move, keep = (a, b) if a not in goal_objects and b in goal_objects else (b, a)
            obj = scene.objects[move]
            if obj.attachments:
                changes.append(f"{xml}: obj[{move}]/pose: overlaps {keep} at the start with "
                               f"objects resting on it: left as it is")
                continue
            shift = _clear_spot(move, boxes)
            if shift is None:
                changes.append(f"{xml}: obj[{move}]/pose: overlaps {keep} at the start and no "
                               f"clear spot within {SEARCH_RADIUS_M:g} m: left as it is")
                continue
            T = obj.T_world_obj.copy()
            T[:2, 3] += shift
            scene.objects[move] = dataclasses.replace(obj, T_world_obj=T)
            boxes[move] = boxes[move] + np.array([[*shift, 0.0]])
            changes.append(f"{xml}: obj[{move}]/pose: overlapped {keep} at the start (at "
                           f"x {obj.T_world_obj[0, 3]:.3f}, y {obj.T_world_obj[1, 3]:.3f}): "
                           f"moved {np.linalg.norm(shift) * 100:.0f} cm to x {T[0, 3]:.3f}, "
                           f"y {T[1, 3]:.3f}")
    return changes
