"""Parameter schemas: :class:`ParamSpec`, one typed, documented, bounded parameter.

Action types and domains declare their parameters as tuples of ParamSpec; the
scene loader checks values against them and a UI can render them as form
fields (:meth:`ParamSpec.to_dict`).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any, Literal

ParamKind = Literal[
    "int", "float", "str", "bool", "predicate", "action", "actions", "choice", "vector", "vectors",
    "record", "records", "mapping", "templates",
]
PARAM_KINDS: tuple[str, ...] = (
    "int", "float", "str", "bool", "predicate", "action", "actions", "choice", "vector", "vectors",
    "record", "records", "mapping", "templates",
)
#: kinds that hold sub-actions: they are keys of the action mapping itself
#: (``child:``, ``children:``), not entries of its ``params``.
STRUCTURAL_KINDS: frozenset[str] = frozenset({"action", "actions"})
#: keys every action mapping has besides its structural parameters.
ACTION_KEYS: tuple[str, ...] = ("type", "name", "params")

@dataclass(frozen=True)
class ParamSpec:
    """One parameter of an action type or a domain.

    Attributes:
        name: the key in the scene file.
        kind: ``int``, ``float``, ``str``, ``bool``, ``choice`` (a string out of
            ``choices``), ``predicate`` (the name of a registered predicate),
            ``action`` (one nested action mapping), ``actions`` (a list),
            ``vector`` (a list of numbers), ``vectors`` (a list of such lists),
            ``record`` (a mapping whose keys are the specs in ``fields``) or
            ``records`` (a list of such mappings), ``mapping`` (any mapping of
            plain data, checked by the builder), ``templates`` (a mapping of
            names to action mappings whose string values may hold ``{param}``
            placeholders; the builder grounds and builds them through
            :class:`~hcsp.scene.checker.Templates`).
        required: must the scene give it? (Otherwise ``default`` is used.)
        default: the value when not given (plain data, shown in forms).
        doc: one line for humans (form labels, ``--help``).
        choices: the allowed values of a ``choice``.
        minimum, maximum: inclusive bounds of a number, of every entry of a
            ``vector``, or of the length of an ``actions`` list.
        exclusive_minimum: the bound ``minimum`` itself is not allowed.
        nullable: ``null`` (None) is an allowed value.
        length: the number of entries of a ``vector`` (of each vector of
            ``vectors``); None: any. ``minimum``/``maximum`` bound the
            number of vectors of ``vectors``.
        scalar: a ``vector`` that also takes a single number (kept as a
            number, e.g. a uniform scale; ``minimum``/``maximum`` bound it too).
        ref: what a string names, for forms that offer the choices (the
            builder checks them): ``movable`` (a movable object), ``static``
            (a static body), ``body`` (any body), ``frame`` (``world`` or a
            body), ``sampler`` (a registered pose sampler), ``planner`` (a
            motion planner), ``configuration`` (a named configuration of the
            robot, or ``configs``), ``file`` (a file relative to the scene file's
            folder unless the string is inline text, see
            :func:`hcsp.scene.files.names_file`; the builder rebases it when it
            saves the scene elsewhere); for a ``mapping``, ``args:<param>``:
            its keys are the parameters of the sampler named by the sibling
            ``<param>``. Empty: a free value.
    """

    name: str
    kind: ParamKind
    required: bool = False
    default: Any = None
    doc: str = ""
    choices: tuple[str, ...] = ()
    minimum: float | None = None
    maximum: float | None = None
    exclusive_minimum: bool = False
    nullable: bool = False
    length: int | None = None
    scalar: bool = False
    #: the keys of a ``record`` / of each entry of ``records``.
    fields: tuple[ParamSpec, ...] = ()
    ref: str = ""

    def __post_init__(self) -> None:
        if self.kind not in PARAM_KINDS:
            raise ValueError(f"parameter {self.name!r}: unknown kind {self.kind!r}")
        if self.kind == "choice" and not self.choices:
            raise ValueError(f"parameter {self.name!r}: a choice needs choices")
        if self.structural and self.name in ACTION_KEYS:
            raise ValueError(f"parameter {self.name!r}: name is reserved")
        object.__setattr__(self, "choices", tuple(self.choices))
        object.__setattr__(self, "fields", tuple(self.fields))
        if self.kind in ("record", "records") and not self.fields:
            raise ValueError(f"parameter {self.name!r}: a {self.kind} needs fields")

    @property
    def structural(self) -> bool:
        """Does this parameter hold sub-actions (``action``/``actions``)?"""
        return self.kind in STRUCTURAL_KINDS

    def to_dict(self) -> dict[str, Any]:
        """Plain-data form, for generated forms and documentation."""
        return {
            "name": self.name,
            "kind": self.kind,
            "required": self.required,
            "default": self.default,
            "doc": self.doc,
            "choices": list(self.choices),
            "minimum": self.minimum,
            "maximum": self.maximum,
            "exclusive_minimum": self.exclusive_minimum,
            "nullable": self.nullable,
            "length": self.length,
            "scalar": self.scalar,
            "fields": [f.to_dict() for f in self.fields],
            "ref": self.ref,
        }

    def check(self, value: Any) -> Any:
        """``value`` validated (ints stay ints, ints become floats for ``float``).

        Structural kinds are only checked for their container type here; the
        loader validates their contents. Predicates are checked to be names.

        Raises:
            ValueError: with a one-line message saying what is wrong.
        """
        if value is None:
            if self.nullable:
                return None
            raise ValueError(f"expected {_kind_noun(self)}, got null")
        kind = self.kind
        if kind == "int":
            if isinstance(value, bool) or not isinstance(value, int):
                raise ValueError(f"expected an integer, got {_show(value)}")
            self._check_range(value)
        elif kind == "float":
            value = _as_float(value)
            self._check_range(value)
        elif kind == "bool":
            if not isinstance(value, bool):
                raise ValueError(f"expected true or false, got {_show(value)}")
        elif kind in ("str", "predicate"):
            if not isinstance(value, str):
                raise ValueError(f"expected {_kind_noun(self)}, got {_show(value)}")
        elif kind == "choice":
            if not isinstance(value, str) or value not in self.choices:
                shown = repr(value) if isinstance(value, str) else _show(value)
                raise ValueError(f"unknown {self.name} {shown} (known: {', '.join(self.choices)})")
        elif kind == "action":
            if not isinstance(value, Mapping):
                raise ValueError(f"expected an action mapping, got {_show(value)}")
        elif kind == "actions":
            if not isinstance(value, list):
                raise ValueError(f"expected a list of action mappings, got {_show(value)}")
            self._check_range(len(value), what="number of actions")
        elif kind == "vector":
            value = self._vector(value)
        elif kind == "vectors":
            if not isinstance(value, list):
                raise ValueError(f"expected a list of number lists, got {_show(value)}")
            self._check_range(len(value), what="number of vectors")
            out = []
            for i, item in enumerate(value):
                try:
                    out.append(self._vector(item))
                except ValueError as exc:
                    raise ValueError(f"entry {i}: {exc}") from None
            value = out
        elif kind == "record":
            if not isinstance(value, Mapping):
                raise ValueError(f"expected a mapping, got {_show(value)}")
        elif kind == "mapping":
            if not isinstance(value, Mapping):
                raise ValueError(f"expected a mapping, got {_show(value)}")
            value = dict(value)
        elif kind == "templates":
            if not isinstance(value, Mapping):
                raise ValueError(f"expected a mapping of names to action templates, "
                                 f"got {_show(value)}")
            value = dict(value)
        elif kind == "records":
            if not isinstance(value, list):
                raise ValueError(f"expected a list of mappings, got {_show(value)}")
            self._check_range(len(value), what="number of entries")
        return value

    def _vector(self, value: Any) -> list[float] | float:
        if self.scalar and self.kind == "vector" and not isinstance(value, list):
            try:
                number = _as_float(value)
            except ValueError:
                raise ValueError(f"expected a number or a list of numbers, "
                                 f"got {_show(value)}") from None
            self._check_range(number)
            return number
        if not isinstance(value, list):
            raise ValueError(f"expected a list of numbers, got {_show(value)}")
        if self.length is not None and len(value) != self.length:
            raise ValueError(f"expected {self.length} numbers, got {len(value)}")
        out = [_as_float(v) for v in value]
        if self.kind == "vector":
            for i, v in enumerate(out):
                try:
                    self._check_range(v)
                except ValueError as exc:
                    raise ValueError(f"entry {i}: {exc}") from None
        return out

    def _check_range(self, value: float, *, what: str = "") -> None:
        prefix = f"{what} " if what else ""
        if self.minimum is not None:
            if self.exclusive_minimum and not value > self.minimum:
                raise ValueError(f"{prefix}must be > {_num(self.minimum)}, got {value}")
            if value < self.minimum:
                raise ValueError(f"{prefix}must be >= {_num(self.minimum)}, got {value}")
        if self.maximum is not None and value > self.maximum:
            raise ValueError(f"{prefix}must be <= {_num(self.maximum)}, got {value}")


def _num(x: float) -> str:
    return str(int(x)) if float(x).is_integer() else str(x)


def _kind_noun(spec: ParamSpec) -> str:
    return {
        "int": "an integer",
        "float": "a number",
        "str": "a string",
        "bool": "true or false",
        "predicate": "a predicate name",
        "choice": f"one of {', '.join(spec.choices)}",
        "action": "an action mapping",
        "actions": "a list of action mappings",
        "vector": "a list of numbers",
        "vectors": "a list of number lists",
        "record": "a mapping",
        "mapping": "a mapping",
        "records": "a list of mappings",
        "templates": "a mapping of action templates",
    }[spec.kind]


def _show(value: Any) -> str:
    """A short description of a wrong value: its YAML type and the value."""
    names = {bool: "boolean", int: "integer", float: "number", str: "string", list: "list"}
    kind = names.get(type(value), "mapping" if isinstance(value, Mapping) else type(value).__name__)
    text = ("true" if value else "false") if isinstance(value, bool) else repr(value)
    if len(text) > 40:
        text = text[:37] + "..."
    return f"{kind} {text}"


def _as_float(value: Any) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float):
        hint = ""
        if isinstance(value, str):
            try:
                float(value)
                hint = " (YAML reads numbers like 1e-3 as text: write 1.0e-3)"
            except ValueError:
                pass
        raise ValueError(f"expected a number, got {_show(value)}{hint}")
    out = float(value)
    if not math.isfinite(out):
        raise ValueError(f"expected a finite number, got {value}")
    return out


def names_file(value: str) -> bool:
    """Whether a ``ref="file"`` parameter's string names a file rather than holding
    inline text (PDDL: a string starting with ``(`` or ``;``)."""
    text = value.lstrip()
    return bool(text) and not text.startswith(("(", ";"))


def check_fields(specs: tuple[ParamSpec, ...], given: Any, path: str) -> dict[str, Any]:
    """``given`` checked against ``specs`` (unknown keys, required keys, each value,
    nested ``record``/``records``), defaults filled in; for data read outside a scene
    (e.g. a robot description file). Predicates and templates are not looked up.

    Raises:
        ParamError: at the key path below ``path`` of the first problem.
    """
    from hcsp.core.errors import ParamError

    def join(key: str) -> str:
        return f"{path}.{key}" if path else key

    if not isinstance(given, Mapping):
        raise ParamError(path, f"expected a mapping, got {_show(given)}")
    names = [s.name for s in specs]
    for key in given:
        if key not in names:
            raise ParamError(join(str(key)), f"unknown key {key!r} (allowed: "
                                             f"{', '.join(sorted(names))})")
    out: dict[str, Any] = {}
    for spec in specs:
        if spec.name not in given:
            if spec.required:
                raise ParamError(join(spec.name), "missing required key")
            value = spec.default
        else:
            try:
                value = spec.check(given[spec.name])
            except ValueError as exc:
                raise ParamError(join(spec.name), str(exc)) from None
        if spec.kind == "record" and value is not None:
            value = check_fields(spec.fields, value, join(spec.name))
        elif spec.kind == "records" and value is not None:
            value = [check_fields(spec.fields, item, f"{join(spec.name)}[{i}]")
                     for i, item in enumerate(value)]
        out[spec.name] = value
    return out
