"""Validation of scene data against the registries, and building the actions.

:class:`Checker` walks the plain data front to back and stops at the first
problem with a :class:`~hcsp.core.errors.SceneError` naming the key path.
Action mappings become :class:`ActionSpec` trees (validated, named, not yet
built); :meth:`Checker.build` turns one into actions once the world exists.

A ``templates`` parameter holds action mappings with ``{param}`` placeholders
(e.g. the PDDL action's operator templates, thesis §3.3.1). They are checked
as written when the scene is validated and handed to the builder as a
:class:`Templates`, which grounds one — substitutes the placeholders in
string values, nothing evaluated — and validates and builds it through this
same checker, so a problem is reported at its real key path, e.g.
``hierarchy.params.operators.GraspBlock.children[0].params.args.object``.
"""

from __future__ import annotations

import copy
import re
from collections.abc import Iterable, Mapping
from dataclasses import dataclass
from typing import Any, NoReturn

from hcsp.core.action import Action
from hcsp.core.errors import ParamError, SceneError
from hcsp.core.registry import (
    ACTION_KEYS,
    ACTIONS,
    PREDICATES,
    ActionType,
    BuildContext,
    ParamSpec,
)


@dataclass
class ActionSpec:
    """A validated action mapping, not yet built."""

    path: str
    type: ActionType
    name: str
    name_path: str
    params: dict[str, Any]
    sub: dict[str, ActionSpec | list[ActionSpec] | None]

    def normalized(self) -> dict[str, Any]:
        out: dict[str, Any] = {"type": self.type.name, "name": self.name}
        if self.params:
            out["params"] = dict(self.params)
        for key, value in self.sub.items():
            if isinstance(value, list):
                out[key] = [s.normalized() for s in value]
            elif value is not None:
                out[key] = value.normalized()
        return out


def join_path(path: str, key: str) -> str:
    return f"{path}.{key}" if path else key


class Checker:
    """Validation and building of one scene, reporting against ``source``."""

    def __init__(self, source: str) -> None:
        self.source = source
        self.domain = ""

    def fail(self, path: str, message: str) -> NoReturn:
        """Raise the :class:`SceneError` for ``path``."""
        raise SceneError(self.source, path, message)

    def mapping(self, value: Any, path: str, what: str, *, empty_ok: bool = False) -> Mapping:
        """``value`` checked to be a mapping with string keys (``None`` -> {} if ``empty_ok``)."""
        if value is None and empty_ok:
            return {}
        if not isinstance(value, Mapping):
            kind = "nothing" if value is None else type(value).__name__
            if isinstance(value, list):
                kind = "a list"
            elif isinstance(value, str | int | float):
                kind = f"{kind} {value!r}"[:60]
            self.fail(path, f"{what} must be a mapping, got {kind}")
        for key in value:
            if not isinstance(key, str):
                self.fail(path, f"keys must be strings, got {key!r}")
        return value

    def keys(
        self,
        given: Mapping,
        path: str,
        allowed: Iterable[str],
        hints: Mapping[str, str] | None = None,
    ) -> None:
        """Fail on the first key of ``given`` not in ``allowed`` (``hints``: extra advice)."""
        allowed = list(allowed)
        hints = hints or {}
        for key in given:
            if key not in allowed:
                hint = f"; {hints[key]}" if key in hints else ""
                shown = ", ".join(sorted(allowed)) or "none"
                self.fail(join_path(path, key), f"unknown key {key!r} (allowed: {shown}){hint}")

    def params(
        self,
        specs: Iterable[ParamSpec],
        given: Mapping,
        path: str,
        owner: str,
        hints: Mapping[str, str] | None = None,
    ) -> dict[str, Any]:
        """``given`` checked against ``specs``: every parameter, defaults filled in."""
        specs = list(specs)
        self.keys(given, path, [s.name for s in specs], hints)
        out: dict[str, Any] = {}
        for spec in specs:
            key_path = join_path(path, spec.name)
            if spec.name not in given:
                if spec.required:
                    self.fail(key_path, f"missing required parameter of {owner}")
                out[spec.name] = copy.deepcopy(spec.default)
                if spec.kind == "record" and out[spec.name] is not None:  # fill its fields
                    out[spec.name] = self.params(spec.fields, out[spec.name], key_path, spec.name)
                continue
            try:
                out[spec.name] = spec.check(given[spec.name])
            except ValueError as exc:
                self.fail(key_path, str(exc))
            if spec.kind == "record" and out[spec.name] is not None:
                out[spec.name] = self.params(spec.fields, out[spec.name], key_path, spec.name)
            elif spec.kind == "records":
                out[spec.name] = [
                    self.params(
                        spec.fields,
                        self.mapping(item, f"{key_path}[{i}]", f"an entry of {spec.name}"),
                        f"{key_path}[{i}]",
                        spec.name,
                    )
                    for i, item in enumerate(out[spec.name])
                ]
            if spec.kind == "predicate" and out[spec.name] is not None:
                self.predicate(out[spec.name], key_path)
            if spec.kind == "templates":
                for key, template in out[spec.name].items():
                    self.template(template, join_path(key_path, key), key)
        return out

    def template(self, value: Any, path: str, key: str) -> ActionSpec:
        """Validate an action template as written (placeholders are plain text here).

        Its root is named ``key``: the builder names each grounding, so a
        ``name`` at the root is an error. Names inside must be unique within
        the template (each grounding is a separate sub-tree).
        """
        given = self.mapping(value, path, "an action template")
        if "name" in given:
            self.fail(join_path(path, "name"),
                      f"a template's root is named by its user (e.g. {key}(...)): remove 'name'")
        return self.action({**given, "name": key}, path, {})

    def predicate(self, name: str, path: str) -> None:
        """Fail unless ``name`` is a predicate registered for this scene's domain."""
        if name not in PREDICATES:
            self.fail(path, PREDICATES.unknown_message(name))
        owner = PREDICATES.get(name).domain
        if owner is not None and owner != self.domain:
            self.fail(path, f"predicate {name!r} belongs to domain {owner!r}, not {self.domain!r}")

    def action(self, value: Any, path: str, names: dict[str, str]) -> ActionSpec:
        """Validate the action mapping at ``path`` and its sub-actions, recursively.

        ``names`` maps the action names seen so far to their key paths.
        """
        given = self.mapping(value, path, "an action")
        if "type" not in given:
            self.fail(
                join_path(path, "type"), f"missing required key (known: {self._known_actions()})"
            )
        tname = given["type"]
        if not isinstance(tname, str) or tname not in ACTIONS:
            self.fail(
                join_path(path, "type"),
                f"unknown action type {tname!r} (known: {self._known_actions()})",
            )
        atype = ACTIONS.get(tname)
        if atype.domain is not None and atype.domain != self.domain:
            self.fail(
                join_path(path, "type"),
                f"action type {tname!r} belongs to domain {atype.domain!r}, not {self.domain!r}",
            )
        structural = [p for p in atype.params if p.structural]
        plain = [p for p in atype.params if not p.structural]
        self.keys(
            given,
            path,
            [*ACTION_KEYS, *(p.name for p in structural)],
            {p.name: f"{p.name!r} belongs under 'params'" for p in plain},
        )
        name, name_path = self.action_name(given, path, tname)
        if name in names:
            self.fail(name_path, f"duplicate action name {name!r} (also used at {names[name]})")
        names[name] = path
        raw_params = self.mapping(
            given.get("params"), join_path(path, "params"), "params", empty_ok=True
        )
        params = self.params(
            plain,
            raw_params,
            join_path(path, "params"),
            f"action type {tname!r}",
            {p.name: f"{p.name!r} goes beside 'params', not in it" for p in structural},
        )
        sub: dict[str, ActionSpec | list[ActionSpec] | None] = {}
        for spec in structural:
            key_path = join_path(path, spec.name)
            if spec.name not in given:
                if spec.required:
                    self.fail(key_path, f"missing required key of action type {tname!r}")
                sub[spec.name] = [] if spec.kind == "actions" else None
                continue
            try:
                spec.check(given[spec.name])
            except ValueError as exc:
                self.fail(key_path, str(exc))
            if spec.kind == "action":
                sub[spec.name] = self.action(given[spec.name], key_path, names)
            else:
                sub[spec.name] = [
                    self.action(v, f"{key_path}[{i}]", names)
                    for i, v in enumerate(given[spec.name])
                ]
        return ActionSpec(path, atype, name, name_path, params, sub)

    def _known_actions(self) -> str:
        """The action types usable in this scene's domain."""
        return ", ".join(a.name for a in ACTIONS if a.domain in (None, self.domain))

    def action_name(self, given: Mapping, path: str, tname: str) -> tuple[str, str]:
        """The action's name (given or automatic) and the key path to report it at."""
        if "name" not in given:
            rel = path.removeprefix("hierarchy").lstrip(".")
            return (f"{tname}@{rel}" if rel else tname), path
        name = given["name"]
        name_path = join_path(path, "name")
        if not isinstance(name, str) or not name.strip():
            self.fail(name_path, f"expected a non-empty string, got {name!r}")
        if "@" in name:
            self.fail(name_path, f"'@' is reserved for automatic names, got {name!r}")
        return name, name_path

    def build(self, spec: ActionSpec, ctx: BuildContext) -> Action:
        """Build ``spec`` bottom up; builder failures become SceneErrors at its path."""
        values = dict(spec.params)
        for pspec in spec.type.params:
            if pspec.kind == "predicate" and values.get(pspec.name) is not None:
                pname = values[pspec.name]
                try:
                    values[pspec.name] = PREDICATES.get(pname).build(ctx)
                except Exception as exc:
                    where = join_path(spec.path, f"params.{pspec.name}")
                    self.fail(where, f"cannot build predicate {pname!r}: {exc}")
            elif pspec.kind == "templates" and values.get(pspec.name) is not None:
                where = join_path(spec.path, f"params.{pspec.name}")
                values[pspec.name] = Templates(self, ctx, where, values[pspec.name])
        for key, sub in spec.sub.items():
            if isinstance(sub, list):
                values[key] = [self.build(s, ctx) for s in sub]
            else:
                values[key] = None if sub is None else self.build(sub, ctx)
        try:
            action = spec.type.build(ctx, spec.name, values)
        except SceneError:
            raise
        except ParamError as exc:
            self.fail(join_path(spec.path, f"params.{exc.key}"), exc.message)
        except Exception as exc:
            self.fail(spec.path, f"cannot build {spec.type.name} {spec.name!r}: {exc}")
        if not isinstance(action, Action):
            self.fail(spec.path, f"builder of {spec.type.name!r} returned {type(action).__name__}")
        return action


_PLACEHOLDER = re.compile(r"\{\{|\}\}|\{([^{}]*)\}")


def substitute(value: Any, bindings: Mapping[str, str], path: str, checker: Checker) -> Any:
    """``value`` (plain data) with ``{name}`` placeholders in its strings replaced.

    Only string values change (mapping keys, numbers and booleans stay as
    they are); ``{{`` and ``}}`` stand for literal braces. Names match
    ``bindings``' keys case-insensitively (PDDL names are case-insensitive);
    an unknown one fails at the string's key path.
    """
    if isinstance(value, str):
        def replace(match: re.Match[str]) -> str:
            text = match.group(0)
            if text in ("{{", "}}"):
                return text[0]
            name = match.group(1).strip().lower()
            if name not in bindings:
                known = ", ".join(sorted(bindings)) or "none"
                checker.fail(path, f"unknown placeholder {text} (known: {known})")
            return bindings[name]

        return _PLACEHOLDER.sub(replace, value)
    if isinstance(value, Mapping):
        return {k: substitute(v, bindings, join_path(path, str(k)), checker)
                for k, v in value.items()}
    if isinstance(value, list):
        return [substitute(v, bindings, f"{path}[{i}]", checker) for i, v in enumerate(value)]
    return value


class Templates:
    """The action templates of a ``templates`` parameter, as a builder receives them.

    Args:
        checker: the scene's checker (reports against the scene file).
        ctx: the build context the groundings are built in.
        path: key path of the parameter, e.g. ``hierarchy.params.operators``.
        raw: template name -> action mapping, as written.
    """

    def __init__(self, checker: Checker, ctx: BuildContext, path: str,
                 raw: Mapping[str, Any]) -> None:
        self._checker = checker
        self._ctx = ctx
        self.path = path
        self.raw = dict(raw)

    @property
    def source(self) -> str:
        """The scene file the templates are in (for messages)."""
        return self._checker.source

    def names(self) -> list[str]:
        """The template names, as written."""
        return list(self.raw)

    def key_path(self, key: str) -> str:
        """Where template ``key`` is in the scene file."""
        return join_path(self.path, key)

    def build(self, key: str, bindings: Mapping[str, str], *, name: str) -> Action:
        """Ground template ``key`` with ``bindings`` (placeholder -> text) and build it.

        The grounding's root action is called ``name``. Every problem is a
        :class:`SceneError` at the key path inside the template, its message
        starting with ``name`` (which grounding failed).

        Raises:
            KeyError: no template ``key``.
            SceneError: the grounding is invalid or cannot be built.
        """
        path = self.key_path(key)
        lowered = {k.lower(): v for k, v in bindings.items()}
        try:
            data = substitute(self.raw[key], lowered, path, self._checker)
            spec = self._checker.action({**data, "name": name}, path, {})
            return self._checker.build(spec, self._ctx)
        except SceneError as exc:
            raise SceneError(exc.source, exc.key_path, f"{name}: {exc.message}") from None

