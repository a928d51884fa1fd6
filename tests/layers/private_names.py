"""Find imports of another module's ``_private`` names in hcsp and the workbench.

A module's ``_name`` is its own business: ``from hcsp.x import _helper`` in
another module, or ``x._helper`` through an imported module, couples the two
through a name that promises nothing. Shared helpers get public names in a
common module. (Dunder names such as ``__version__`` are not private.)
"""

from __future__ import annotations

import ast
from collections.abc import Iterator
from pathlib import Path

REPO = Path(__file__).resolve().parents[2]
#: package folder -> the name it is imported under
PACKAGES = {"hcsp": "hcsp", "app": "hcsp_app"}


def _private(name: str) -> bool:
    return name.startswith("_") and not (name.startswith("__") and name.endswith("__"))


def module_name(path: Path, root: Path = REPO) -> str:
    rel = path.relative_to(root).with_suffix("")
    parts = [PACKAGES[rel.parts[0]], *rel.parts[1:]]
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


def _ours(module: str) -> bool:
    return module.split(".")[0] in PACKAGES.values()


def violations_in(path: Path, root: Path = REPO) -> Iterator[str]:
    """``file:line: what`` for each private name of another module used in ``path``
    (a file under ``root``'s ``hcsp/`` or ``app/``)."""
    me = module_name(path, root)
    tree = ast.parse(path.read_text(), filename=str(path))
    aliases: dict[str, str] = {}  # local name -> one of our modules
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            if not _ours(node.module):
                continue
            for a in node.names:
                if _private(a.name) and node.module != me:
                    yield (f"{path.relative_to(root)}:{node.lineno}: imports "
                           f"{node.module}.{a.name}")
                elif not _private(a.name):
                    aliases[a.asname or a.name] = f"{node.module}.{a.name}"
        elif isinstance(node, ast.Import):
            for a in node.names:
                if _ours(a.name):
                    aliases[a.asname or a.name.split(".")[0]] = (a.asname and a.name) or a.name
    for node in ast.walk(tree):
        if (isinstance(node, ast.Attribute) and _private(node.attr)
                and isinstance(node.value, ast.Name) and node.value.id in aliases):
            target = aliases[node.value.id]
            if target != me and _looks_like_module(target, root):
                yield (f"{path.relative_to(root)}:{node.lineno}: uses "
                       f"{target}.{node.attr}")


def _looks_like_module(dotted: str, root: Path) -> bool:
    """Whether ``dotted`` names one of our modules or packages (not a class)."""
    parts = dotted.split(".")
    folder = {v: k for k, v in PACKAGES.items()}[parts[0]]
    base = root / folder / Path(*parts[1:]) if len(parts) > 1 else root / folder
    return base.with_suffix(".py").is_file() or (base / "__init__.py").is_file()


def all_violations() -> list[str]:
    out: list[str] = []
    for folder in PACKAGES:
        for path in sorted((REPO / folder).rglob("*.py")):
            out.extend(violations_in(path))
    return out


if __name__ == "__main__":
    print("\n".join(all_violations()) or "none")
