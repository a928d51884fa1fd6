"""What every parallel driver is: the :class:`Driver` protocol, one result type, one loop.

A driver grows an ordinary :class:`~hcsp.core.search.Planner`'s tree — its
policy, seed and observers stay in the driver's process — while expansions
(and the work they defer) run on a :class:`~hcsp.parallel.backend.Backend`'s
workers. Two schedules are kept (:mod:`hcsp.parallel.factory` picks one):

* :class:`~hcsp.parallel.tree_driver.TreeDriver` — one shared tree, k
  expansions in flight (``tree``; ``tree-ordered`` folds them in dispatch
  order, reproducibly);
* :class:`~hcsp.parallel.shortening_driver.ShorteningDriver` — the sequential
  search one iteration at a time, each arm path's shortening on an idle worker,
  long iterations speculated to fail (``shortening``): the sequential tree.

A driver is stepped in three calls, so that the workbench can hold its lock
around the first and the last only: :meth:`Driver.dispatch` (send what may
start now), :meth:`Driver.collect` (wait for outcomes; touches neither tree nor
policy) and :meth:`Driver.fold` (add what came back to the tree).
:func:`run_driver` is the one loop over them, with its stop condition
(:class:`Stop`) and its :class:`DriverResult`. Times are wall-clock seconds.
"""

from __future__ import annotations

import time
from collections import Counter
from dataclasses import dataclass
from typing import Protocol

from hcsp.core.action import PlanResult, Sample
from hcsp.core.events import NodeSelected, StepFinished
from hcsp.core.search import Expansion, Planner, RunResult
from hcsp.core.trajectory import Trajectory
from hcsp.core.tree import Node, TrajectoryTree
from hcsp.parallel.backend import Backend
from hcsp.parallel.jobs import ExpansionJob, SceneSpec

# -- events (beside the planner's own) ------------------------------------------------------


@dataclass(frozen=True)
class ExpansionDispatched:
    """Iteration ``iteration``'s expansion of ``node_id`` through ``action_path`` left
    for a worker (it is in flight until the :class:`NodeAdded` of that iteration)."""

    iteration: int
    node_id: int
    action_path: tuple[str, ...]


@dataclass(frozen=True)
class ExpansionAbandoned:
    """The run stopped (solved, time limit) before this expansion was folded in."""

    iteration: int
    node_id: int


@dataclass(frozen=True)
class EdgeShortened:
    """Node ``node_id``'s edge got its final trajectory (``trajectory``; None: the one
    it had stands), ``elapsed_s`` after the node was added; ``reason`` says why a
    shortening was lost or failed ("" otherwise)."""

    iteration: int
    node_id: int
    trajectory: Trajectory | None
    elapsed_s: float
    reason: str = ""


# -- stop condition, counters, result ---------------------------------------------------------


@dataclass(frozen=True)
class Stop:
    """When the search stops growing the tree (a time limit is the caller's).

    Attributes:
        until_solved: stop at the first solution.
        until_iteration: dispatch no iteration past this one (None: no budget).
    """

    until_solved: bool = True
    until_iteration: int | None = None

    def reached(self, planner: Planner) -> str | None:
        """``"solved"`` or ``"budget"`` when the search must not go on, else None."""
        if self.until_solved and planner.tree.solved:
            return "solved"
        if self.until_iteration is not None and planner.iteration >= self.until_iteration:
            return "budget"
        return None


@dataclass(frozen=True)
class DriverResult(RunResult):
    """:class:`~hcsp.core.search.RunResult` plus what parallel search adds.

    Attributes:
        mode: the driver's schedule (``tree``, ``tree-ordered``, ``shortening``).
        wall_s: wall time of the run (s), from the first dispatch to the stop.
        search_wall_s: wall time until the search stopped (s); the shortening
            driver then waits for the last shortenings it needs.
        abandoned: expansions dispatched but not folded (the run stopped first).
        expansions: expansions folded into the tree.
        lost: of those, folded as failed because their worker crashed or timed out.
        shortened: edges whose trajectory was replaced by the shortened one.
        kept_unshortened: shortenings that kept the edge's trajectory (the
            shortened path failed the re-check: the unshortened one is the
            sequential result).
        unshortened: shortenings not done when the run stopped: cut short by a time
            limit, or of edges off the solution path once it was found.
        shortening_lost: shortenings lost with their worker, or failed (their edges
            keep the unshortened trajectory).
        shortening_reasons: why those were lost or failed, in order.
        speculated: iterations speculated to fail while they ran.
        speculation_held: of those, speculations their outcome confirmed.
        speculative_dropped: expansions grown past a refuted speculation (done or
            running, thrown away).
    """

    mode: str = ""
    wall_s: float = 0.0
    search_wall_s: float = 0.0
    expansions: int = 0
    abandoned: int = 0
    lost: int = 0
    shortened: int = 0
    kept_unshortened: int = 0
    unshortened: int = 0
    shortening_lost: int = 0
    shortening_reasons: tuple[str, ...] = ()
    speculated: int = 0
    speculation_held: int = 0
    speculative_dropped: int = 0


COUNTED: tuple[str, ...] = ("expansions", "lost", "shortened", "kept_unshortened",
                            "shortening_lost", "speculated", "speculation_held",
                            "speculative_dropped")
"""The :class:`DriverResult` fields a driver counts as it goes (:attr:`Driver.counters`);
a run reports how much each grew."""


# -- the protocol -----------------------------------------------------------------------------


class Driver(Protocol):
    """A parallel schedule for one planner's tree (see the module docstring).

    Attributes:
        planner: the planner whose tree, policy and observers are used.
        backend: where expansions run (started on the planner's scene).
        mode: the schedule's name.
        exhausted: nothing was expandable when the driver asked last.
        counters: the :data:`COUNTED` counts of what it has done so far.
        reasons: why shortenings were lost or failed so far.
    """

    planner: Planner
    backend: Backend
    mode: str
    exhausted: bool
    counters: Counter[str]
    reasons: list[str]

    @property
    def tree(self) -> TrajectoryTree: ...

    @property
    def in_flight(self) -> dict[int, int]:
        """Iteration -> source node of every expansion on a worker, in dispatch order."""
        ...

    @property
    def searching(self) -> bool:
        """An iteration of the search is in flight (after :meth:`dispatch`: the search
        has not stopped)."""
        ...

    def dispatch(self, stop: Stop) -> int:
        """Send what may start now under ``stop``; how many jobs went out."""
        ...

    def collect(self, timeout: float | None) -> int:
        """Wait at most ``timeout`` s for outcomes and keep them for :meth:`fold`; how
        many arrived. Touches neither the tree nor the policy."""
        ...

    def fold(self, stop: Stop, *, limit: int | None = None) -> int:
        """Add the outcomes that came back to the tree (at most ``limit`` expansions'
        worth); how many expansions were folded."""
        ...

    def finished(self, stop: Stop) -> bool:
        """The run under ``stop`` has nothing left to do: the search has stopped
        (solved, budget, nothing expandable) and nothing it waits for is in flight."""
        ...

    @property
    def background(self) -> int:
        """Jobs in flight or waiting that do not grow the tree (shortenings)."""
        ...

    def wake_at(self) -> float | None:
        """When (``perf_counter``, s) the driver has something to do without an
        outcome arriving (None: nothing)."""
        ...

    def restart_clock(self) -> None:
        """Planning time counts from now (after a pause: paused time is not planning)."""
        ...

    def abandon(self) -> tuple[int, int]:
        """Drop everything in flight: ``(expansions abandoned, shortenings left undone)``."""
        ...

    def run(self, *, budget: int | None = None, time_limit: float | None = None,
            until_solved: bool = True) -> DriverResult:
        """:func:`run_driver` on this driver."""
        ...


class DriverBase:
    """What both drivers share: the planner, backend and scene, the counters, the
    planning clock, jobs for the planner's primitives, and :meth:`run`.

    Args:
        planner: a fresh planner (e.g. ``scene.planner(seed=...)``); its tree,
            policy and observers are used as they are.
        backend: a started backend (:meth:`Backend.start` with ``spec``), or one
            this driver starts.
        spec: the scene the backend's workers build (the planner's scene).
    """

    mode = ""

    def __init__(self, planner: Planner, backend: Backend, spec: SceneSpec) -> None:
        self.planner, self.backend, self.spec = planner, backend, spec
        self.exhausted = False
        self.counters: Counter[str] = Counter()
        self.reasons: list[str] = []
        self._index = {id(a): i for i, a in enumerate(planner.root_action.walk())}
        self._last_fold = time.perf_counter()
        backend.ensure_started(spec)

    @property
    def tree(self) -> TrajectoryTree:
        return self.planner.tree

    def restart_clock(self) -> None:
        self._last_fold = time.perf_counter()

    def job(self, exp: Expansion, *, node_id: int, phase: str = "full",
            defer_shortening: bool = False) -> ExpansionJob:
        """The job finishing ``exp`` from its source node's state (or shortening its
        edge, ``phase="shorten"``), the new node expected to get ``node_id``."""
        source = self.planner.tree[exp.selection.node_id].state
        return ExpansionJob.of(exp, source, node_id=node_id,
                               action_index=self._index[id(exp.option.primitive)],
                               scene_key=self.spec.key, phase=phase,
                               defer_shortening=defer_shortening)

    def run(self, *, budget: int | None = None, time_limit: float | None = None,
            until_solved: bool = True) -> DriverResult:
        """:func:`run_driver` on this driver."""
        return run_driver(self, budget=budget, time_limit=time_limit,  # type: ignore[arg-type]
                          until_solved=until_solved)


def commit_timed(planner: Planner, expansion: Expansion, sample: Sample, result: PlanResult,
                 work_s: float, last_fold: float) -> tuple[Node, float]:
    """Steps 4–5 of an expansion that ran elsewhere, as the in-process planner emits
    them: :class:`NodeSelected`, the commit, the wall time since ``last_fold``
    (a ``perf_counter`` value, s) added to the planning time, :class:`StepFinished`.
    Returns the new node and the fold's time (the next ``last_fold``)."""
    planner.emit(NodeSelected(expansion.iteration, expansion.selection))
    node = planner.commit(expansion, sample, result, work_s)
    now = time.perf_counter()
    planner.planning_time_s += now - last_fold
    planner.emit(StepFinished(expansion.iteration, now - last_fold))
    return node, now


def run_driver(driver: Driver, *, budget: int | None = None, time_limit: float | None = None,
               until_solved: bool = True) -> DriverResult:
    """Grow ``driver``'s tree until solved (if ``until_solved``), ``budget`` more
    iterations dispatched, ``time_limit`` seconds of wall time, or exhaustion — and
    until what the driver still waits for has come back (the shortening driver's
    shortenings; a time limit cuts that short too). Whatever is still in flight
    then is abandoned.

    Raises:
        ValueError: no stop condition at all.
    """
    if budget is None and time_limit is None and not until_solved:
        raise ValueError("run() needs a budget, a time limit or until_solved=True")
    planner = driver.planner
    planner.start()
    stop = Stop(until_solved, None if budget is None else planner.iteration + budget)
    before, reasons_before = Counter(driver.counters), len(driver.reasons)
    t0 = time.perf_counter()
    driver.restart_clock()
    timed_out = False
    search_wall: float | None = None
    while True:
        now = time.perf_counter()
        if stop.reached(planner) == "solved" and driver.finished(stop):
            break
        if time_limit is not None and now - t0 >= time_limit:
            timed_out = True
            break
        driver.dispatch(stop)
        if search_wall is None and not driver.searching:
            search_wall = time.perf_counter() - t0
        if driver.finished(stop):
            break
        timeout = None if time_limit is None else max(time_limit - (now - t0), 0.0)
        wake = driver.wake_at()
        if wake is not None:
            due = max(wake - time.perf_counter(), 0.0)
            timeout = due if timeout is None else min(timeout, due)
        driver.collect(timeout)
        driver.fold(stop)
    abandoned, unshortened = driver.abandon()
    wall = time.perf_counter() - t0
    if timed_out:
        stopped_by = "time_limit"
    else:
        stopped_by = stop.reached(planner) or ("exhausted" if driver.exhausted else "budget")
    return DriverResult(
        solved=planner.tree.solved, iterations=planner.iteration,
        planning_time_s=planner.planning_time_s, stopped_by=stopped_by,
        solution=tuple(planner.tree.solution()), mode=driver.mode, wall_s=wall,
        search_wall_s=wall if search_wall is None else search_wall, abandoned=abandoned,
        unshortened=unshortened, shortening_reasons=tuple(driver.reasons[reasons_before:]),
        **{name: driver.counters[name] - before[name] for name in COUNTED})
