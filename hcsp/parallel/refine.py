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
    """

    search_wall_s: float = 0.0
    refined: int = 0
    kept: int = 0
    unrefined: int = 0
    refine_lost: int = 0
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
    """

    def __init__(self, planner: Planner, backend: Backend, spec: SceneSpec) -> None:
        self.planner, self.backend, self.spec = planner, backend, spec
        self._index = {id(a): i for i, a in enumerate(planner.root_action.walk())}
        self._iteration: tuple[int, Expansion] | None = None  # ticket, expansion in flight
        self.refinements = Refinements(planner, backend, spec)
        self._last_fold = time.perf_counter()
        self.lost = 0
        self.exhausted = False
        backend.ensure_started(spec)

    @property
    def tree(self):
        return self.planner.tree

    @property
    def in_flight(self) -> dict[int, int]:
        """Iteration -> source node of the expansion in flight."""
        if self._iteration is None:
            return {}
        exp = self._iteration[1]
        return {exp.iteration: exp.selection.node_id}

    # -- jobs -------------------------------------------------------------------------------
    def _dispatch(self, exp: Expansion) -> None:
        tree = self.planner.tree
        job = ExpansionJob.of(exp, tree[exp.selection.node_id].state, node_id=len(tree),
                              action_index=self._index[id(exp.option.primitive)],
                              scene_key=self.spec.key, defer_refinement=True)
        self._iteration = (self.backend.submit(job), exp)

    def _fold(self, out: ExpansionOutcome) -> None:
        assert self._iteration is not None
        _, exp = self._iteration
        self._iteration = None
        if out.lost:
            self.lost += 1
        sample, result = out.results()
        node, self._last_fold = commit_timed(self.planner, exp, sample, result,
                                             out.plan_time_s, self._last_fold)
        if out.refinement is not None and not out.lost and node.trajectory is not None:
            self.refinements.add(exp, node.id, out.refinement)

    def _collect(self, timeout: float | None) -> None:
        for ticket, out in self.backend.wait(timeout):
            if self._iteration is not None and ticket == self._iteration[0]:
                self._fold(out)
            else:
                self.refinements.accept(ticket, out)

    def restart_clock(self) -> None:
        self._last_fold = time.perf_counter()

    def abandon(self) -> int:
        """Drop the iteration in flight (1 if there was one) and every refinement
        left (counted unrefined); their edges keep the unshortened trajectory."""
        self.refinements.abandon()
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
        start_it, lost0 = planner.iteration, self.lost
        counts0 = self.refinements.counts()
        stop_at = None if budget is None else start_it + budget
        folded = 0
        t0 = self._last_fold = time.perf_counter()
        search_wall = None
        stopped_by = "budget"
        while True:
            over = time_limit is not None and time.perf_counter() - t0 >= time_limit
            if over:
                stopped_by = "time_limit"
                break
            if search_wall is None and self._iteration is None:
                if until_solved and planner.tree.solved:
                    stopped_by, search_wall = "solved", time.perf_counter() - t0
                elif stop_at is not None and planner.iteration >= stop_at:
                    search_wall = time.perf_counter() - t0
                else:
                    exp = planner.propose(announce=False)
                    if exp is None:
                        self.exhausted = True
                        planner.emit(SearchExhausted(planner.iteration))
                        stopped_by, search_wall = "exhausted", time.perf_counter() - t0
                    else:
                        self._dispatch(exp)
            # a refinement never holds up the next iteration: it only takes a worker
            # the search leaves idle (the iteration in flight has its own)
            if search_wall is not None or self._iteration is not None:
                self.refinements.top_up()
            if search_wall is not None and not self.refinements:
                break
            left = None if time_limit is None else max(
                time_limit - (time.perf_counter() - t0), 0.0)
            had = self._iteration is not None
            self._collect(left)
            folded += had and self._iteration is None
        unrefined = len(self.refinements)
        abandoned = self.abandon()
        wall = time.perf_counter() - t0
        return RefiningRunResult(
            solved=planner.tree.solved, iterations=planner.iteration,
            planning_time_s=planner.planning_time_s, stopped_by=stopped_by,
            solution=tuple(planner.tree.solution()), expansions=folded, abandoned=abandoned,
            lost=self.lost - lost0, wall_s=wall,
            search_wall_s=wall if search_wall is None else search_wall,
            **self.refinements.since(counts0, unrefined=unrefined))  # type: ignore[arg-type]
