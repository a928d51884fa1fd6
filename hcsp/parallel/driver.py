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
from dataclasses import dataclass, field, fields
from typing import Protocol

from hcsp.core.action import PlanResult, Sample
from hcsp.core.events import NodeSelected, StepFinished
from hcsp.core.search import Expansion, Planner, RunResult
from hcsp.core.trajectory import Trajectory
from hcsp.core.tree import Node, TrajectoryTree
from hcsp.parallel.backend import Backend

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


@dataclass
class DriverCounters:
    """What a driver has done since it was made (a run reports the difference).

    Attributes:
        expansions: expansions folded into the tree.
        lost: of those, folded as failed because their worker crashed or timed out.
        shortened: edges whose trajectory was replaced by the shortened one.
        kept_unshortened: shortenings that kept the edge's trajectory (the
            shortened path failed the re-check: the unshortened one is the
            sequential result).
        shortening_lost: shortenings lost with their worker, or failed (their edges
            keep the unshortened trajectory).
        speculated: iterations speculated to fail while they ran.
        speculation_held: of those, speculations their outcome confirmed.
        speculative_dropped: expansions grown past a refuted speculation (done or
            running, thrown away).
        reasons: why shortenings were lost, in order.
    """

    expansions: int = 0
    lost: int = 0
    shortened: int = 0
    kept_unshortened: int = 0
    shortening_lost: int = 0
    speculated: int = 0
    speculation_held: int = 0
    speculative_dropped: int = 0
    reasons: list[str] = field(default_factory=list)

    def copy(self) -> DriverCounters:
        return DriverCounters(**{f.name: getattr(self, f.name) for f in fields(self)}
                              | {"reasons": list(self.reasons)})

    def since(self, before: DriverCounters) -> dict[str, object]:
        """The counts since ``before`` (a :meth:`copy`), as :class:`DriverResult` fields."""
        out: dict[str, object] = {}
        for f in fields(self):
            if f.name == "reasons":
                out["shortening_reasons"] = tuple(self.reasons[len(before.reasons):])
            else:
                out[f.name] = getattr(self, f.name) - getattr(before, f.name)
        return out


@dataclass(frozen=True)
class DriverResult(RunResult):
    """:class:`~hcsp.core.search.RunResult` plus what parallel search adds.

    Attributes:
        mode: the driver's schedule (``tree``, ``tree-ordered``, ``shortening``).
        wall_s: wall time of the run (s), from the first dispatch to the stop.
        search_wall_s: wall time until the search stopped (s); the shortening
            driver then waits for the last shortenings it needs.
        abandoned: expansions dispatched but not folded (the run stopped first).
        unshortened: shortenings not done when the run stopped: cut short by a time
            limit, or of edges off the solution path once it was found.
        shortening_reasons: why shortenings were lost or failed.
        (the other fields: :class:`DriverCounters`, counted over this run.)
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


# -- the protocol -----------------------------------------------------------------------------


class Driver(Protocol):
    """A parallel schedule for one planner's tree (see the module docstring).

    Attributes:
        planner: the planner whose tree, policy and observers are used.
        backend: where expansions run (started on the planner's scene).
        mode: the schedule's name.
        exhausted: nothing was expandable when the driver asked last.
        counters: what it has done so far.
    """

    planner: Planner
    backend: Backend
    mode: str
    exhausted: bool
    counters: DriverCounters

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
    before = driver.counters.copy()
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
        unshortened=unshortened, **driver.counters.since(before))  # type: ignore[arg-type]
