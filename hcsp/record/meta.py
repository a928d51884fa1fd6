"""The static ``meta/run`` record: what was planned, how, and with which software."""

from __future__ import annotations

import platform
import sys
from importlib import metadata
from pathlib import Path
from typing import Any

from hcsp.record.schema import FORMAT, FORMAT_VERSION
from hcsp.scene.files import dump_scene, parse_scene_text
from hcsp.scene.loader import Scene

#: the distributions whose versions a recording notes.
PACKAGES = ("hcsp", "numpy", "rerun-sdk", "pybullet", "ompl", "yourdfpy", "trimesh", "viser")


def package_versions() -> dict[str, str]:
    """Installed versions of :data:`PACKAGES` (absent ones left out) and Python's."""
    out = {"python": platform.python_version()}
    for name in PACKAGES:
        try:
            out[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            continue
    return out


def scene_text(scene: Scene) -> str:
    """The scene file's own text when it still holds this scene, else the scene as YAML."""
    path = Path(scene.source)
    try:
        text = path.read_text(encoding="utf-8")
        if parse_scene_text(text, scene.source) == scene.data:
            return text
    except Exception:  # not a file, unreadable, or edited since: use the data
        pass
    return dump_scene(scene.data)


def run_meta(scene: Scene, info: dict[str, Any]) -> dict[str, Any]:
    """The JSON-able ``meta/run`` record."""
    return {
        "format": FORMAT,
        "format_version": FORMAT_VERSION,
        "scene_name": scene.name,
        "scene_source": scene.source,
        "scene_text": scene_text(scene),
        "domain": scene.domain,
        **{k: (list(v) if isinstance(v, tuple) else v) for k, v in info.items()},
        "versions": package_versions(),
        "platform": platform.platform(),
        "argv": list(sys.argv),
    }
