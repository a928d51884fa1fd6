"""The shortening schedule: the sequential search on one worker, path shortening on the others.

OMPL's shortening of each found arm path decides neither whether an edge
succeeds nor where it ends (:mod:`hcsp.domains.manipulation.shortening`), and
it is a large share of a manipulation search's expansion time.
:class:`ShorteningDriver` runs the search exactly as the sequential planner
does — one iteration at a time, the policy's own choice on the real tree — but
plans each expansion with ``defer_shortening``: when the unshortened path
passes the re-check the edge is folded in at once and its shortening
(:attr:`PlanResult.shortening`) becomes a job of its own for an idle worker
(:meth:`PrimitiveAction.shorten`, phase ``"shorten"``); when it returns, the
node's trajectory is replaced (:class:`EdgeShortened`).

Scheduling: a shortening is sent only to a worker that is idle while an
iteration is in flight (so it never holds up the next iteration: that one goes
to the worker the last one freed), and to every idle worker once the search
has stopped. A run that stops at its first solution ends when the edges of the
solution path are shortened (they go first); the shortenings of other edges
still out are then dropped, and those edges keep their unshortened — valid —
paths. A run to a budget ends when every shortening is back. So **the tree and
the solution's trajectories are the sequential planner's** (every trajectory,
for a run to a budget), node for node, whatever the backend or timing (a
shortening runs on its own seed). A time limit can leave edges unshortened; a
lost shortening (crashed or hung worker) leaves its edge unshortened too, with
the reason, and the search goes on.

With ``speculate_after_s`` (default 0.15 s), an iteration that has run that
long while a worker is idle is speculated to fail and the search goes on past
it on that worker (:mod:`hcsp.parallel.speculation`): the tree is still the
sequential planner's, and a search whose long expansions fail (most do) no
longer waits for them. Times are wall-clock seconds.
"""

from __future__ import annotations

import time
from collections import deque
from dataclasses import dataclass, replace

from hcsp.core.events import SearchExhausted
from hcsp.core.search import Expansion, Planner
from hcsp.parallel.backend import Backend
from hcsp.parallel.driver import (
    DriverBase,
    EdgeShortened,
    ExpansionDispatched,
    Stop,
    commit_timed,
)
from hcsp.parallel.jobs import ExpansionJob, ExpansionOutcome, SceneSpec, decode_trajectory
from hcsp.parallel.speculation import (
    DEFAULT_SPECULATE_AFTER_S,
    Flight,
    Speculation,
    check_speculate_after,
)


@dataclass(eq=False)
class _Waiting:
    node_id: int
    iteration: int
    job: ExpansionJob
    added_at: float


class Shortenings:
    """The deferred shortenings of a driver's tree: queued, sent to idle workers,
    folded back into the tree (:class:`EdgeShortened`), counted in the driver's
    counters."""

    def __init__(self, driver: DriverBase) -> None:
        self.driver = driver
        self.planner, self.backend, self.counters = driver.planner, driver.backend, driver.counters
        self._waiting: deque[_Waiting] = deque()
        self._running: dict[int, _Waiting] = {}

    def __len__(self) -> int:
        """Shortenings waiting or running."""
        return len(self._waiting) + len(self._running)

    def add(self, exp: Expansion, node_id: int, shortening: object) -> None:
        """Queue the shortening of node ``node_id``'s edge (added by ``exp``)."""
        job = replace(self.driver.job(exp, node_id=node_id, phase="shorten"),
                      shortening=shortening)
        self._waiting.append(_Waiting(node_id, exp.iteration, job, time.perf_counter()))

    def top_up(self) -> None:
        """Send waiting shortenings to the workers that are idle now."""
        while self._waiting and self.backend.idle_workers > 0:
            w = self._waiting.popleft()
            self._running[self.backend.submit(w.job)] = w

    def put_first(self, nodes: set[int]) -> None:
        """Move the waiting shortenings of ``nodes``' edges to the front (in order)."""
        first = [w for w in self._waiting if w.node_id in nodes]
        if first:
            rest = [w for w in self._waiting if w.node_id not in nodes]
            self._waiting = deque(first + rest)

    def outstanding(self, nodes: set[int]) -> bool:
        """Whether the shortening of any of ``nodes``' edges is waiting or running."""
        return (any(w.node_id in nodes for w in self._waiting)
                or any(w.node_id in nodes for w in self._running.values()))

    def accept(self, ticket: int, out: ExpansionOutcome) -> bool:
        """Fold ``out`` if ``ticket`` is a shortening's (else False: not ours)."""
        w = self._running.pop(ticket, None)
        if w is None:
            return False
        reason, traj = "", None
        if out.lost or not out.ok:
            self.counters["shortening_lost"] += 1
            reason = out.reason
            self.driver.reasons.append(reason)
        else:
            traj = decode_trajectory(out.trajectory)
            if traj is None:
                self.counters["kept_unshortened"] += 1
            else:
                self.counters["shortened"] += 1
                self.planner.tree[w.node_id].trajectory = traj
        self.planner.emit(EdgeShortened(w.iteration, w.node_id, traj,
                                        time.perf_counter() - w.added_at, reason))
        return True

    def abandon(self) -> int:
        """Drop every shortening left (their edges keep what they have); how many."""
        n = len(self)
        self.backend.discard(list(self._running))
        self._running.clear()
        self._waiting.clear()
        return n


class ShorteningDriver(DriverBase):
    """Grows ``planner``'s tree as the sequential planner does, shortening elsewhere
    (``planner``, ``backend``, ``spec``: see :class:`DriverBase`).

    Keyword Args:
        speculate_after_s: after this long (s) in flight, with a worker idle, an
            iteration is speculated to fail (:mod:`hcsp.parallel.speculation`);
            None: never.
    """

    mode = "shortening"

    def __init__(self, planner: Planner, backend: Backend, spec: SceneSpec, *,
                 speculate_after_s: float | None = DEFAULT_SPECULATE_AFTER_S) -> None:
        self.speculate_after_s = check_speculate_after(speculate_after_s)
        super().__init__(planner, backend, spec)
        self.shortenings = Shortenings(self)
        self._iteration: Flight | None = None  # the (real) iteration in flight
        self._spec: Speculation | None = None
        self._arrived: list[tuple[int, ExpansionOutcome]] = []

    @property
    def in_flight(self) -> dict[int, int]:
        flights = [self._iteration, None if self._spec is None else self._spec.flight]
        return {f[1].iteration: f[1].selection.node_id for f in flights if f is not None}

    @property
    def searching(self) -> bool:
        return self._iteration is not None

    @property
    def background(self) -> int:
        return len(self.shortenings)

    def wake_at(self) -> float | None:
        """When the iteration in flight may be speculated on (a worker is idle)."""
        if (self.speculate_after_s is None or self._spec is not None
                or self._iteration is None or self.backend.idle_workers == 0):
            return None
        return self._iteration[2] + self.speculate_after_s

    # -- the protocol -----------------------------------------------------------------------
    def dispatch(self, stop: Stop) -> int:
        planner, sent = self.planner, 0
        if self._iteration is None and stop.reached(planner) is None and not self.exhausted:
            exp = planner.propose(announce=False)
            if exp is None:
                self.exhausted = True
                planner.emit(SearchExhausted(planner.iteration))
            else:
                self._iteration = self._send(exp)
                self._announce(self._iteration)
                sent += 1
        wake = self.wake_at()
        if wake is not None and time.perf_counter() >= wake:
            assert self._iteration is not None
            self._spec, self._last_fold = Speculation.begin(planner, self._iteration[1],
                                                            self._last_fold)
            self.counters["speculated"] += 1
        if self._spec is not None:
            sent += self._grow_speculation(stop)
        # a shortening never holds up the next iteration: it only takes a worker the
        # search leaves idle (the iteration in flight has its own)
        solution = self._solution_waited_for(stop)
        if solution is not None:
            self.shortenings.put_first(solution)
        self.shortenings.top_up()
        return sent

    def collect(self, timeout: float | None) -> int:
        got = self.backend.wait(timeout)
        self._arrived.extend(got)
        return len(got)

    def fold(self, stop: Stop, *, limit: int | None = None) -> int:
        """Fold what came back; the real iteration's outcome waits while ``limit`` is 0
        (shortenings and the held speculative expansions are folded regardless)."""
        folded, kept = 0, []
        for ticket, out in self._arrived:
            if self._iteration is not None and ticket == self._iteration[0]:
                if limit is not None and folded >= limit:
                    kept.append((ticket, out))
                    continue
                folded += self._fold_iteration(out)
            elif (self._spec is not None and self._spec.flight is not None
                  and ticket == self._spec.flight[0]):
                self._fold_speculative(out)
            else:
                self.shortenings.accept(ticket, out)
        self._arrived = kept
        return folded

    def finished(self, stop: Stop) -> bool:
        searching = self._iteration is not None or self._spec is not None
        stopped = stop.reached(self.planner) is not None or self.exhausted
        if searching or not stopped:
            return False
        solution = self._solution_waited_for(stop)
        if solution is not None:  # the rest of the tree's shortenings are not waited for
            return not self.shortenings.outstanding(solution)
        return not self.shortenings

    def _solution_waited_for(self, stop: Stop) -> set[int] | None:
        """The solution path's nodes once a run that stops at its first solution has
        found it and stopped searching (only their shortenings are waited for)."""
        if (stop.reached(self.planner) != "solved" or self._iteration is not None
                or self._spec is not None):
            return None
        return set(self.planner.tree.solution())

    def abandon(self) -> tuple[int, int]:
        """Drop the iteration in flight and every shortening left (their edges keep the
        unshortened trajectory); a speculation still open is taken back."""
        left = self.shortenings.abandon()
        if self._spec is not None:
            spec, self._spec = self._spec, None
            self._take_back(spec)
        self._arrived.clear()
        if self._iteration is None:
            return 0, left
        self.backend.discard([self._iteration[0]])
        self._iteration = None
        return 1, left

    # -- jobs -------------------------------------------------------------------------------
    def _send(self, exp: Expansion) -> Flight:
        job = self.job(exp, node_id=len(self.planner.tree), defer_shortening=True)
        return self.backend.submit(job), exp, time.perf_counter()

    def _announce(self, flight: Flight) -> None:
        """:class:`ExpansionDispatched` for ``flight`` once it is in :attr:`in_flight`
        (a speculative expansion's event is held back with the speculation's others)."""
        exp = flight[1]
        self.planner.emit(ExpansionDispatched(exp.iteration, exp.selection.node_id,
                                              exp.option.path))

    def _commit(self, exp: Expansion, out: ExpansionOutcome,
                shortenings: list[tuple[Expansion, int, object]]) -> None:
        """Fold ``out`` into the planner's tree; note its deferred shortening."""
        sample, result = out.results()
        node, self._last_fold = commit_timed(self.planner, exp, sample, result,
                                             out.plan_time_s, self._last_fold)
        if out.shortening is not None and not out.lost and node.trajectory is not None:
            shortenings.append((exp, node.id, out.shortening))

    def _fold_iteration(self, out: ExpansionOutcome) -> int:
        """The real iteration's outcome: settle a speculation on it, or commit it; how
        many expansions that folded."""
        assert self._iteration is not None
        _, exp, _ = self._iteration
        self._iteration = None
        self.counters["lost"] += out.lost
        spec, self._spec = self._spec, None
        sample, result = out.results()
        if spec is not None and not result.ok:  # it failed, as speculated
            spec.confirm(self.planner, sample, result, out.plan_time_s)
            self.counters["speculation_held"] += 1
            self.counters["lost"] += spec.lost
            self.counters["expansions"] += 1 + spec.folded
            for args in spec.shortenings:
                self.shortenings.add(*args)
            self._iteration = spec.flight
            return 1 + spec.folded
        if spec is not None:
            self._take_back(spec)
        waiting: list[tuple[Expansion, int, object]] = []
        self._commit(exp, out, waiting)
        self.counters["expansions"] += 1
        for args in waiting:
            self.shortenings.add(*args)
        return 1

    def _take_back(self, spec: Speculation) -> None:
        """Refute ``spec``: rewind the planner (keeping the shortenings folded
        meanwhile) and discard its expansion still in flight."""
        spec.refute(self.planner, keep=lambda e: isinstance(e, EdgeShortened))
        self.counters["speculative_dropped"] += spec.folded + (spec.flight is not None)
        if spec.flight is not None:
            self.backend.discard([spec.flight[0]])

    def _fold_speculative(self, out: ExpansionOutcome) -> None:
        spec = self._spec
        assert spec is not None and spec.flight is not None
        _, exp, _ = spec.flight
        spec.flight = None
        spec.lost += out.lost
        spec.folded += 1
        self._commit(exp, out, spec.shortenings)

    def _grow_speculation(self, stop: Stop) -> int:
        """Send the speculative search's next expansion, unless it has stopped; 1 if one
        went out."""
        spec = self._spec
        assert spec is not None
        if spec.flight is not None or spec.stopped:
            return 0
        if stop.reached(self.planner) is not None:
            spec.stopped = True
            return 0
        exp = self.planner.propose(announce=False)
        if exp is None:
            spec.stopped = True  # decided again (and announced) once confirmed
            return 0
        spec.flight = self._send(exp)
        self._announce(spec.flight)
        return 1
