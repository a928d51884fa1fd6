"""A planning session: one scene's planner stepped in a background thread.

The workbench's GUI callbacks never plan themselves: they send commands
(:meth:`PlanningSession.run`, :meth:`pause`, :meth:`step`, :meth:`reset`) to
the session, whose worker thread calls :meth:`hcsp.core.search.Planner.step`.
Readers take :attr:`PlanningSession.lock` to look at the tree consistently and
watch :attr:`PlanningSession.version`, which grows after every change, to know
when to redraw. One session serves every browser tab.
"""

from __future__ import annotations

import threading
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from hcsp.core.events import Event, NodeSelected, StepFinished
from hcsp.core.policy import Selection
from hcsp.core.search import Planner
from hcsp.parallel import EdgeShortened, Schedule, Stop
from hcsp.scene import Scene, load_scene
from hcsp_app.parallel_run import ParallelRun
from hcsp_app.session_settings import HistoryPoint, SessionSettings, check_settings


@dataclass
class _Status:
    running: bool = False
    steps_wanted: int = 0
    error: str = ""
    history: list[HistoryPoint] = field(default_factory=list)


class PlanningSession:
    """Owns a scene and its planner and steps it on a worker thread.

    Args:
        scene_path: the scene file to plan.
        strategy, seed, budget: None takes the scene's defaults.
        on_error: called (from the worker thread) with a one-line message when
            a step raises; the session pauses and keeps its tree.
        on_change: called (with :attr:`lock` held, from whichever thread made
            the change) each time :attr:`version` grows; keep it short, e.g.
            set an event that wakes a render loop.
        workers: 0 plans in the worker thread itself; N >= 1 grows the tree on N
            worker processes (:mod:`hcsp_app.parallel_run`) with ``schedule``;
            a step then folds that many iterations.
        ray: run the workers as Ray actors: ``""`` on a new local Ray instance,
            else the cluster at that address (``workers`` 0: one per CPU).
        schedule: the parallel schedule (None: each scene's default, as
            ``hcsp plan --workers N`` picks it).
        expansion_timeout_s: a worker taking longer over one expansion is
            replaced and the expansion counts as failed.
        scene: the scene of ``scene_path`` already loaded (None: load the file).
        planner: a planner of ``scene`` built elsewhere (e.g. in a script, see
            :func:`hcsp_app.serve`), possibly stepped already: the session steps it
            on (its strategy and seed become the settings; its observers stay). A
            reset makes a fresh planner as usual.

    :attr:`watchers` are called with every planner event (on the planner's
    thread, :attr:`lock` held), whichever planner a reset makes; e.g.
    :class:`hcsp_app.executing.ExecutionDriver`.
    """

    def __init__(
        self,
        scene_path: str | Path,
        *,
        strategy: str | None = None,
        seed: int | None = None,
        budget: int | None = None,
        on_error: Callable[[str], None] | None = None,
        on_change: Callable[[], None] | None = None,
        workers: int = 0,
        ray: str | None = None,
        schedule: Schedule | None = None,
        expansion_timeout_s: float = 300.0,
        scene: Scene | None = None,
        planner: Planner | None = None,
    ) -> None:
        if planner is not None:
            if scene is None:
                raise ValueError("a planner needs its scene (scene=...)")
            strategy, seed = planner.policy.name, planner.seed
        if isinstance(workers, bool) or int(workers) != workers or workers < 0:
            raise ValueError(f"workers must be an integer >= 0, got {workers}")
        self._parallel = (ParallelRun(int(workers), ray=ray, schedule=schedule,
                                      expansion_timeout_s=expansion_timeout_s)
                          if workers or ray is not None else None)
        #: iterations folded into the tree and announced (StepFinished) since the reset
        self._confirmed = 0
        self.lock = threading.RLock()
        self.version = 0
        self.on_error = on_error
        self.on_change = on_change
        self.watchers: list[Callable[[Event], None]] = []
        self._wake = threading.Condition(self.lock)
        self._closed = False
        self._status = _Status()
        self.last_selection: Selection | None = None
        #: showing a recorded run (:meth:`show_replay`) rather than planning
        self.replaying = False
        self._shelved: Scene | None = None
        self.scene: Scene
        self.planner: Planner
        self.settings: SessionSettings
        try:
            self._load(Path(scene_path), strategy, seed, budget, reuse=scene, adopt=planner)
        except BaseException:
            if self._parallel is not None:
                self._parallel.close()
            raise
        self._worker = threading.Thread(target=self._loop, name="hcsp-planner", daemon=True)
        self._worker.start()

    # -- commands (any thread) ----------------------------------------------------

    def run(self) -> None:
        """Plan until solved, the budget is spent, or :meth:`pause`."""
        with self.lock:
            if not self._status.running:
                self._status.running = True
                self._changed()
            self._wake.notify_all()

    def pause(self) -> None:
        """Stop after the iteration in progress."""
        with self.lock:
            if self.running:
                self._status.running = False
                self._status.steps_wanted = 0
                self._changed()

    def step(self, n: int = 1) -> None:
        """Plan ``n`` more iterations (then pause); ignored while running."""
        if n < 1:
            raise ValueError(f"steps must be >= 1, got {n}")
        with self.lock:
            if not self._status.running:
                self._status.steps_wanted += int(n)
                self._wake.notify_all()

    def reset(
        self,
        *,
        scene_path: str | Path | None = None,
        strategy: str | None = None,
        seed: int | None = None,
        budget: int | None = None,
    ) -> None:
        """A fresh tree, optionally for another scene, strategy, seed or budget.

        The new scene is loaded before anything is replaced, so a scene with
        errors raises :class:`hcsp.scene.SceneError` and leaves the session as
        it was. ``budget`` and ``seed`` are validated the same way (ValueError).
        """
        s = self.settings
        path = Path(scene_path) if scene_path is not None else s.scene_path
        same_scene = path == s.scene_path and not self.replaying
        self._load(
            path,
            strategy if strategy is not None else s.strategy,
            seed if seed is not None else s.seed,
            budget if budget is not None else s.budget,
            reuse=self.scene if same_scene else None,
        )

    def use_scene(self, scene: Scene, path: str | Path | None = None) -> None:
        """A fresh tree for an already built ``scene`` (e.g. the builder's edited one).

        Strategy, seed and budget stay; ``path`` (default: the current one) becomes
        the scene file the settings name. The old scene's world is closed unless
        ``scene`` shares it.
        """
        s = self.settings
        self._load(Path(path) if path is not None else s.scene_path, s.strategy, s.seed,
                   s.budget, reuse=scene)

    def show_replay(self, scene: Scene, planner: Any) -> None:
        """Show a recorded run: ``planner`` is a stand-in that never plans (its
        ``exhausted`` is true), ``scene`` the recording's. The settings stay; a later
        :meth:`reset` loads the settings' scene file again."""
        with self.lock:
            if not self.replaying:
                self._shelved = self.scene  # its world is closed with the replay's
            if self._parallel is not None:
                self._parallel.release()
            self.scene, self.planner = scene, planner
            self.replaying = True
            self._status.running = False
            self._status.steps_wanted = 0
            self._status.history = []
            self.last_selection = None
            self._changed()

    def touch(self) -> None:
        """Tell readers the tree changed (e.g. a replay moved to another iteration)."""
        with self.lock:
            self._changed()

    def close(self) -> None:
        """Stop the worker thread (the planner is left as it is)."""
        with self.lock:
            self._closed = True
            self._status.running = False
            self._wake.notify_all()
        self._worker.join(timeout=30)
        if self._parallel is not None:
            self._parallel.close()

    # -- reading (take ``lock`` for a consistent view) ---------------------------

    @property
    def running(self) -> bool:
        return self._status.running or self._status.steps_wanted > 0

    @property
    def history(self) -> list[HistoryPoint]:
        return self._status.history

    @property
    def iteration(self) -> int:
        return self.planner.iteration

    @property
    def solved(self) -> bool:
        return self.planner.tree.solved

    @property
    def workers(self) -> int:
        """Worker processes planning expansions (0: the planner thread plans them)."""
        return 0 if self._parallel is None else self._parallel.workers

    @property
    def backend_name(self) -> str:
        """Where the workers run: ``local`` processes or ``ray`` actors ("" without)."""
        return "" if self._parallel is None else self._parallel.backend_name

    @property
    def schedule(self) -> str:
        """The parallel schedule growing the tree ("" without workers)."""
        return "" if self._parallel is None or self.replaying else self._parallel.mode

    @property
    def in_flight(self) -> tuple[int, ...]:
        """Source node of each expansion on a worker, in dispatch order (empty without
        workers)."""
        return () if self._parallel is None else self._parallel.in_flight_sources()

    @property
    def done(self) -> bool:
        """Nothing more to plan: solved, budget spent (and nothing in flight), or
        nothing expandable."""
        p, par = self.planner, self._parallel
        if par is None or self.replaying:
            return p.tree.solved or p.exhausted or p.iteration >= self.settings.budget
        return par.finished(Stop(True, self.settings.budget))

    # -- internals ------------------------------------------------------------------

    def _load(
        self,
        path: Path,
        strategy: str | None,
        seed: int | None,
        budget: int | None,
        *,
        reuse: Scene | None = None,
        adopt: Planner | None = None,
    ) -> None:
        """Make ``path``'s scene (or ``reuse``) current with a fresh planner (or the
        planner ``adopt`` of that scene)."""
        check_settings(strategy, seed, budget)
        scene = reuse if reuse is not None else load_scene(path)  # may raise SceneError
        spec_backend = self._parallel.prepare(scene) if self._parallel is not None else None
        d = scene.defaults
        settings = SessionSettings(
            path,
            strategy if strategy is not None else d.strategy,
            int(seed) if seed is not None else d.seed,
            int(budget) if budget is not None else d.budget,
        )
        with self.lock:
            stale = [getattr(self, "scene", None), self._shelved]
            self._shelved = None
            if adopt is not None:
                planner = adopt
                planner.subscribe(self._observe)
            else:
                planner = scene.planner(
                    strategy=settings.strategy, seed=settings.seed, observers=[self._observe]
                )
            if self._parallel is not None and spec_backend is not None:
                self._parallel.attach(planner, *spec_backend)
            self.scene, self.planner, self.settings = scene, planner, settings
            self._confirmed = planner.iteration
            self.replaying = False
            self._status.running = False
            self._status.steps_wanted = 0
            self._status.history = []
            self.last_selection = None
            self._changed()
        worlds = {id(o.world): o.world for o in stale if o is not None}
        worlds.pop(id(scene.world), None)
        for world in worlds.values():  # worlds no scene uses any more
            close = getattr(world, "close", None)
            if close is not None:
                close()

    def _changed(self) -> None:
        """Bump :attr:`version` and tell the listener (caller holds :attr:`lock`)."""
        self.version += 1
        if self.on_change is not None:
            self.on_change()

    def _observe(self, event: Event) -> None:
        if isinstance(event, NodeSelected):
            self.last_selection = event.selection
        elif isinstance(event, StepFinished):
            self._iterated(self.planner)
        elif isinstance(event, EdgeShortened):
            self._changed()  # an edge's trajectory was replaced
        for watcher in self.watchers:
            watcher(event)

    def _loop(self) -> None:
        while True:
            parallel = None
            with self.lock:
                waited = False
                while not self._closed and not (
                    (self._status.running or self._status.steps_wanted > 0) and not self.done
                ) and not self._background():
                    if self.done and self.running:
                        self._status.running = False
                        self._status.steps_wanted = 0
                        self._changed()
                    self._wake.wait(timeout=0.5)
                    waited = True
                if self._closed:
                    return
                planner = self.planner
                if self._parallel is None or self.replaying:
                    self._guarded(self._step, planner)
                else:
                    parallel = self._parallel
                    self._guarded(self._dispatch, parallel, restart=waited)
            if parallel is not None:  # wait on the workers without the lock
                try:
                    parallel.collect(0.05)
                except Exception as exc:  # e.g. every worker died
                    with self.lock:
                        self._stop_with(exc)
                    continue
                with self.lock:
                    if self.planner is planner and not self._closed:
                        self._guarded(self._fold, parallel)
            time.sleep(0)  # let readers take the lock between iterations

    def _stop_with(self, exc: BaseException) -> None:
        """A bug or a lost backend, not an edge failure: report and pause (lock held)."""
        self._status.running = False
        self._status.steps_wanted = 0
        self._status.error = f"planning stopped: {type(exc).__name__}: {exc}"
        self._changed()
        if self.on_error is not None:
            self.on_error(self._status.error)

    def _guarded(self, fn: Callable[..., None], *args: Any, **kwargs: Any) -> None:
        try:
            fn(*args, **kwargs)
        except Exception as exc:
            self._stop_with(exc)

    def _step(self, planner: Planner) -> None:
        """One in-process iteration (lock held; its StepFinished counts it)."""
        planner.step()

    def _background(self) -> bool:
        """Shortenings are out while paused: the loop keeps folding them (lock held)."""
        par = self._parallel
        return par is not None and not self.replaying and par.background > 0

    def _stop(self) -> Stop:
        """How far the workers may take the search now (lock held): the budget while
        running, the steps wanted while stepping, no further while paused."""
        budget = self.settings.budget
        if self._status.running:
            return Stop(True, budget)
        return Stop(True, min(budget, self._confirmed + self._status.steps_wanted))

    def _dispatch(self, parallel: ParallelRun, *, restart: bool) -> None:
        """Send what the wanted iterations need (lock held)."""
        if restart:
            parallel.restart_clock()
        if parallel.dispatch(self._stop()):
            self._changed()

    def _fold(self, parallel: ParallelRun) -> None:
        """Fold the outcomes that came back, as many iterations as are wanted (lock held)."""
        limit = None if self._status.running else self._status.steps_wanted
        parallel.fold(self._stop(), limit=limit)
        if self.planner.tree.solved and parallel.finished(Stop(True, self.settings.budget)):
            parallel.abandon()  # what is still out once solved will not be wanted

    def _iterated(self, planner: Planner) -> None:
        """Count a wanted step, add a history point, tell readers (lock held)."""
        self._confirmed += 1
        if self._status.steps_wanted > 0:
            self._status.steps_wanted -= 1
        tree, stats = planner.tree, planner.policy.node_stats(0)
        self._status.history.append(HistoryPoint(
            planner.iteration, len(tree), tree.failed_count, float(stats.get("mu", float("nan")))))
        self._changed()
