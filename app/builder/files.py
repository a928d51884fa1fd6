"""Where the builder may read and write scene files, and writing them.

Paths the user types are relative to the project folder (the repository,
or ``Workbench(project_dir=...)``) and must stay inside it — after
resolving ``..`` and symbolic links — unless the workbench was started
with ``hcsp app --allow-save-anywhere``. A saved file is
:func:`hcsp.scene.dump_scene` of the draft's plain data (``yaml.safe_dump``:
no code, no pickles, no Python tags) and is checked to load back equal
before it replaces anything. Parameters naming files relative to the scene
file (``ParamSpec.ref == "file"``, e.g. a PDDL domain) are rebased when the
scene is saved into another folder (:func:`rebase_file_refs`), so the saved
file names the same files.
"""

from __future__ import annotations

import os
import tempfile
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import yaml

from hcsp.core.params import names_file
from hcsp.scene import ACTIONS, dump_scene
from hcsp.scene.files import parse_scene_text

if TYPE_CHECKING:
    from hcsp_app.builder.model import Hierarchy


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


def rebase_file_refs(hierarchy: Hierarchy, from_dir: Path, to_dir: Path) -> list[str]:
    """Rewrite, in place, every relative file a ``ref="file"`` parameter names in
    ``hierarchy`` from ``from_dir`` (the folder it was relative to) to ``to_dir``
    (relative again, ``/``-separated); absolute paths and inline text stay.
    Returns the new values, in hierarchy order."""
    changed: list[str] = []
    if from_dir.resolve() == to_dir.resolve():
        return changed
    for node in hierarchy:
        for spec in ACTIONS.get(node.type).params:
            value = node.params.get(spec.name)
            if (spec.ref != "file" or not isinstance(value, str) or not names_file(value)
                    or os.path.isabs(value)):
                continue
            target = (from_dir / value).resolve()
            node.params[spec.name] = Path(os.path.relpath(target, to_dir.resolve())).as_posix()
            changed.append(node.params[spec.name])
    return changed
