"""Where the builder may read and write scene files, and writing them.

Paths the user types are relative to the project folder (the repository,
or ``Workbench(project_dir=...)``) and must stay inside it — after
resolving ``..`` and symbolic links — unless the workbench was started
with ``hcsp app --allow-save-anywhere``. A saved file is
:func:`hcsp.scene.dump_scene` of the draft's plain data (``yaml.safe_dump``:
no code, no pickles, no Python tags) and is checked to load back equal
before it replaces anything.
"""

from __future__ import annotations

import os
import tempfile
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import yaml

from hcsp.scene import dump_scene
from hcsp.scene.files import parse_scene_text


class PathError(ValueError):
    """A path the builder will not use (one line)."""


@dataclass(frozen=True)
class FilePolicy:
    """Where scene files may be read and written.

    Attributes:
        root: the project folder; relative paths start here.
        anywhere: allow paths outside ``root`` (``--allow-save-anywhere``).
    """

    root: Path
    anywhere: bool = False

    def resolve(self, text: str | os.PathLike[str], *, suffix: str = ".yaml") -> Path:
        """The absolute path ``text`` names.

        Raises:
            PathError: empty, not a ``.yaml``/``.yml`` file, or outside the project.
        """
        raw = str(text).strip()
        if not raw:
            raise PathError("type a scene file path, e.g. scenes/my_scene.yaml")
        path = Path(raw).expanduser()
        if not path.is_absolute():
            path = self.root / path
        path = path.resolve()
        if path.suffix not in (".yaml", ".yml"):
            raise PathError(f"{raw}: a scene file ends in .yaml")
        root = self.root.resolve()
        if not self.anywhere and not path.is_relative_to(root):
            raise PathError(f"{raw}: outside the project folder {root} (start the workbench "
                            "with hcsp app --allow-save-anywhere to allow it)")
        return path

    def shown(self, path: Path) -> str:
        """``path`` as the user would type it (relative to the project when inside)."""
        root = self.root.resolve()
        path = path.resolve()
        return str(path.relative_to(root)) if path.is_relative_to(root) else str(path)


def save_scene_data(data: dict[str, Any], path: Path) -> str:
    """Write scene ``data`` to ``path`` atomically; returns the text written.

    Raises:
        PathError: the folder does not exist or the file cannot be written.
        ValueError: the data would not read back equal (not plain data).
    """
    try:
        text = dump_scene(data)
    except yaml.YAMLError as exc:
        raise ValueError(f"{path}: the scene is not plain data ({exc})") from None
    if parse_scene_text(text, str(path)) != data:
        raise ValueError(f"{path}: the scene would not read back as saved (not plain data)")
    folder = path.parent
    if not folder.is_dir():
        raise PathError(f"{path}: no such folder {folder}")
    tmp = None
    try:
        fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=folder)
        with os.fdopen(fd, "w", encoding="utf-8") as fh:
            fh.write(text)
        os.replace(tmp, path)
        tmp = None
    except OSError as exc:
        raise PathError(f"{path}: cannot write: {exc.strerror or exc}") from None
    finally:
        if tmp is not None:
            Path(tmp).unlink(missing_ok=True)
    return text
