"""URDF models with their visual meshes (yourdfpy): meshes resolved, scaled, light textures.

:func:`load_urdf` is what the workbench's scene view hands to
:class:`viser.extras.ViserUrdf` (and the Rerun recorder logs), for the composed robot and
every body.
"""

from __future__ import annotations

import io
import math
import re
from functools import partial
from pathlib import Path

import numpy as np
import trimesh
import yourdfpy

#: largest texture side (px) sent to the browser.
MAX_TEXTURE_PX = 256

_XML_DECLARATION = re.compile(rb"^\s*<\?xml[^>]*\?>")


def load_urdf(
    path: str | Path, *, scale: float = 1.0, max_texture_px: int | None = MAX_TEXTURE_PX
) -> yourdfpy.URDF:
    """A URDF with its visual meshes, for :class:`ViserUrdf`.

    Mesh filenames resolve relative to the URDF's folder (``package://`` and
    absolute paths too). ``scale`` scales the whole model as pybullet's
    ``globalScaling`` does: joint and visual origins and every geometry.
    Textures are shrunk to at most ``max_texture_px`` a side (None: as they are).
    """
    path = Path(path)
    # pybullet_data's files declare XML version "0.0", which lxml rejects noisily
    text = _XML_DECLARATION.sub(b"", path.read_bytes())
    handler = partial(yourdfpy.filename_handler_magic, dir=str(path.parent))
    kwargs = dict(filename_handler=handler, build_collision_scene_graph=False,
                  load_collision_meshes=False)
    if scale == 1.0:
        urdf = yourdfpy.URDF.load(io.BytesIO(text), load_meshes=True, **kwargs)
    else:
        model = yourdfpy.URDF.load(io.BytesIO(text), build_scene_graph=False, load_meshes=False,
                                   **kwargs).robot
        _scale_model(model, float(scale))
        urdf = yourdfpy.URDF(model, load_meshes=True, **kwargs)
    if max_texture_px is not None and urdf.scene is not None:
        _shrink_textures(urdf.scene, max_texture_px)
    return urdf


def _shrink_textures(scene: trimesh.Scene, max_px: int) -> None:
    """Downscale every texture image above ``max_px`` a side, in place.

    ViserUrdf sends each mesh as a GLB whose PNG textures are re-encoded on
    every build: the Panda's 1024² textures cost seconds; 256² look the same.
    """
    shrunk: dict[int, object] = {}
    for mesh in scene.geometry.values():
        material = getattr(getattr(mesh, "visual", None), "material", None)
        image = getattr(material, "image", None)
        if image is None or max(image.size) <= max_px:
            continue
        if id(image) not in shrunk:
            shrunk[id(image)] = image.reduce(math.ceil(max(image.size) / max_px))
        material.image = shrunk[id(image)]


def _scale_origin(origin: np.ndarray | None, s: float) -> np.ndarray | None:
    if origin is None:
        return None
    out = np.array(origin, dtype=float)
    out[:3, 3] *= s
    return out


def _scale_model(robot: yourdfpy.Robot, s: float) -> None:
    """Scale a parsed URDF model in place by ``s`` (origins and geometry)."""
    for joint in robot.joints:
        joint.origin = _scale_origin(joint.origin, s)
    for link in robot.links:
        for visual in link.visuals:
            visual.origin = _scale_origin(visual.origin, s)
            g = visual.geometry
            if g is None:
                continue
            if g.mesh is not None:
                g.mesh.scale = s if g.mesh.scale is None else np.asarray(g.mesh.scale) * s
            if g.box is not None:
                g.box.size = np.asarray(g.box.size, dtype=float) * s
            if g.cylinder is not None:
                g.cylinder.radius *= s
                g.cylinder.length *= s
            if g.sphere is not None:
                g.sphere.radius *= s
