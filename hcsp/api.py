"""The Python API for scripts and notebooks: load a scene, step the planner, watch it.

The same calls ``hcsp plan`` makes, in a few names::

    from hcsp import api

    scene = api.load_scene("scenes/gates_3.yaml")     # entry-point plugins load first
    planner = api.plan(scene, seed=1)                  # a ScenePlanner
    planner.subscribe(print)                           # every event, as it happens
    planner.step()                                     # one iteration (Alg. 1)
    result = planner.run()                             # the scene's budget, to a solution
    print(result.solved, len(planner.tree))

* :func:`load_scene` — :func:`hcsp.scene.load_scene` after loading plugins (the
  installed ``hcsp.plugins`` entry points, as every ``hcsp`` command does, and
  any named ones): a scene the command line plans loads here too.
* :func:`plan` — a :class:`ScenePlanner`: the scene with a fresh
  :class:`~hcsp.core.search.Planner` (:meth:`hcsp.scene.Scene.planner`), whose
  ``run`` defaults to the scene's budget and time limit.
* observers are plain callables receiving each event (:mod:`hcsp.core.events`,
  re-exported here: :class:`NodeAdded`, :class:`SolutionFound`, ...).
* ``hcsp_app.serve(planner)`` serves the web workbench on a :class:`ScenePlanner`
  (the workbench package, :mod:`hcsp_app`; ``hcsp`` never imports it).
"""

from __future__ import annotations

import os
from collections.abc import Iterable
from dataclasses import dataclass

from hcsp.core.events import (
    Event,
    NodeAdded,
    NodeSelected,
    NodesLocked,
    Observer,
    SearchExhausted,
    SearchStarted,
    SolutionFound,
    StepFinished,
)
from hcsp.core.search import Planner, RunResult, StepResult
from hcsp.core.tree import Node, TrajectoryTree
from hcsp.scene import Scene, SceneError
from hcsp.scene import load_scene as load_scene_file
from hcsp.scene.plugins import (
    Plugin,
    PluginError,
    load_entry_point_plugins,
    load_plugin,
    load_plugins,
)


def load_scene(path: str | os.PathLike[str], *, plugins: Iterable[str] = (),
               entry_points: bool = True) -> Scene:
    """Load the scene file at ``path``, plugins first.

    Args:
        plugins: plugin targets to load (``module`` or ``module:function``), as
            ``--plugin`` does.
        entry_points: load the installed ``hcsp.plugins`` entry points too (unless
            ``HCSP_NO_PLUGINS=1``), as every ``hcsp`` command does.

    Raises:
        SceneError: the file has errors (one line, naming the key path).
        PluginError: a plugin does not load (one line, naming it).
    """
    if entry_points:
        load_entry_point_plugins()
    load_plugins(plugins)
    return load_scene_file(path)


@dataclass(eq=False)
class ScenePlanner:
    """A scene and a planner growing its trajectory tree.

    Attributes:
        scene: the loaded scene (world, hierarchy, start state, defaults).
        planner: the :class:`~hcsp.core.search.Planner` (``step``, ``run``,
            ``tree``, ``subscribe``), for anything this wrapper does not cover.
    """

    scene: Scene
    planner: Planner

    @property
    def strategy(self) -> str:
        """The search strategy's name (``mcts``, ``normalized``, ...)."""
        return self.planner.policy.name

    @property
    def seed(self) -> int:
        return self.planner.seed

    @property
    def tree(self) -> TrajectoryTree:
        return self.planner.tree

    @property
    def iteration(self) -> int:
        """Iterations done so far."""
        return self.planner.iteration

    @property
    def solved(self) -> bool:
        return self.planner.tree.solved

    def subscribe(self, observer: Observer) -> Observer:
        """Call ``observer(event)`` on every event from now on; returns it (so it
        works as a decorator)."""
        self.planner.subscribe(observer)
        return observer

    def step(self) -> StepResult:
        """One iteration: select a node, expand it, plan the edge (thesis Alg. 1)."""
        self.planner.start()
        return self.planner.step()

    def run(self, *, budget: int | None = None, time_limit: float | None = None,
            until_solved: bool = True) -> RunResult:
        """Step until solved (if ``until_solved``), ``budget`` more iterations or
        ``time_limit`` seconds; None takes the scene's defaults (as ``hcsp plan``)."""
        d = self.scene.defaults
        return self.planner.run(budget=d.budget if budget is None else budget,
                                time_limit=d.time_limit if time_limit is None else time_limit,
                                until_solved=until_solved)

    def solution(self) -> list[Node]:
        """The solution's nodes from the root to the goal (empty when unsolved)."""
        return [self.tree[i] for i in self.tree.solution()]


def plan(scene: Scene | str | os.PathLike[str], *, strategy: str | None = None,
         seed: int | None = None, observers: Iterable[Observer] = (),
         plugins: Iterable[str] = ()) -> ScenePlanner:
    """A :class:`ScenePlanner` on ``scene`` (a loaded scene, or a file for
    :func:`load_scene`); ``strategy`` and ``seed`` None take the scene's defaults.

    Raises:
        SceneError, PluginError: as :func:`load_scene`.
        ValueError: an unknown strategy.
    """
    if not isinstance(scene, Scene):
        scene = load_scene(scene, plugins=plugins)
    else:
        load_plugins(plugins)
    return ScenePlanner(scene, scene.planner(strategy=strategy, seed=seed,
                                             observers=observers))


__all__ = [
    "Event",
    "Node",
    "NodeAdded",
    "NodeSelected",
    "NodesLocked",
    "Observer",
    "Plugin",
    "PluginError",
    "RunResult",
    "Scene",
    "SceneError",
    "ScenePlanner",
    "SearchExhausted",
    "SearchStarted",
    "SolutionFound",
    "StepFinished",
    "StepResult",
    "TrajectoryTree",
    "load_plugin",
    "load_plugins",
    "load_scene",
    "plan",
]
