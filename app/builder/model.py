"""The hierarchy being edited, as plain data: :class:`ActionNode`, :class:`Hierarchy`,
:class:`SceneDraft`.

A draft is a scene file's data with its ``hierarchy`` held as a tree of
:class:`ActionNode` that the builder edits (add, delete, move, wrap, set a
parameter, rename). Nothing here knows viser or builds a world: a draft turns
back into the scene data (:meth:`SceneDraft.to_data`) that
:func:`hcsp.scene.scene_from_dict` validates and :func:`hcsp.scene.dump_scene`
writes. Loading a scene's data and writing it back gives equal data (only the
file's formatting and comments are lost): every node keeps exactly the keys it
was given, and an edit adds only what it sets.

Which keys of an action mapping hold sub-actions comes from its registered
type's structural :class:`~hcsp.scene.ParamSpec` (``children``: a list,
``child``: one), so every registered type — built-in or a domain's — is
edited the same way.
"""

from __future__ import annotations

import copy
import itertools
from collections.abc import Iterator, Mapping
from dataclasses import dataclass, field
from typing import Any

from hcsp.scene import ACTIONS, ParamSpec

_uids = itertools.count(1)


class EditError(ValueError):
    """An edit that cannot be made (one line, e.g. "sequence 'grasp' has no parent")."""


def structural_specs(type_name: str) -> list[ParamSpec]:
    """The sub-action parameters of a registered action type, in schema order."""
    return [p for p in ACTIONS.get(type_name).params if p.structural]


def plain_specs(type_name: str) -> list[ParamSpec]:
    """The ``params`` entries of a registered action type, in schema order."""
    return [p for p in ACTIONS.get(type_name).params if not p.structural]


@dataclass
class ActionNode:
    """One action mapping of the hierarchy.

    Attributes:
        type: the registered action type's name.
        name: the given name (None: the loader names it ``type@path``).
        params: the ``params`` given, as plain data (defaults are not filled in).
        sub: structural key (``children`` / ``child``) -> sub-actions; an
            ``action`` key (``child``) holds at most one.
        has_params: the mapping had a ``params`` key (kept for round trips).
        uid: identity across edits (not saved).
    """

    type: str
    name: str | None = None
    params: dict[str, Any] = field(default_factory=dict)
    sub: dict[str, list[ActionNode]] = field(default_factory=dict)
    has_params: bool = False
    uid: int = field(default_factory=lambda: next(_uids))

    @classmethod
    def new(cls, type_name: str, params: Mapping[str, Any] | None = None) -> ActionNode:
        """A fresh node of a registered type with no sub-actions yet."""
        if type_name not in ACTIONS:
            raise EditError(ACTIONS.unknown_message(type_name))
        node = cls(type_name, params=dict(params or {}), has_params=bool(params))
        node.sub = {p.name: [] for p in structural_specs(type_name)}
        return node

    @classmethod
    def from_data(cls, data: Mapping[str, Any]) -> ActionNode:
        """A node tree from an action mapping (as validated by the scene loader)."""
        tname = data.get("type")
        if not isinstance(tname, str) or tname not in ACTIONS:
            raise EditError(ACTIONS.unknown_message(tname))
        raw = data.get("params")
        node = cls(tname, name=data.get("name"),
                   params=copy.deepcopy(dict(raw)) if isinstance(raw, Mapping) else {},
                   has_params="params" in data and raw is not None)
        for spec in structural_specs(tname):
            value = data.get(spec.name)
            if value is None:
                node.sub[spec.name] = []
            elif spec.kind == "action":
                node.sub[spec.name] = [cls.from_data(value)]
            else:
                node.sub[spec.name] = [cls.from_data(v) for v in value]
        return node

    def to_data(self) -> dict[str, Any]:
        """The action mapping: ``type``, ``name`` and ``params`` when given, sub-actions."""
        out: dict[str, Any] = {"type": self.type}
        if self.name is not None:
            out["name"] = self.name
        if self.params or self.has_params:
            out["params"] = copy.deepcopy(self.params)
        for spec in structural_specs(self.type):
            kids = self.sub.get(spec.name, [])
            if spec.kind == "action":
                if kids:
                    out[spec.name] = kids[0].to_data()
            else:
                out[spec.name] = [k.to_data() for k in kids]
        return out

    @property
    def is_container(self) -> bool:
        """Has sub-action keys (sequence, parallel, repetition, ...)."""
        return bool(structural_specs(self.type))

    def children(self) -> list[ActionNode]:
        """Every sub-action, in key then list order."""
        return [k for kids in self.sub.values() for k in kids]


@dataclass(frozen=True)
class Row:
    """A node as the tree view lists it (depth-first order)."""

    node: ActionNode
    depth: int
    path: str
    display_name: str
    parent: ActionNode | None


def auto_name(type_name: str, path: str) -> str:
    """The loader's name for an unnamed action at ``path`` (see :mod:`hcsp.scene`)."""
    rel = path.removeprefix("hierarchy").lstrip(".")
    return f"{type_name}@{rel}" if rel else type_name


class Hierarchy:
    """The editable action tree (``root`` None: nothing yet)."""

    def __init__(self, root: ActionNode | None = None) -> None:
        self.root = root

    # -- reading -------------------------------------------------------------------------

    def rows(self) -> list[Row]:
        """Every node depth first, with its depth, key path and shown name."""
        out: list[Row] = []

        def walk(node: ActionNode, depth: int, path: str, parent: ActionNode | None) -> None:
            out.append(Row(node, depth, path, node.name or auto_name(node.type, path), parent))
            for spec in structural_specs(node.type):
                kids = node.sub.get(spec.name, [])
                for i, kid in enumerate(kids):
                    sub = f"{path}.{spec.name}" if spec.kind == "action" else \
                        f"{path}.{spec.name}[{i}]"
                    walk(kid, depth + 1, sub, node)

        if self.root is not None:
            walk(self.root, 0, "hierarchy", None)
        return out

    def __iter__(self) -> Iterator[ActionNode]:
        return (r.node for r in self.rows())

    def find(self, uid: int) -> ActionNode:
        """The node ``uid``; EditError if it is not in the tree."""
        for node in self:
            if node.uid == uid:
                return node
        raise EditError(f"no action #{uid} in the hierarchy")

    def row(self, uid: int) -> Row:
        for r in self.rows():
            if r.node.uid == uid:
                return r
        raise EditError(f"no action #{uid} in the hierarchy")

    def node_at(self, key_path: str) -> ActionNode | None:
        """The deepest node whose mapping holds ``key_path`` (e.g. an error's path)."""
        best: Row | None = None
        for r in self.rows():
            p = r.path
            if key_path == p or key_path.startswith(p + ".") or key_path.startswith(p + "["):
                if best is None or len(p) > len(best.path):
                    best = r
        return None if best is None else best.node

    def _slot(self, uid: int) -> tuple[ActionNode | None, str, int]:
        """(parent, structural key, index) of node ``uid`` (parent None: the root)."""
        if self.root is not None and self.root.uid == uid:
            return None, "", 0
        for node in self:
            for key, kids in node.sub.items():
                for i, kid in enumerate(kids):
                    if kid.uid == uid:
                        return node, key, i
        raise EditError(f"no action #{uid} in the hierarchy")

    # -- edits -----------------------------------------------------------------------------

    def add(self, parent_uid: int | None, type_name: str,
            params: Mapping[str, Any] | None = None) -> ActionNode:
        """Add a new action of ``type_name`` as the last sub-action of ``parent_uid``.

        ``parent_uid`` None sets the root (which must be empty).
        """
        node = ActionNode.new(type_name, params)
        if parent_uid is None:
            if self.root is not None:
                raise EditError("the hierarchy already has a root: select an action to add to")
            self.root = node
            return node
        parent = self.find(parent_uid)
        specs = structural_specs(parent.type)
        if not specs:
            raise EditError(f"{parent.type} {self.row(parent_uid).display_name!r} takes no "
                            "sub-actions: select a container (sequence, parallel, ...)")
        for spec in specs:
            kids = parent.sub.setdefault(spec.name, [])
            if spec.kind == "actions" or not kids:
                kids.append(node)
                return node
        raise EditError(f"{parent.type} {self.row(parent_uid).display_name!r} already has its "
                        "child: delete it first, or wrap it")

    def remove(self, uid: int) -> None:
        """Delete node ``uid`` and everything under it."""
        parent, key, i = self._slot(uid)
        if parent is None:
            self.root = None
        else:
            del parent.sub[key][i]

    def move(self, uid: int, delta: int) -> None:
        """Move node ``uid`` ``delta`` places among its siblings (clamped; no-op at an end)."""
        parent, key, i = self._slot(uid)
        if parent is None:
            raise EditError("the root has no siblings to move among")
        kids = parent.sub[key]
        j = min(max(i + delta, 0), len(kids) - 1)
        kids.insert(j, kids.pop(i))

    def wrap(self, uid: int, type_name: str) -> ActionNode:
        """Put node ``uid`` inside a new container of ``type_name``, in its place."""
        specs = structural_specs(type_name) if type_name in ACTIONS else []
        if not specs:
            raise EditError(f"cannot wrap in {type_name!r}: it takes no sub-actions")
        parent, key, i = self._slot(uid)
        target = self.find(uid)
        box = ActionNode.new(type_name)
        box.sub[specs[0].name] = [target]
        if parent is None:
            self.root = box
        else:
            parent.sub[key][i] = box
        return box

    def set_param(self, uid: int, key: str, value: Any) -> None:
        """Set the plain parameter ``key`` of node ``uid`` (any value: validation judges)."""
        node = self.find(uid)
        node.params[key] = copy.deepcopy(value)
        node.has_params = True

    def replace_params(self, uid: int, params: Mapping[str, Any]) -> None:
        """Make node ``uid``'s ``params`` exactly ``params``."""
        node = self.find(uid)
        node.params = copy.deepcopy(dict(params))
        node.has_params = node.has_params or bool(params)

    def clear_param(self, uid: int, key: str) -> None:
        """Leave parameter ``key`` out (its default applies)."""
        self.find(uid).params.pop(key, None)

    def rename(self, uid: int, name: str | None) -> None:
        """Give node ``uid`` a name (None or blank: the automatic ``type@path``)."""
        node = self.find(uid)
        node.name = name.strip() if name and name.strip() else None


class SceneDraft:
    """A whole scene being edited: its top-level data and the :class:`Hierarchy`.

    Everything but ``hierarchy`` (name, description, domain, defaults) is kept
    as loaded and written back unchanged.
    """

    def __init__(self, top: Mapping[str, Any], hierarchy: Hierarchy) -> None:
        self.top = {k: copy.deepcopy(v) for k, v in top.items() if k != "hierarchy"}
        self._order = list(top)
        if "hierarchy" not in self._order:
            self._order.append("hierarchy")
        self.hierarchy = hierarchy

    @classmethod
    def from_data(cls, data: Mapping[str, Any]) -> SceneDraft:
        """A draft of validated scene data."""
        raw = data.get("hierarchy")
        root = ActionNode.from_data(raw) if isinstance(raw, Mapping) else None
        return cls(data, Hierarchy(root))

    def empty_copy(self) -> SceneDraft:
        """The same world, name and defaults with an empty hierarchy ("New hierarchy")."""
        data = self.to_data()
        data["hierarchy"] = None
        return SceneDraft(data, Hierarchy())

    def to_data(self) -> dict[str, Any]:
        """The scene's data, keys in the order they were loaded."""
        out: dict[str, Any] = {}
        for key in self._order:
            if key == "hierarchy":
                out[key] = None if self.hierarchy.root is None else self.hierarchy.root.to_data()
            elif key in self.top:
                out[key] = copy.deepcopy(self.top[key])
        return out

    def set_section(self, key: str, value: Any) -> None:
        """Replace a top-level section other than ``hierarchy`` (None removes it)."""
        if key == "hierarchy":
            raise EditError("the hierarchy is edited action by action, not as a section")
        if value is None:
            self.top.pop(key, None)
            return
        self.top[key] = copy.deepcopy(value)
        if key not in self._order:
            self._order.insert(self._order.index("hierarchy"), key)

    def snapshot(self) -> SceneDraft:
        """A deep copy (node uids kept), to restore after a cancelled edit."""
        return copy.deepcopy(self)

    @property
    def domain(self) -> str:
        """The domain type named in the data ("" when missing)."""
        dom = self.top.get("domain")
        return str(dom.get("type", "")) if isinstance(dom, Mapping) else ""
