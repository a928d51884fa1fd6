"""Plugins: other Python packages adding action types, predicates, domains, pose samplers.

A plugin is a module (or a callable in one) that registers things with the
ordinary decorators when it runs: :func:`~hcsp.core.registry.register_action`,
:func:`~hcsp.core.registry.register_predicate`,
:func:`~hcsp.core.registry.register_domain`,
:func:`~hcsp.domains.manipulation.samplers.register_sampler`,
:func:`~hcsp.core.registry.register_geometric_predicate`. Scene files then name
those types like built-in ones; scene files themselves still never import code.

Two ways in, both trusted (the user chose them):

* **entry points** in the group ``hcsp.plugins`` of an installed package,
  e.g. ``[project.entry-points."hcsp.plugins"] example = "hcsp_example_plugin"``
  (a module) or ``"pkg.module:register"`` (a callable, called without
  arguments). ``hcsp`` loads every one when a command starts, as pytest loads
  its plugins; set ``HCSP_NO_PLUGINS=1`` to skip them.
* **by name**: ``hcsp plan --plugin MODULE`` (repeatable; ``MODULE`` or
  ``MODULE:FUNCTION``), or :func:`load_plugin` from Python.

Loading is all or nothing per plugin: a plugin that fails to import, raises,
or registers a name that is already registered (without ``replace=True``)
raises :class:`PluginError` — one line naming the plugin and the problem — and
whatever it had registered is taken back. Loading the same target twice does
nothing the second time. Spawned workers (``--workers N``, the benchmarks'
processes, Ray actors) load the same targets again (:func:`plugin_targets`)
before they build a scene.
"""

from __future__ import annotations

import importlib
import os
import sys
from collections.abc import Callable, Iterable, Iterator, Mapping
from dataclasses import dataclass
from typing import Any

from hcsp.core.registry import (
    ACTIONS,
    DOMAINS,
    GEOMETRIC_PREDICATES,
    PREDICATES,
    DuplicateRegistration,
)

ENTRY_POINT_GROUP = "hcsp.plugins"
"""The entry-point group ``hcsp`` loads plugins from."""

DISABLE_ENV = "HCSP_NO_PLUGINS"
"""Set to a non-empty value other than ``0``: entry-point plugins are not loaded."""


class PluginError(Exception):
    """A plugin could not be loaded; the message is one line naming it."""


@dataclass(frozen=True)
class Plugin:
    """A loaded plugin.

    Attributes:
        name: what names it (the module, or the entry point's name).
        target: how to load it again: ``module`` or ``module:attribute``.
        origin: ``"entry point"`` or ``"by name"``.
        registered: ``(kind, name)`` of every entry it added or replaced, e.g.
            ``("action type", "lift")``.
    """

    name: str
    target: str
    origin: str
    registered: tuple[tuple[str, str], ...] = ()


_LOADED: dict[str, Plugin] = {}
#: target -> what each entry it changed was before it: {kind: {key: entry or None}}
_PREVIOUS: dict[str, dict[str, dict[Any, Any]]] = {}


def loaded_plugins() -> list[Plugin]:
    """The plugins loaded in this process, in loading order."""
    return list(_LOADED.values())


def plugin_targets() -> tuple[str, ...]:
    """The targets of :func:`loaded_plugins` (what a spawned worker loads again)."""
    return tuple(_LOADED)


def registered_by(kind: str, name: str) -> str | None:
    """The name of the plugin that registered ``name`` as a ``kind`` (None: built in)."""
    for plugin in reversed(_LOADED.values()):
        if (kind, name) in plugin.registered:
            return plugin.name
    return None


def entry_points_disabled() -> bool:
    """Whether :data:`DISABLE_ENV` turns entry-point plugins off."""
    return os.environ.get(DISABLE_ENV, "").strip() not in ("", "0")


def load_entry_point_plugins() -> list[Plugin]:
    """Load every installed ``hcsp.plugins`` entry point (none when disabled).

    Raises:
        PluginError: the first one that fails.
    """
    if entry_points_disabled():
        return []
    from importlib.metadata import entry_points

    found = sorted(entry_points(group=ENTRY_POINT_GROUP), key=lambda e: e.name)
    return [load_plugin(ep.value, name=ep.name, origin="entry point") for ep in found]


def load_plugins(targets: Iterable[str]) -> list[Plugin]:
    """:func:`load_plugin` for each target, in order."""
    return [load_plugin(t) for t in targets]


def load_plugin(target: str, *, name: str | None = None, origin: str = "by name") -> Plugin:
    """Import ``target`` (``module`` or ``module:callable``; a callable is then called
    with no arguments) and record what it registered.

    Raises:
        PluginError: it cannot be imported, raises, or registers a name twice.
    """
    target = target.strip()
    if target in _LOADED:
        return _LOADED[target]
    label = name or target
    _load_builtin_samplers()
    before = _snapshot()
    try:
        _run(target)
        _check_geometric_predicates(before)
    except BaseException as exc:
        _restore(before)
        if isinstance(exc, (KeyboardInterrupt, SystemExit)):
            raise
        raise PluginError(f"plugin {label!r}: {_describe(exc, target)}") from None
    changed = list(_changes(before))
    plugin = Plugin(label, target, origin, tuple((kind, name) for kind, _, name in changed))
    previous: dict[str, dict[Any, Any]] = {}
    for kind, key, _ in changed:
        previous.setdefault(kind, {})[key] = before[kind].get(key)
    _LOADED[target] = plugin
    _PREVIOUS[target] = previous
    return plugin


def unload_plugin(target: str) -> None:
    """Take back what the plugin ``target`` registered (entries it replaced come back)
    and forget its modules, so loading it again runs it again. Unknown targets: no-op."""
    plugin = _LOADED.pop(target, None)
    previous = _PREVIOUS.pop(target, {})
    if plugin is None:
        return
    registries = {r.kind: r for r in (ACTIONS, PREDICATES, DOMAINS)}
    tables = {"pose sampler": _sampler_registry(), "geometric predicate": GEOMETRIC_PREDICATES}
    for kind, entries in previous.items():
        for key, old in entries.items():
            if kind in registries:
                registries[kind].remove(key)
                if old is not None:
                    registries[kind].add(old)
            elif old is None:
                tables[kind].pop(key, None)
            else:
                tables[kind][key] = old
    module = target.partition(":")[0]
    for name in [m for m in sys.modules if m == module or m.startswith(module + ".")]:
        del sys.modules[name]


def _run(target: str) -> None:
    module_name, _, attr = target.partition(":")
    if not module_name:
        raise ValueError(f"expected MODULE or MODULE:FUNCTION, got {target!r}")
    module = importlib.import_module(module_name)
    if attr:
        fn: Any = module
        for part in attr.split("."):
            fn = getattr(fn, part)
        if not callable(fn):
            raise TypeError(f"{target} is not callable")
        fn()


def _describe(exc: BaseException, target: str) -> str:
    """One line for what went wrong while loading ``target``."""
    first = (str(exc).strip().splitlines() or [""])[0]
    if isinstance(exc, DuplicateRegistration):
        return f"registers a name twice: {first}"
    if isinstance(exc, ModuleNotFoundError) and exc.name and target.startswith(exc.name):
        return f"cannot import {exc.name!r}: no such module (is it installed?)"
    if isinstance(exc, AttributeError) and ":" in target:
        return f"{target}: {first}"
    where = "cannot import" if isinstance(exc, ImportError) else "failed"
    return f"{where}: {type(exc).__name__}: {first}" if first else f"{where}: {type(exc).__name__}"


# -- what the registries hold --------------------------------------------------------------

Snapshot = dict[str, dict[Any, Any]]


def _sampler_registry() -> dict[str, Any]:
    from hcsp.domains.manipulation.samplers import SAMPLERS

    return SAMPLERS


def _load_builtin_samplers() -> None:
    """Import the sampler modules the manipulation domain registers lazily, so a plugin
    reusing one of their names is refused now rather than when a scene needs them."""
    from hcsp.domains.manipulation import (  # noqa: F401 (they register their samplers)
        samplers_affordances,
        samplers_blocks,
        samplers_containers,
    )


def _tables() -> Iterator[tuple[str, Mapping[Any, Any]]]:
    for registry in (ACTIONS, PREDICATES, DOMAINS):
        yield registry.kind, {e.name: e for e in registry}
    yield "pose sampler", dict(_sampler_registry())
    yield "geometric predicate", dict(GEOMETRIC_PREDICATES)


def _snapshot() -> Snapshot:
    return {kind: dict(entries) for kind, entries in _tables()}


def _changes(before: Snapshot) -> Iterator[tuple[str, Any, str]]:
    """``(kind, key, name)`` of every entry added or replaced since ``before``."""
    for kind, now in _tables():
        old = before[kind]
        for key, entry in now.items():
            if old.get(key) is not entry:
                yield kind, key, entry.name


def _restore(before: Snapshot) -> None:
    """Put every registry back as it was in ``before``."""
    for registry in (ACTIONS, PREDICATES, DOMAINS):
        old = before[registry.kind]
        for entry in list(registry):
            if old.get(entry.name) is not entry:
                registry.remove(entry.name)
                if entry.name in old:
                    registry.add(old[entry.name], replace=True)
    for table, old in ((_sampler_registry(), before["pose sampler"]),
                       (GEOMETRIC_PREDICATES, before["geometric predicate"])):
        table.clear()
        table.update(old)


def _check_geometric_predicates(before: Snapshot) -> None:
    """A plugin adding geometric predicates to a domain whose own are registered lazily:
    register those now, so a clash shows (as :class:`DuplicateRegistration`)."""
    added = {key[0] for key in GEOMETRIC_PREDICATES if key not in before["geometric predicate"]}
    for domain in sorted(added):
        loader: Callable[[], object] | None = (
            DOMAINS.get(domain).load_predicates if domain in DOMAINS else None)
        if loader is not None:
            loader()


__all__ = [
    "DISABLE_ENV",
    "ENTRY_POINT_GROUP",
    "Plugin",
    "PluginError",
    "entry_points_disabled",
    "load_entry_point_plugins",
    "load_plugin",
    "load_plugins",
    "loaded_plugins",
    "plugin_targets",
    "registered_by",
    "unload_plugin",
]
