"""The parallel driver: one tree, one policy, k expansions in flight (thesis §7.1.1).

:class:`ParallelPlanner` drives an ordinary :class:`~hcsp.core.search.Planner`
— its tree, policy, seed and observers stay here — and sends step 3 of each
iteration (sample an intermediate state, plan the edge) to a
:class:`~hcsp.parallel.backend.Backend` as a plain-data
:class:`~hcsp.parallel.jobs.ExpansionJob`:

1. **dispatch**: while fewer than ``k`` iterations are unfolded, the planner
   proposes the next one (:meth:`Planner.propose`: the policy's choice, the
   option, the iteration's generator) and the job goes out;
2. **pending counts**: before each further choice, every expansion still in
   flight is reported to the policy once (:meth:`Policy.add_pending`), and
   withdrawn just before its outcome is observed. MCTS counts a pending
   expansion as one more child in its source's score — a *virtual visit*
   (σ shrinks, μ stays; default) or a *virtual loss* (a failed child) — so k
   choices spread over the tree unless one state stays far ahead;
   normalized already counts each choice when it is made; random and
   backtracking ignore the count (backtracking grows its current state k
   times);
3. **fold**: outcomes are added to the tree (:meth:`Planner.commit`), the
   policy told and the usual events emitted (:class:`NodeSelected`,
   :class:`NodeAdded`, :class:`StepFinished` per iteration, in that order).

``deterministic=True`` folds outcomes in dispatch order: the
oldest unfolded iteration is folded first, later ones wait. Each choice then
sees exactly the same tree and pending set whatever the timing, so the same
scene, seed and ``k`` give the same tree on any backend, node for node
(lost expansions aside: a crash is not reproducible). With ``k = 1`` nothing
is ever pending at a choice and the tree is the in-process planner's.
``deterministic=False`` (the default) folds in arrival order: no worker
waits for a slow sibling, at the price of reproducibility. With expansion
times as skewed as manipulation's (table clearing: median 7 ms, p90 0.12 s,
p99 0.7 s) the dispatch-order window leaves workers idle behind the oldest
expansion and gains little; arrival order keeps them busy.

Times are wall-clock seconds; :attr:`Planner.planning_time_s` grows by the
wall time between folds, so it is the search's wall time.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from typing import Any

from hcsp.core.action import PlanResult, Sample
from hcsp.core.events import NodeSelected, SearchExhausted, StepFinished
from hcsp.core.search import Expansion, Planner, RunResult
from hcsp.core.tree import Node
from hcsp.parallel.backend import Backend
from hcsp.parallel.jobs import ExpansionJob, ExpansionOutcome, SceneSpec


@dataclass(frozen=True)
class ExpansionDispatched:
    """Iteration ``iteration``'s expansion of ``node_id`` through ``action_path`` left
    for a worker (it is pending until the :class:`NodeAdded` of that iteration)."""

    iteration: int
    node_id: int
    action_path: tuple[str, ...]


@dataclass(frozen=True)
class ExpansionAbandoned:
    """The run stopped (solved, time limit) before this expansion was folded in."""

    iteration: int
    node_id: int


@dataclass(frozen=True)
class ParallelRunResult(RunResult):
    """:class:`RunResult` plus what parallel search adds.

    Attributes:
        expansions: expansions folded into the tree this run.
        abandoned: dispatched but not folded (the run stopped first).
        lost: folded as failed because their worker crashed or timed out.
        wall_s: wall time of the run (s), from the first dispatch to the stop.
    """

    expansions: int = 0
    abandoned: int = 0
    lost: int = 0
    wall_s: float = 0.0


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


@dataclass(eq=False)
class _Flight:
    expansion: Expansion
    source: int
    ticket: int = -1
    marked: bool = False
    outcome: ExpansionOutcome | None = None


class ParallelPlanner:
    """Grows ``planner``'s tree with ``k`` expansions in flight on ``backend``.

    Args:
        planner: a fresh planner (e.g. ``scene.planner(seed=...)``); its tree,
            policy and observers are used as they are.
        backend: a started backend (:meth:`Backend.start` with ``spec``), or
            one this driver starts.
        spec: the scene the backend's workers build (the planner's scene).

    Keyword Args:
        in_flight: k, the most iterations dispatched and not yet folded
            (default: the backend's workers).
        deterministic: fold in dispatch order (see the module docstring).
    """

    def __init__(self, planner: Planner, backend: Backend, spec: SceneSpec, *,
                 in_flight: int | None = None, deterministic: bool = False) -> None:
        k = backend.workers if in_flight is None else int(in_flight)
        if k < 1:
            raise ValueError(f"in_flight must be >= 1, got {k}")
        self.planner = planner
        self.backend = backend
        self.spec = spec
        self.k = k
        self.deterministic = bool(deterministic)
        self._index = {id(a): i for i, a in enumerate(planner.root_action.walk())}
        self._flight: dict[int, _Flight] = {}  # by iteration, in dispatch order
        self._last_fold = time.perf_counter()
        self.exhausted = False
        self.lost = 0
        backend.ensure_started(spec)

    @property
    def tree(self):
        return self.planner.tree

    @property
    def in_flight(self) -> dict[int, int]:
        """Iteration -> source node of every expansion dispatched and not yet folded."""
        return {it: f.source for it, f in self._flight.items()}

    def restart_clock(self) -> None:
        """The next fold's share of planning time counts from now (e.g. after a pause
        in a driver that folds one outcome at a time)."""
        self._last_fold = time.perf_counter()

    # -- one dispatch, one fold -----------------------------------------------------------
    def dispatch(self) -> bool:
        """Propose the next iteration and send its expansion; False if nothing is
        expandable now (expansions in flight may change that)."""
        policy, tree = self.planner.policy, self.planner.tree
        for f in self._flight.values():
            if not f.marked:
                policy.add_pending(tree, f.source)
                f.marked = True
        exp = self.planner.propose(announce=False)
        if exp is None:
            return False
        source = exp.selection.node_id
        job = ExpansionJob.of(exp, tree[source].state, node_id=len(tree) + len(self._flight),
                              action_index=self._index[id(exp.option.primitive)],
                              scene_key=self.spec.key)
        self._flight[exp.iteration] = _Flight(exp, source, self.backend.submit(job))
        self.planner.emit(ExpansionDispatched(exp.iteration, source, exp.option.path))
        return True

    def fold(self, it: int) -> Node:
        """Add iteration ``it``'s outcome (it must be in :meth:`ready`) to the tree."""
        f = self._flight.pop(it)
        assert f.outcome is not None
        if f.marked:
            self.planner.policy.remove_pending(self.planner.tree, f.source)
        if f.outcome.lost:
            self.lost += 1
        sample, result = f.outcome.results()
        node, self._last_fold = commit_timed(self.planner, f.expansion, sample, result,
                                             f.outcome.plan_time_s, self._last_fold)
        return node

    def ready(self) -> list[int]:
        """Iterations that may be folded now, in the order to fold them."""
        if not self.deterministic:
            return [it for it, f in self._flight.items() if f.outcome is not None]
        out = []
        for it, f in self._flight.items():
            if f.outcome is None:
                break
            out.append(it)
        return out

    def collect(self, timeout: float | None = None,
                arrivals: list[tuple[int, int]] | None = None) -> int:
        """Wait at most ``timeout`` seconds for outcomes of expansions in flight and
        keep them for :meth:`ready`; returns how many arrived.

        It touches neither the tree nor the policy, so a caller that guards those
        with a lock (the workbench) need not hold it here. ``arrivals``, if
        given, collects ``(iteration, position)`` as outcomes arrive.
        """
        got = 0
        if not self._flight:
            return got
        for ticket, out in self.backend.wait(timeout):
            if self.accept(ticket, out):
                got += 1
                if arrivals is not None:
                    arrivals.append((out.iteration, len(arrivals)))
        return got

    def accept(self, ticket: int, outcome: ExpansionOutcome) -> bool:
        """Keep ``outcome`` for :meth:`ready` if it answers this driver's job ``ticket``
        (a driver sharing the backend with others routes each outcome this way);
        False when the ticket is not one of this driver's expansions in flight."""
        f = self._flight.get(outcome.iteration)
        if f is None or f.ticket != ticket or f.outcome is not None:
            return False
        f.outcome = outcome
        return True

    def abandon(self) -> int:
        """Drop every expansion in flight (the backend ignores their outcomes)."""
        policy, tree = self.planner.policy, self.planner.tree
        for it, f in self._flight.items():
            if f.marked:
                policy.remove_pending(tree, f.source)
            self.planner.emit(ExpansionAbandoned(it, f.source))
        n = len(self._flight)
        self.backend.discard([f.ticket for f in self._flight.values()])
        self._flight.clear()
        return n

    def fill(self, *, until_iteration: int | None = None) -> int:
        """Dispatch until k iterations are unfolded, the planner's iteration count
        reaches ``until_iteration`` or nothing is expandable; returns how many
        went out."""
        sent = 0
        while len(self._flight) < self.k and (
                until_iteration is None or self.planner.iteration < until_iteration):
            if not self.dispatch():
                break
            sent += 1
        return sent

    # -- the loop ---------------------------------------------------------------------------
    def run(self, *, budget: int | None = None, time_limit: float | None = None,
            until_solved: bool = True, arrivals: list[tuple[int, int]] | None = None
            ) -> ParallelRunResult:
        """Grow the tree until solved (if ``until_solved``), ``budget`` more iterations
        dispatched and folded, ``time_limit`` seconds of wall time, or exhaustion.

        Expansions still in flight when it stops are abandoned. ``arrivals``, if
        given, collects ``(iteration, position)`` as outcomes arrive (a test aid
        that shows whether the backend returned them out of order).
        """
        if budget is None and time_limit is None and not until_solved:
            raise ValueError("run() needs a budget, a time limit or until_solved=True")
        planner = self.planner
        planner.start()
        start_it, folded, lost0 = planner.iteration, 0, self.lost
        stop_at = None if budget is None else start_it + budget
        t0 = self._last_fold = time.perf_counter()
        stopped_by = "budget"
        while True:
            if until_solved and planner.tree.solved:
                stopped_by = "solved"
                break
            over = time_limit is not None and time.perf_counter() - t0 >= time_limit
            if over:
                stopped_by = "time_limit"
                break
            self.fill(until_iteration=stop_at)
            if not self._flight:
                if stop_at is None or planner.iteration < stop_at:
                    self.exhausted = True
                    planner.emit(SearchExhausted(planner.iteration))
                    stopped_by = "exhausted"
                break
            left = None if time_limit is None else max(time_limit - (time.perf_counter() - t0),
                                                        0.0)
            self.collect(left, arrivals)
            for it in self.ready():
                self.fold(it)
                folded += 1
                if until_solved and planner.tree.solved:
                    break
                # refill after every fold, so each choice sees the same tree and
                # pending set however many outcomes arrived together
                self.fill(until_iteration=stop_at)
        abandoned = self.abandon()
        wall = time.perf_counter() - t0
        return ParallelRunResult(
            solved=planner.tree.solved, iterations=planner.iteration,
            planning_time_s=planner.planning_time_s, stopped_by=stopped_by,
            solution=tuple(planner.tree.solution()), expansions=folded, abandoned=abandoned,
            lost=self.lost - lost0, wall_s=wall)


def parallel_planner(scene: Any, backend: Backend, *, strategy: str | None = None,
                     seed: int | None = None, observers: Any = (), in_flight: int | None = None,
                     deterministic: bool = False, pending: str | None = None
                     ) -> ParallelPlanner:
    """A :class:`ParallelPlanner` for a loaded scene (``scene.planner`` + its spec).

    ``pending`` sets how MCTS counts expansions in flight (``"visit"`` or
    ``"loss"``, :class:`~hcsp.policies.mcts.MCTSPolicy`); None keeps the default.

    Raises:
        ValueError: an unknown strategy, or ``pending`` for a policy without it.
    """
    planner = scene.planner(strategy=strategy, seed=seed, observers=observers)
    set_pending(planner, pending)
    return ParallelPlanner(planner, backend, SceneSpec.from_scene(scene),
                           in_flight=in_flight, deterministic=deterministic)


def set_pending(planner: Planner, pending: str | None) -> None:
    """Make ``planner``'s MCTS count expansions in flight as ``pending`` (``"visit"`` or
    ``"loss"``); None leaves the policy's default.

    Raises:
        ValueError: ``pending`` for a policy without a pending scheme, or an unknown one.
    """
    if pending is None:
        return
    if not hasattr(planner.policy, "pending"):
        raise ValueError(f"strategy {planner.policy.name!r} has no pending scheme "
                         "(only mcts does)")
    if pending not in ("visit", "loss"):
        raise ValueError(f"pending must be 'visit' or 'loss', got {pending!r}")
    planner.policy.pending = pending
