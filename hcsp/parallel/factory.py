"""One factory for every parallel driver: ``hcsp plan``, ``hcsp bench parallel`` and the
workbench all make theirs here (:func:`make_driver`), and :func:`default_mode` is
the schedule ``--workers N`` picks by itself.

The schedules (``--parallel MODE``) and where each was measured best (see the
parallel search page of the docs):

* ``shortening`` — the sequential search one iteration at a time, arm-path
  shortening deferred to idle workers, long iterations speculated to fail
  (:class:`~hcsp.parallel.shortening_driver.ShorteningDriver`). The sequential
  planner's tree and trajectories. Best measured on long manipulation searches
  (table clearing), and the default where a hierarchy's edges are planned
  motions whose shortening can be deferred.
* ``tree`` — one shared tree, k expansions in flight, folded as they arrive
  (:class:`~hcsp.parallel.tree_driver.TreeDriver`): a broader search of its
  own. Best measured on short searches with many good alternatives (pick and
  place, which names it in its scene file) and on cheap edges (gates), and the
  default where nothing is deferred.
* ``tree-ordered`` — the same, folded in dispatch order: the same tree for a
  seed and k on any backend (k = 1: the in-process planner's tree); the
  schedule to reproduce a parallel run, not the fastest.

A scene names the schedule measured best for it in ``defaults.parallel``;
without one, :func:`default_mode` chooses by the hierarchy.

With one worker there is no idle worker to shorten on: the ``shortening``
schedule then runs as the tree driver with one expansion in flight, each edge
shortened inline — the same tree and trajectories, with no shortenings
outstanding at the end.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from hcsp.core.action import PrimitiveAction
from hcsp.core.search import Planner
from hcsp.parallel.backend import Backend
from hcsp.parallel.driver import Driver
from hcsp.parallel.jobs import SceneSpec
from hcsp.parallel.shortening_driver import ShorteningDriver
from hcsp.parallel.speculation import DEFAULT_SPECULATE_AFTER_S
from hcsp.parallel.tree_driver import TreeDriver
from hcsp.scene.loader import PARALLEL_SCHEDULES

MODES: tuple[str, ...] = PARALLEL_SCHEDULES
"""The schedules ``--parallel`` (and a scene's ``defaults.parallel``) names."""


@dataclass(frozen=True)
class Schedule:
    """A parallel schedule and its settings, as the flags give them.

    Attributes:
        mode: one of :data:`MODES`; None: the scene's default (:func:`default_mode`).
        in_flight: the tree schedules' expansions in flight (None: the workers).
        speculate_after_s: the shortening schedule's speculation delay (s; None:
            never speculate).
    """

    mode: str | None = None
    in_flight: int | None = None
    speculate_after_s: float | None = DEFAULT_SPECULATE_AFTER_S


def defers_shortening(planner: Planner) -> bool:
    """Whether any primitive of ``planner``'s hierarchy can defer its edges' shortening
    (it implements :meth:`PrimitiveAction.shorten`)."""
    return any(isinstance(a, PrimitiveAction) and type(a).shorten is not PrimitiveAction.shorten
               for a in planner.root_action.walk())


def default_mode(planner: Planner, spec: SceneSpec | None = None) -> str:
    """The schedule ``--workers N`` picks: the scene's own (``defaults.parallel``, the
    one measured best for it), else by ``planner``'s hierarchy: ``shortening`` where
    edges are planned motions with a shortening to defer, ``tree`` where they are not."""
    if spec is not None and spec.parallel is not None:
        return spec.parallel
    return "shortening" if defers_shortening(planner) else "tree"


def check_mode(mode: str | None, *, in_flight: int | None = None,
               speculate_given: bool = False) -> None:
    """Refuse settings that do not belong to ``mode`` (ValueError, one line naming
    the flag); ``mode`` None (the scene's default) accepts every setting, which
    then applies where it can."""
    if mode is not None and mode not in MODES:
        raise ValueError(f"--parallel: unknown schedule {mode!r} (known: {', '.join(MODES)})")
    if in_flight is not None and in_flight < 1:
        raise ValueError(f"--in-flight must be >= 1, got {in_flight}")
    if mode == "shortening" and in_flight is not None:
        raise ValueError("--in-flight sets the tree schedules' expansions in flight: the "
                         "shortening schedule keeps one iteration in flight")
    if mode in ("tree", "tree-ordered") and speculate_given:
        raise ValueError("--speculate-after belongs to the shortening schedule "
                         f"(--parallel {mode} speculates nothing)")


def make_driver(planner: Planner, backend: Backend, spec: SceneSpec, *,
                schedule: Schedule = Schedule()) -> Driver:
    """The driver of ``schedule`` for ``planner``.

    Args:
        planner: a fresh planner (e.g. ``scene.planner(seed=...)``).
        backend: where expansions run; started on ``spec`` if it is not.
        spec: the scene the workers build (the planner's).

    Keyword Args:
        schedule: the mode (None: :func:`default_mode`) and its settings.

    Raises:
        ValueError: an unknown mode or a setting it does not take.
    """
    check_mode(schedule.mode, in_flight=schedule.in_flight)
    chosen = default_mode(planner, spec) if schedule.mode is None else schedule.mode
    if chosen == "shortening":
        if backend.workers < 2:
            return TreeDriver(planner, backend, spec, in_flight=1, ordered=True)
        return ShorteningDriver(planner, backend, spec,
                                speculate_after_s=schedule.speculate_after_s)
    return TreeDriver(planner, backend, spec, in_flight=schedule.in_flight,
                      ordered=chosen == "tree-ordered")


def scene_driver(scene: Any, backend: Backend, *, schedule: Schedule = Schedule(),
                 strategy: str | None = None, seed: int | None = None,
                 observers: Any = ()) -> Driver:
    """:func:`make_driver` for a loaded scene: its planner (``strategy``, ``seed``,
    ``observers``) and its :class:`SceneSpec`."""
    planner = scene.planner(strategy=strategy, seed=seed, observers=observers)
    return make_driver(planner, backend, SceneSpec.from_scene(scene), schedule=schedule)
