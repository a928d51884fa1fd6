"""Load and build scenes: :class:`Scene`, :func:`load_scene`, :func:`scene_from_dict`.

The format is described in :mod:`hcsp.scene`. Validation runs before anything
is built, front to back, and stops at the first problem with a
:class:`~hcsp.core.errors.SceneError` naming the file and the key path.
Scene files are plain data: they are parsed with a :class:`yaml.SafeLoader`
(which builds only dicts, lists, strings and numbers) and every name in them
is looked up in the registries of :mod:`hcsp.core.registry`; nothing in a
file is evaluated or imported.
"""

from __future__ import annotations

import copy
import dataclasses
import os
from collections.abc import Iterable
from dataclasses import dataclass, field
from typing import Any

from hcsp.core.action import Action, ActionError, ExpansionContext, resolve_root
from hcsp.core.errors import ParamError
from hcsp.core.events import Observer
from hcsp.core.registry import DOMAINS, BuildContext, BuiltDomain, ParamSpec
from hcsp.core.search import Planner
from hcsp.core.state import State
from hcsp.policies import POLICIES, make_policy
from hcsp.scene.checker import Checker
from hcsp.scene.files import plain_data, read_scene_data

#: ``source`` is where an imported scene came from (plain data the planner does not read)
SCENE_KEYS: tuple[str, ...] = ("name", "description", "domain", "hierarchy", "defaults",
                               "source")
REQUIRED_SCENE_KEYS: tuple[str, ...] = ("name", "domain", "hierarchy")
DOMAIN_KEYS: tuple[str, ...] = ("type", "params")
PARALLEL_SCHEDULES: tuple[str, ...] = ("shortening", "tree", "tree-ordered")
"""The parallel schedules (:mod:`hcsp.parallel.factory`) a scene may name as its default."""


def default_specs() -> tuple[ParamSpec, ...]:
    """The schema of a scene's ``defaults`` section."""
    return (
        ParamSpec(
            "strategy", "choice", default="mcts", choices=tuple(POLICIES), doc="search strategy"
        ),
        ParamSpec("seed", "int", default=0, minimum=0, doc="the planner's seed"),
        ParamSpec("budget", "int", default=10000, minimum=1, doc="maximum planner iterations"),
        ParamSpec(
            "time_limit",
            "float",
            default=None,
            nullable=True,
            minimum=0.0,
            exclusive_minimum=True,
            doc="maximum planning seconds (null: no limit)",
        ),
        ParamSpec(
            "parallel",
            "choice",
            default=None,
            nullable=True,
            choices=PARALLEL_SCHEDULES,
            doc="the schedule `--workers N` uses, measured best for the scene (null: "
            "shortening where edges are planned motions, tree where they are cheap)",
        ),
    )


@dataclass(frozen=True)
class SceneDefaults:
    """How to plan the scene unless told otherwise."""

    strategy: str = "mcts"
    seed: int = 0
    budget: int = 10000
    time_limit: float | None = None
    parallel: str | None = None


@dataclass(frozen=True, eq=False)
class Scene:
    """A loaded scene: the world, the action hierarchy, the start state, defaults.

    Attributes:
        name: the scene's ``name``.
        description: its ``description`` ("" when absent).
        source: the file it came from (or the label given to
            :func:`scene_from_dict`).
        data: the scene as given (a deep copy of the plain data), for saving.
        normalized: the same scene spelled out: every action named, every
            parameter and default filled in. Loading it gives the same scene.
        domain: the domain type name (e.g. ``"gates"``).
        world: the built domain object (e.g. a ``GateWorld``).
        root: the root of the built action hierarchy.
        start_state: where planning starts.
        defaults: strategy, seed, budget, time limit and parallel schedule.
    """

    name: str
    description: str
    source: str
    data: dict[str, Any]
    normalized: dict[str, Any]
    domain: str
    world: Any
    root: Action
    start_state: State
    defaults: SceneDefaults = field(default_factory=SceneDefaults)

    def built_domain(self) -> BuiltDomain:
        """The world and start state, to build another hierarchy in (see ``built``)."""
        return BuiltDomain(self.world, self.start_state)

    def planner(
        self,
        *,
        strategy: str | None = None,
        seed: int | None = None,
        observers: Iterable[Observer] = (),
    ) -> Planner:
        """A fresh :class:`~hcsp.core.search.Planner`; None means the scene's default.

        Raises:
            ValueError: for an unknown strategy.
        """
        policy = make_policy(self.defaults.strategy if strategy is None else strategy)
        return Planner(
            self.root,
            self.start_state,
            policy,
            seed=self.defaults.seed if seed is None else int(seed),
            observers=observers,
        )


def load_scene(path: str | os.PathLike[str]) -> Scene:
    """Read, validate and build the scene file at ``path``.

    Raises:
        SceneError: anything wrong with the file, with its key path.
    """
    return scene_from_dict(read_scene_data(path), source=os.fspath(path))


def scene_from_dict(
    data: Any, *, source: str = "<dict>", built: BuiltDomain | None = None
) -> Scene:
    """Validate and build a scene from plain data (as :func:`yaml.safe_load` gives).

    ``built`` is a world already built from this scene's ``domain`` section
    (e.g. :meth:`Scene.built_domain` of an earlier load of it): the actions
    are built in it instead of building the domain again. The caller makes
    sure it matches (same type and parameters); worlds are reusable across
    planners.

    Raises:
        SceneError: the first problem found, with its key path.
    """
    ck = Checker(source)
    if data is None:
        ck.fail("", "empty scene; expected a mapping with keys " + ", ".join(REQUIRED_SCENE_KEYS))
    top = ck.mapping(data, "", "the top level")
    ck.keys(top, "", SCENE_KEYS)
    for key in REQUIRED_SCENE_KEYS:
        if key not in top:
            ck.fail(key, "missing required key")
    name = top["name"]
    if not isinstance(name, str) or not name.strip():
        ck.fail("name", f"expected a non-empty string, got {name!r}")
    description = top.get("description", "")
    if description is None:
        description = ""
    if not isinstance(description, str):
        ck.fail("description", f"expected a string, got {type(description).__name__}")

    raw_defaults = ck.mapping(top.get("defaults"), "defaults", "defaults", empty_ok=True)
    defaults = SceneDefaults(**ck.params(default_specs(), raw_defaults, "defaults", "defaults"))

    raw_domain = ck.mapping(top["domain"], "domain", "domain")
    ck.keys(raw_domain, "domain", DOMAIN_KEYS)
    if "type" not in raw_domain:
        ck.fail("domain.type", f"missing required key (known: {', '.join(DOMAINS.names())})")
    dname = raw_domain["type"]
    if not isinstance(dname, str) or dname not in DOMAINS:
        ck.fail("domain.type", DOMAINS.unknown_message(dname))
    dtype = DOMAINS.get(dname)
    ck.domain = dname
    raw_dparams = ck.mapping(raw_domain.get("params"), "domain.params", "params", empty_ok=True)
    dparams = ck.params(dtype.params, raw_dparams, "domain.params", f"domain {dname!r}")

    spec = ck.action(top["hierarchy"], "hierarchy", {})

    own_world = built is None
    try:
        if built is None:
            built = (dtype.build(dparams, source=source) if dtype.wants_source
                     else dtype.build(dparams))
    except ParamError as exc:
        ck.fail(f"domain.params.{exc.key}", exc.message)
    except Exception as exc:
        ck.fail("domain", f"cannot build domain {dname!r}: {exc}")
    if not isinstance(built, BuiltDomain):
        ck.fail("domain", f"builder of domain {dname!r} returned {type(built).__name__}")
    try:
        ctx = BuildContext(source, dname, built.world, built.start_state,
                           check_params=Checker(source).params)
        root = ck.build(spec, ctx)
        try:  # what the planner does first: catches hierarchies that never reach a primitive
            resolve_root(root, built.start_state, ExpansionContext(node_id=0, iteration=0))
        except ActionError as exc:
            ck.fail("hierarchy", str(exc))
    except BaseException:
        if own_world:  # a world built here for a scene that failed: nobody else will close it
            close = getattr(built.world, "close", None)
            if close is not None:
                close()
        raise

    normalized: dict[str, Any] = {"name": name, "description": description}
    normalized["domain"] = {"type": dname, "params": dparams}
    normalized["hierarchy"] = spec.normalized()
    normalized["defaults"] = dataclasses.asdict(defaults)
    return Scene(
        name=name,
        description=description,
        source=source,
        data=copy.deepcopy(plain_data(top)),
        normalized=copy.deepcopy(normalized),
        domain=dname,
        world=built.world,
        root=root,
        start_state=built.start_state,
        defaults=defaults,
    )
