"""Registries of what a scene file may name: action types, predicates, domains.

Each action type and domain carries a *parameter schema* — a tuple of
:class:`ParamSpec` — that the scene loader validates against and that a UI can
turn into a form (:func:`schemas` gives the whole catalogue as plain data).

Domains register their types with the decorators::

    from hcsp.core.registry import ParamSpec, register_action

    @register_action(
        "gate_move",
        domain="gates",
        primitive=True,
        doc="One transition to the next wall.",
    )
    def _build_gate_move(ctx: BuildContext, name: str, params: Mapping[str, Any]) -> Action:
        return GateMove(name, ctx.world)

An action builder receives the :class:`BuildContext` (the built world, the
start state), the action's name and its validated parameters: scalars already
type-checked and defaulted, ``predicate`` parameters resolved to
:class:`~hcsp.core.predicate.Predicate` objects, ``action`` parameters to a
built :class:`~hcsp.core.action.Action` and ``actions`` to a list of them.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator, Mapping
from dataclasses import dataclass, field
from typing import Any, Generic, Protocol, TypeVar

from hcsp.core.action import Action
from hcsp.core.params import (
    ACTION_KEYS,
    PARAM_KINDS,
    STRUCTURAL_KINDS,
    ParamKind,
    ParamSpec,
)
from hcsp.core.predicate import Predicate
from hcsp.core.state import State

# -- build context and entries ---------------------------------------------


@dataclass(frozen=True)
class BuiltDomain:
    """What a domain builder returns: the world object and the start state."""

    world: Any
    start_state: State


class ParamChecker(Protocol):
    """Checks plain data against parameter specs as the scene loader does:
    ``check(specs, given, path, owner)`` returns every parameter, defaults filled
    in, or raises :class:`~hcsp.core.errors.SceneError` at the key path below
    ``path`` (``owner`` names what the parameters belong to, for messages)."""

    def __call__(self, specs: Any, given: Mapping[str, Any], path: str,
                 owner: str) -> dict[str, Any]: ...


class ActionTemplates(Protocol):
    """A ``templates`` parameter as a builder receives it: action mappings with
    ``{param}`` placeholders, grounded and built by the scene loader."""

    path: str
    raw: dict[str, Any]

    @property
    def source(self) -> str: ...

    def names(self) -> list[str]: ...

    def key_path(self, key: str) -> str: ...

    def build(self, key: str, bindings: Mapping[str, str], *, name: str) -> Action: ...


@dataclass(frozen=True)
class BuildContext:
    """What action and predicate builders may use.

    Attributes:
        source: the scene file (for messages).
        domain: the scene's domain type name (e.g. ``"gates"``).
        world: the built domain object (e.g. a ``GateWorld``).
        start_state: the scene's start state.
        check_params: the loader's parameter checker, for parameters a builder
            validates itself (e.g. a named sampler's ``args``).
    """

    source: str
    domain: str
    world: Any
    start_state: State
    check_params: ParamChecker | None = None


ActionBuilder = Callable[[BuildContext, str, Mapping[str, Any]], Action]
PredicateBuilder = Callable[[BuildContext], Predicate]
DomainBuilder = Callable[..., BuiltDomain]  # (params) or (params, *, source)


def _schema(params: tuple[ParamSpec, ...]) -> list[dict[str, Any]]:
    return [p.to_dict() for p in params]


@dataclass(frozen=True)
class ActionType:
    """A registered action type: its schema and how to build it."""

    name: str
    build: ActionBuilder
    params: tuple[ParamSpec, ...] = ()
    doc: str = ""
    #: the domain the type belongs to (None: usable in every domain).
    domain: str | None = None
    primitive: bool = False

    def param(self, name: str) -> ParamSpec | None:
        return next((p for p in self.params if p.name == name), None)

    def schema(self) -> dict[str, Any]:
        return {
            "name": self.name,
            "doc": self.doc,
            "domain": self.domain,
            "primitive": self.primitive,
            "params": _schema(self.params),
        }


@dataclass(frozen=True)
class PredicateType:
    """A registered named predicate (a goal set, an ``until`` test)."""

    name: str
    build: PredicateBuilder
    doc: str = ""
    domain: str | None = None

    def schema(self) -> dict[str, Any]:
        return {"name": self.name, "doc": self.doc, "domain": self.domain}


@dataclass(frozen=True)
class DomainType:
    """A registered domain: its parameters and how to build world and start state.

    ``load_predicates``, if given, registers the domain's geometric predicates
    (:func:`register_geometric_predicate`) when first needed: they may import
    the domain's backends, which loading another domain's scene never does.
    ``wants_source``: the builder is called as ``build(params, source=...)`` with
    the scene's source (its file path, or a label such as ``"<dict>"``), e.g. to
    resolve files named relative to the scene file.
    """

    name: str
    build: DomainBuilder
    params: tuple[ParamSpec, ...] = ()
    doc: str = ""
    load_predicates: Callable[[], object] | None = None
    wants_source: bool = False

    def schema(self) -> dict[str, Any]:
        return {"name": self.name, "doc": self.doc, "params": _schema(self.params)}


T = TypeVar("T", ActionType, PredicateType, DomainType)


class DuplicateRegistration(ValueError):
    """A name registered twice without ``replace=True`` (every registry raises it:
    action types, predicates, domains, pose samplers, geometric predicates)."""


@dataclass
class Registry(Generic[T]):
    """Entries by name. ``kind`` names them in messages (``"action type"``)."""

    kind: str
    _entries: dict[str, T] = field(default_factory=dict)

    def add(self, entry: T, *, replace: bool = False) -> T:
        """Register ``entry``; a second entry of the same name needs ``replace``."""
        if entry.name in self._entries and not replace:
            raise DuplicateRegistration(f"{self.kind} {entry.name!r} is already registered")
        self._entries[entry.name] = entry
        return entry

    def remove(self, name: str) -> None:
        self._entries.pop(name, None)

    def get(self, name: str) -> T:
        """The entry ``name``; KeyError with the known names otherwise."""
        try:
            return self._entries[name]
        except KeyError:
            raise KeyError(self.unknown_message(name)) from None

    def unknown_message(self, name: Any) -> str:
        return f"unknown {self.kind} {name!r} (known: {', '.join(self.names())})"

    def names(self) -> list[str]:
        return sorted(self._entries)

    def __contains__(self, name: object) -> bool:
        return name in self._entries

    def __iter__(self) -> Iterator[T]:
        return iter(self._entries[n] for n in self.names())

    def __len__(self) -> int:
        return len(self._entries)


ACTIONS: Registry[ActionType] = Registry("action type")
PREDICATES: Registry[PredicateType] = Registry("predicate")
DOMAINS: Registry[DomainType] = Registry("domain")


def _first_doc_line(fn: Callable[..., Any]) -> str:
    return (fn.__doc__ or "").strip().split("\n", 1)[0]


def register_action(
    name: str,
    *,
    params: tuple[ParamSpec, ...] | list[ParamSpec] = (),
    doc: str = "",
    domain: str | None = None,
    primitive: bool = False,
    replace: bool = False,
) -> Callable[[ActionBuilder], ActionBuilder]:
    """Decorator registering an action type built by the decorated function."""
    _unique_params(name, params)

    def deco(fn: ActionBuilder) -> ActionBuilder:
        ACTIONS.add(
            ActionType(name, fn, tuple(params), doc or _first_doc_line(fn), domain, primitive),
            replace=replace,
        )
        return fn

    return deco


def register_predicate(
    name: str, *, doc: str = "", domain: str | None = None, replace: bool = False
) -> Callable[[PredicateBuilder], PredicateBuilder]:
    """Decorator registering a named predicate built (per scene) by the function."""

    def deco(fn: PredicateBuilder) -> PredicateBuilder:
        PREDICATES.add(PredicateType(name, fn, doc or _first_doc_line(fn), domain), replace=replace)
        return fn

    return deco


def register_domain(
    name: str,
    *,
    params: tuple[ParamSpec, ...] | list[ParamSpec] = (),
    doc: str = "",
    load_predicates: Callable[[], object] | None = None,
    replace: bool = False,
    wants_source: bool = False,
) -> Callable[[DomainBuilder], DomainBuilder]:
    """Decorator registering a domain whose world the decorated function builds
    (``load_predicates``, ``wants_source``: see :class:`DomainType`)."""
    _unique_params(name, params)
    if any(p.structural or p.kind == "predicate" for p in params):
        raise ValueError(f"domain {name!r}: parameters must be plain values")

    def deco(fn: DomainBuilder) -> DomainBuilder:
        DOMAINS.add(
            DomainType(name, fn, tuple(params), doc or _first_doc_line(fn), load_predicates,
                       wants_source),
            replace=replace,
        )
        return fn

    return deco


def _unique_params(owner: str, params: tuple[ParamSpec, ...] | list[ParamSpec]) -> None:
    names = [p.name for p in params]
    if len(set(names)) != len(names):
        raise ValueError(f"{owner!r}: duplicate parameter names in {names}")


# -- geometric predicates (the PDDL action's, thesis §3.3.1) ---------------

#: decides one PDDL predicate from a state: ``fn(world, state, *object_names) -> bool``
PredicateFn = Callable[..., bool]


@dataclass(frozen=True)
class GeometricPredicate:
    """A registered geometric predicate.

    Attributes:
        name: its name as registered (the thesis's spelling, e.g. ``"NextTo"``).
        arity: the number of object arguments.
        fn: ``fn(world, state, *names) -> bool``; ``names`` are the scene's
            body names.
        domain: the scene domain whose world ``fn`` understands.
        doc: what it tests, with its tolerances (m, rad).
    """

    name: str
    arity: int
    fn: PredicateFn
    domain: str
    doc: str


#: (domain, lower-case name) -> predicate
GEOMETRIC_PREDICATES: dict[tuple[str, str], GeometricPredicate] = {}


def register_geometric_predicate(
    name: str, *, arity: int, domain: str, doc: str
) -> Callable[[PredicateFn], PredicateFn]:
    """Decorator registering ``fn(world, state, *names) -> bool`` as predicate ``name``."""

    def deco(fn: PredicateFn) -> PredicateFn:
        key = (domain, name.lower())
        if key in GEOMETRIC_PREDICATES:
            raise DuplicateRegistration(
                f"geometric predicate {name!r} of {domain!r} is already registered")
        GEOMETRIC_PREDICATES[key] = GeometricPredicate(name, arity, fn, domain, doc)
        return fn

    return deco


def geometric_predicate(domain: str, name: str) -> GeometricPredicate:
    """The predicate ``name`` (any case) of ``domain`` (its predicates loaded first, see
    :class:`DomainType`); KeyError naming the known ones."""
    if domain in DOMAINS and DOMAINS.get(domain).load_predicates is not None:
        DOMAINS.get(domain).load_predicates()  # type: ignore[misc]
    try:
        return GEOMETRIC_PREDICATES[(domain, name.lower())]
    except KeyError:
        known = sorted(p.name for (d, _), p in GEOMETRIC_PREDICATES.items() if d == domain)
        raise KeyError(
            f"PDDL predicate {name!r} has no geometric definition in domain {domain!r} "
            f"(known: {', '.join(known) or 'none'})"
        ) from None


def schemas() -> dict[str, list[dict[str, Any]]]:
    """The whole catalogue as plain data (for generated UI forms and docs)."""
    return {
        "domains": [d.schema() for d in DOMAINS],
        "actions": [a.schema() for a in ACTIONS],
        "predicates": [p.schema() for p in PREDICATES],
    }


__all__ = [
    "ACTIONS",
    "ACTION_KEYS",
    "DOMAINS",
    "GEOMETRIC_PREDICATES",
    "PARAM_KINDS",
    "PREDICATES",
    "STRUCTURAL_KINDS",
    "ActionBuilder",
    "ActionTemplates",
    "ActionType",
    "BuildContext",
    "BuiltDomain",
    "DomainBuilder",
    "DomainType",
    "DuplicateRegistration",
    "GeometricPredicate",
    "ParamChecker",
    "ParamKind",
    "ParamSpec",
    "PredicateBuilder",
    "PredicateType",
    "Registry",
    "geometric_predicate",
    "register_action",
    "register_domain",
    "register_geometric_predicate",
    "register_predicate",
    "schemas",
]
