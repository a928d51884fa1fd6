"""Deferred refinement: the sequential search on one worker, path shortening on the others.

Path shortening is a quarter to two fifths of table clearing's expansion time (``hcsp bench
parallel-chain``), and it decides neither whether an edge succeeds nor where
it ends (:mod:`hcsp.manipulation.shortening`). :class:`RefiningPlanner` runs
the search exactly as the sequential planner does — one iteration at a time,
the policy's own choice on the real tree — but each expansion is planned with
``defer_refinement``: when the unshortened path passes the re-check the edge
is folded in at once and its shortening (:attr:`PlanResult.refinement`)
becomes a job of its own for an idle worker (:meth:`PrimitiveAction.refine`,
phase ``"refine"``); when the shortening returns, the node's trajectory is
replaced (:class:`EdgeRefined`).

Scheduling: a refinement is sent only to a worker that is idle while an
iteration is in flight (so it never holds up the next iteration: that one
goes to the worker the last one freed), and to every idle worker once the
search has stopped. The run ends when the search has stopped *and* every
refinement is back, so **the tree and every trajectory are the sequential
planner's**, node for node, whatever the backend or timing (a shortening
runs on its own seed). Only a time limit can leave edges unshortened
(``unrefined``); a lost refinement (crashed or hung worker) leaves its edge
unshortened too, with the reason, and the search goes on.

With one worker nothing is refined until the search stops, which is the
sequential planner's work in another order. Times are wall-clock seconds.

With ``speculate_after_s`` (default 0.15 s), an iteration that has run that
long while a worker is idle is speculated to fail and the search goes on
past it on that worker (:mod:`hcsp.parallel.speculation`): the tree is still
the sequential planner's, and a search whose long expansions fail (most do)
no longer waits for them.
"""

from __future__ import annotations

import time
from collections import deque
from dataclasses import dataclass, field, replace

from hcsp.core.events import SearchExhausted
from hcsp.core.search import Expansion, Planner
from hcsp.core.trajectory import Trajectory
from hcsp.parallel.backend import Backend
from hcsp.parallel.driver import ParallelRunResult, commit_timed
from hcsp.parallel.jobs import (
    ExpansionJob,
    ExpansionOutcome,
    SceneSpec,
    decode_trajectory,
)
from hcsp.parallel.speculation import (
    DEFAULT_SPECULATE_AFTER_S,
    Flight,
    Speculation,
    check_speculate_after,
)


@dataclass(frozen=True)
class EdgeRefined:
    """Node ``node_id``'s edge got its final trajectory (``trajectory``; None: the
    one it had stands), ``elapsed_s`` after the node was added; ``reason`` says why
    a refinement was lost or failed ("" otherwise)."""

    iteration: int
    node_id: int
    trajectory: Trajectory | None
    elapsed_s: float
    reason: str = ""


@dataclass(frozen=True)
class RefiningRunResult(ParallelRunResult):
    """:class:`ParallelRunResult` plus the refinements.

    Attributes:
        search_wall_s: wall time until the search stopped (s), before the last
            refinements came back.
        refined: edges whose trajectory was replaced by the refined one.
        kept: refinements that kept the edge's trajectory (the shortened path
            failed the re-check: the unshortened one is the sequential result).
        unrefined: refinements not done when a time limit stopped the run.
        refine_lost: refinements lost with their worker or failed
            (their edges keep the unshortened trajectory).
        speculated: iterations speculated to fail while they ran.
        speculation_held: of those, speculations their outcome confirmed.
        speculative_dropped: expansions grown past a speculation that was refuted
            (done, or running, and thrown away).
    """

    search_wall_s: float = 0.0
    refined: int = 0
    kept: int = 0
    unrefined: int = 0
    refine_lost: int = 0
    speculated: int = 0
    speculation_held: int = 0
    speculative_dropped: int = 0
    reasons: tuple[str, ...] = field(default=())


@dataclass(eq=False)
class _Pending:
    node_id: int
    iteration: int
    job: ExpansionJob
    added_at: float


class Refinements:
    """The deferred trajectory work of a driver's tree: queued, sent to idle
    workers, folded back into the tree (:class:`EdgeRefined`), counted.

    Args:
        planner: the planner whose tree the edges are in (events go to it).
        backend: where the refinements run.
        spec: the scene the workers built.
    """

    def __init__(self, planner: Planner, backend: Backend, spec: SceneSpec) -> None:
        self.planner, self.backend, self.spec = planner, backend, spec
        self._index = {id(a): i for i, a in enumerate(planner.root_action.walk())}
        self._waiting: deque[_Pending] = deque()
        self._running: dict[int, _Pending] = {}
        self.refined = self.kept = self.lost = 0
        self.reasons: list[str] = []

    def __len__(self) -> int:
        """Refinements waiting or running."""
        return len(self._waiting) + len(self._running)

    def add(self, exp: Expansion, node_id: int, refinement: object) -> None:
        """Queue the refinement of node ``node_id``'s edge (added by ``exp``)."""
        source = self.planner.tree[exp.selection.node_id].state
        job = replace(ExpansionJob.of(exp, source, node_id=node_id,
                                      action_index=self._index[id(exp.option.primitive)],
                                      scene_key=self.spec.key, phase="refine"),
                      refinement=refinement)
        self._waiting.append(_Pending(node_id, exp.iteration, job, time.perf_counter()))

    def top_up(self) -> None:
        """Send waiting refinements to the workers that are idle now."""
        while self._waiting and self.backend.idle_workers > 0:
            p = self._waiting.popleft()
            self._running[self.backend.submit(p.job)] = p

    def accept(self, ticket: int, out: ExpansionOutcome) -> bool:
        """Fold ``out`` if ``ticket`` is a refinement's (else False: not ours)."""
        p = self._running.pop(ticket, None)
        if p is None:
            return False
        reason = ""
        traj = None
        if out.lost or not out.ok:
            self.lost += 1
            reason = out.reason
            self.reasons.append(reason)
        else:
            traj = decode_trajectory(out.trajectory)
            if traj is None:
                self.kept += 1
            else:
                self.refined += 1
                self.planner.tree[p.node_id].trajectory = traj
        self.planner.emit(EdgeRefined(p.iteration, p.node_id, traj,
                                      time.perf_counter() - p.added_at, reason))
        return True

    def abandon(self) -> int:
        """Drop every refinement left (their edges keep what they have); how many."""
        n = len(self)
        self.backend.discard(list(self._running))
        self._running.clear()
        self._waiting.clear()
        return n

    def counts(self) -> tuple[int, int, int, int]:
        """``(refined, kept, lost, reasons so far)``, to report one run's share."""
        return self.refined, self.kept, self.lost, len(self.reasons)

    def since(self, counts: tuple[int, int, int, int], *, unrefined: int) -> dict[str, object]:
        """The :class:`RefiningRunResult` fields of the run that began at ``counts``."""
        refined0, kept0, lost0, reasons0 = counts
        return {"refined": self.refined - refined0, "kept": self.kept - kept0,
                "unrefined": unrefined, "refine_lost": self.lost - lost0,
                "reasons": tuple(self.reasons[reasons0:])}


class RefiningPlanner:
    """Grows ``planner``'s tree as the sequential planner does, shortening elsewhere.

    Args:
        planner: a fresh planner (e.g. ``scene.planner(seed=...)``).
        backend: a started backend (or one this driver starts on ``spec``).
        spec: the scene the workers built.
        speculate_after_s: after this long (s) in flight, with a worker idle, an
            iteration is speculated to fail (:mod:`hcsp.parallel.speculation`);
            None: never.
    """

    def __init__(self, planner: Planner, backend: Backend, spec: SceneSpec, *,
                 speculate_after_s: float | None = DEFAULT_SPECULATE_AFTER_S) -> None:
        self.planner, self.backend, self.spec = planner, backend, spec
        self.speculate_after_s = check_speculate_after(speculate_after_s)
        self._index = {id(a): i for i, a in enumerate(planner.root_action.walk())}
        self._iteration: Flight | None = None  # the (real) iteration in flight
        self._spec: Speculation | None = None
        self.refinements = Refinements(planner, backend, spec)
        self._last_fold = time.perf_counter()
        self.lost = 0
        self.folded = 0
        self.speculated = self.speculation_held = self.speculative_dropped = 0
        self.exhausted = False
        backend.ensure_started(spec)

    @property
    def tree(self):
        return self.planner.tree

    @property
    def in_flight(self) -> dict[int, int]:
        """Iteration -> source node of the expansions in flight (a speculative one too)."""
        flights = [self._iteration, None if self._spec is None else self._spec.flight]
        return {f[1].iteration: f[1].selection.node_id for f in flights if f is not None}

    # -- jobs -------------------------------------------------------------------------------
    def _dispatch(self, exp: Expansion) -> Flight:
        tree = self.planner.tree
        job = ExpansionJob.of(exp, tree[exp.selection.node_id].state, node_id=len(tree),
                              action_index=self._index[id(exp.option.primitive)],
                              scene_key=self.spec.key, defer_refinement=True)
        return self.backend.submit(job), exp, time.perf_counter()

    def _commit(self, exp: Expansion, out: ExpansionOutcome,
                refinements: list[tuple[Expansion, int, object]]) -> None:
        """Fold ``out`` into the planner's tree; note its deferred shortening."""
        sample, result = out.results()
        node, self._last_fold = commit_timed(self.planner, exp, sample, result,
                                             out.plan_time_s, self._last_fold)
        if out.refinement is not None and not out.lost and node.trajectory is not None:
            refinements.append((exp, node.id, out.refinement))

    def _fold(self, out: ExpansionOutcome) -> None:
        """The real iteration's outcome: settle a speculation on it, or commit it."""
        assert self._iteration is not None
        _, exp, _ = self._iteration
        self._iteration = None
        self.lost += out.lost
        spec, self._spec = self._spec, None
        sample, result = out.results()
        if spec is not None and not result.ok:  # it failed, as speculated
            spec.confirm(self.planner, sample, result, out.plan_time_s)
            self.speculation_held += 1
            self.lost += spec.lost
            self.folded += 1 + spec.folded
            for args in spec.refinements:
                self.refinements.add(*args)
            self._iteration = spec.flight
            return
        if spec is not None:
            self._take_back(spec)
        waiting: list[tuple[Expansion, int, object]] = []
        self._commit(exp, out, waiting)
        self.folded += 1
        for args in waiting:
            self.refinements.add(*args)

    def _take_back(self, spec: Speculation) -> None:
        """Refute ``spec``: rewind the planner (keeping the shortenings folded
        meanwhile) and discard its expansion still in flight."""
        spec.refute(self.planner, keep=lambda e: isinstance(e, EdgeRefined))
        self.speculative_dropped += spec.folded + (spec.flight is not None)
        if spec.flight is not None:
            self.backend.discard([spec.flight[0]])

    def _fold_speculative(self, out: ExpansionOutcome) -> None:
        spec = self._spec
        assert spec is not None and spec.flight is not None
        _, exp, _ = spec.flight
        spec.flight = None
        spec.lost += out.lost
        spec.folded += 1
        self._commit(exp, out, spec.refinements)

    def _collect(self, timeout: float | None) -> None:
        for ticket, out in self.backend.wait(timeout):
            if self._iteration is not None and ticket == self._iteration[0]:
                self._fold(out)
            elif (self._spec is not None and self._spec.flight is not None
                  and ticket == self._spec.flight[0]):
                self._fold_speculative(out)
            else:
                self.refinements.accept(ticket, out)

    # -- speculation ------------------------------------------------------------------------
    def _speculate_at(self) -> float | None:
        """When (perf_counter, s) the iteration in flight may be speculated on; None:
        not (no speculation, one already running, or nothing in flight)."""
        if self.speculate_after_s is None or self._spec is not None or self._iteration is None:
            return None
        return self._iteration[2] + self.speculate_after_s

    def _grow_speculation(self, *, until_solved: bool, stop_at: int | None) -> None:
        """Send the speculative search's next expansion, unless it has stopped."""
        spec = self._spec
        assert spec is not None
        if spec.flight is not None or spec.stopped:
            return
        planner = self.planner
        if (until_solved and planner.tree.solved) or (
                stop_at is not None and planner.iteration >= stop_at):
            spec.stopped = True
            return
        exp = planner.propose(announce=False)
        if exp is None:
            spec.stopped = True  # decided again (and announced) once confirmed
            return
        spec.flight = self._dispatch(exp)

    def restart_clock(self) -> None:
        self._last_fold = time.perf_counter()

    def abandon(self) -> int:
        """Drop the iteration in flight (1 if there was one) and every refinement
        left (counted unrefined); their edges keep the unshortened trajectory. A
        speculation still open is taken back."""
        self.refinements.abandon()
        if self._spec is not None:
            spec, self._spec = self._spec, None
            self._take_back(spec)
        if self._iteration is None:
            return 0
        self.backend.discard([self._iteration[0]])
        self._iteration = None
        return 1

    # -- the loop ---------------------------------------------------------------------------
    def run(self, *, budget: int | None = None, time_limit: float | None = None,
            until_solved: bool = True) -> RefiningRunResult:
        """Grow the tree until solved (if ``until_solved``), ``budget`` more iterations,
        ``time_limit`` seconds of wall time, or exhaustion; then wait for the
        refinements (not past ``time_limit``)."""
        if budget is None and time_limit is None and not until_solved:
            raise ValueError("run() needs a budget, a time limit or until_solved=True")
        planner = self.planner
        planner.start()
        lost0, folded0 = self.lost, self.folded
        spec0 = (self.speculated, self.speculation_held, self.speculative_dropped)
        counts0 = self.refinements.counts()
        stop_at = None if budget is None else planner.iteration + budget
        t0 = self._last_fold = time.perf_counter()
        search_wall = None
        stopped_by = "budget"
        while True:
            now = time.perf_counter()
            if time_limit is not None and now - t0 >= time_limit:
                stopped_by = "time_limit"
                break
            if search_wall is None and self._iteration is None:
                if until_solved and planner.tree.solved:
                    stopped_by, search_wall = "solved", now - t0
                elif stop_at is not None and planner.iteration >= stop_at:
                    search_wall = now - t0
                else:
                    exp = planner.propose(announce=False)
                    if exp is None:
                        self.exhausted = True
                        planner.emit(SearchExhausted(planner.iteration))
                        stopped_by, search_wall = "exhausted", now - t0
                    else:
                        self._iteration = self._dispatch(exp)
            spec_at = self._speculate_at() if search_wall is None else None
            if spec_at is not None and now >= spec_at and self.backend.idle_workers > 0:
                assert self._iteration is not None
                self._spec, self._last_fold = Speculation.begin(planner, self._iteration[1],
                                                                self._last_fold)
                self.speculated += 1
            if self._spec is not None:
                self._grow_speculation(until_solved=until_solved, stop_at=stop_at)
            # a refinement never holds up the next iteration: it only takes a worker
            # the search leaves idle (the iteration in flight has its own)
            if search_wall is not None or self._iteration is not None:
                self.refinements.top_up()
            if search_wall is not None and not self.refinements:
                break
            left = None if time_limit is None else max(
                time_limit - (time.perf_counter() - t0), 0.0)
            spec_at = self._speculate_at() if search_wall is None else None
            if spec_at is not None and self.backend.idle_workers > 0:
                wake = max(spec_at - time.perf_counter(), 0.0)
                left = wake if left is None else min(left, wake)
            self._collect(left)
        unrefined = len(self.refinements)
        abandoned = self.abandon()
        wall = time.perf_counter() - t0
        return RefiningRunResult(
            solved=planner.tree.solved, iterations=planner.iteration,
            planning_time_s=planner.planning_time_s, stopped_by=stopped_by,
            solution=tuple(planner.tree.solution()), expansions=self.folded - folded0,
            abandoned=abandoned, lost=self.lost - lost0, wall_s=wall,
            search_wall_s=wall if search_wall is None else search_wall,
            speculated=self.speculated - spec0[0],
            speculation_held=self.speculation_held - spec0[1],
            speculative_dropped=self.speculative_dropped - spec0[2],
            **self.refinements.since(counts0, unrefined=unrefined))  # type: ignore[arg-type]
