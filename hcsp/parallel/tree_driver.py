"""The tree-parallel schedule: one tree, one policy, k expansions in flight (thesis §7.1.1).

:class:`TreeDriver` sends step 3 of each iteration (sample an intermediate
state, plan the edge) to a :class:`~hcsp.parallel.backend.Backend` as a
plain-data :class:`~hcsp.parallel.jobs.ExpansionJob`:

1. **dispatch**: while fewer than ``k`` iterations are unfolded, the planner
   proposes the next one (:meth:`Planner.propose`: the policy's choice, the
   option, the iteration's generator) and the job goes out;
2. **pending counts**: before each further choice, every expansion still in
   flight is reported to the policy once (:meth:`Policy.add_pending`), and
   withdrawn just before its outcome is observed. MCTS counts a pending
   expansion as one more child in its source's score — a *virtual visit*
   (σ shrinks, μ stays) — so k choices spread over the tree unless one state
   stays far ahead; normalized already counts each choice when it is made;
   random and backtracking ignore the count (backtracking grows its current
   state k times);
3. **fold**: outcomes are added to the tree (:meth:`Planner.commit`), the
   policy told and the usual events emitted (:class:`NodeSelected`,
   :class:`NodeAdded`, :class:`StepFinished` per iteration, in that order),
   and the freed slots refilled after every fold, so each choice sees the same
   tree and pending set however many outcomes arrived together.

``ordered=True`` (mode ``tree-ordered``) folds outcomes in dispatch order:
the oldest unfolded iteration is folded first, later ones wait. Each choice
then sees exactly the same tree and pending set whatever the timing, so the
same scene, seed and ``k`` give the same tree on any backend, node for node
(lost expansions aside: a crash is not reproducible). With ``k = 1`` nothing
is ever pending at a choice and the tree is the in-process planner's.
``ordered=False`` (mode ``tree``) folds in arrival order: no worker waits
for a slow sibling, at the price of reproducibility.

:attr:`Planner.planning_time_s` grows by the wall time between folds, so it
is the search's wall time.
"""

from __future__ import annotations

from dataclasses import dataclass

from hcsp.core.events import SearchExhausted
from hcsp.core.search import Expansion, Planner
from hcsp.core.tree import Node
from hcsp.parallel.backend import Backend
from hcsp.parallel.driver import (
    DriverBase,
    ExpansionAbandoned,
    ExpansionDispatched,
    Stop,
    commit_timed,
)
from hcsp.parallel.jobs import ExpansionOutcome, SceneSpec


@dataclass(eq=False)
class _Flight:
    expansion: Expansion
    source: int
    ticket: int = -1
    marked: bool = False
    outcome: ExpansionOutcome | None = None


class TreeDriver(DriverBase):
    """Grows ``planner``'s tree with ``k`` expansions in flight on ``backend``
    (``planner``, ``backend``, ``spec``: see :class:`DriverBase`).

    Keyword Args:
        in_flight: k, the most iterations dispatched and not yet folded
            (default: the backend's workers).
        ordered: fold in dispatch order (see the module docstring).
    """

    def __init__(self, planner: Planner, backend: Backend, spec: SceneSpec, *,
                 in_flight: int | None = None, ordered: bool = False) -> None:
        k = backend.workers if in_flight is None else int(in_flight)
        if k < 1:
            raise ValueError(f"in_flight must be >= 1, got {k}")
        self.k = k
        self.ordered = bool(ordered)
        self.mode = "tree-ordered" if self.ordered else "tree"
        self._flight: dict[int, _Flight] = {}  # by iteration, in dispatch order
        super().__init__(planner, backend, spec)

    @property
    def in_flight(self) -> dict[int, int]:
        return {it: f.source for it, f in self._flight.items()}

    @property
    def searching(self) -> bool:
        return bool(self._flight)

    @property
    def background(self) -> int:
        return 0

    def wake_at(self) -> float | None:
        return None

    # -- the protocol -----------------------------------------------------------------------
    def dispatch(self, stop: Stop) -> int:
        if stop.reached(self.planner) == "solved":
            return 0
        sent = self.fill(until_iteration=stop.until_iteration)
        if not self._flight and stop.reached(self.planner) is None and not self.exhausted:
            self.exhausted = True
            self.planner.emit(SearchExhausted(self.planner.iteration))
        return sent

    def collect(self, timeout: float | None) -> int:
        got = 0
        if not self._flight:
            return got
        for ticket, out in self.backend.wait(timeout):
            got += self.accept(ticket, out)
        return got

    def fold(self, stop: Stop, *, limit: int | None = None) -> int:
        folded = 0
        for it in self.ready():
            if limit is not None and folded >= limit:
                break
            self.fold_one(it)
            folded += 1
            if stop.reached(self.planner) == "solved":
                break
            self.fill(until_iteration=stop.until_iteration)
        return folded

    def finished(self, stop: Stop) -> bool:
        reached = stop.reached(self.planner)
        return reached == "solved" or (
            (reached is not None or self.exhausted) and not self._flight)

    def abandon(self) -> tuple[int, int]:
        policy, tree = self.planner.policy, self.planner.tree
        for it, f in self._flight.items():
            if f.marked:
                policy.remove_pending(tree, f.source)
            self.planner.emit(ExpansionAbandoned(it, f.source))
        n = len(self._flight)
        self.backend.discard([f.ticket for f in self._flight.values()])
        self._flight.clear()
        return n, 0

    # -- one dispatch, one fold -------------------------------------------------------------
    def dispatch_one(self) -> bool:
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
        job = self.job(exp, node_id=len(tree) + len(self._flight))
        self._flight[exp.iteration] = _Flight(exp, source, self.backend.submit(job))
        self.planner.emit(ExpansionDispatched(exp.iteration, source, exp.option.path))
        return True

    def fill(self, *, until_iteration: int | None = None) -> int:
        """Dispatch until k iterations are unfolded, the planner's iteration count
        reaches ``until_iteration`` or nothing is expandable; how many went out."""
        sent = 0
        while len(self._flight) < self.k and (
                until_iteration is None or self.planner.iteration < until_iteration):
            if not self.dispatch_one():
                break
            sent += 1
        return sent

    def accept(self, ticket: int, outcome: ExpansionOutcome) -> bool:
        """Keep ``outcome`` for :meth:`ready` if it answers this driver's job ``ticket``;
        False when the ticket is not one of this driver's expansions in flight."""
        f = self._flight.get(outcome.iteration)
        if f is None or f.ticket != ticket or f.outcome is not None:
            return False
        f.outcome = outcome
        return True

    def ready(self) -> list[int]:
        """Iterations that may be folded now, in the order to fold them."""
        if not self.ordered:
            return [it for it, f in self._flight.items() if f.outcome is not None]
        out = []
        for it, f in self._flight.items():
            if f.outcome is None:
                break
            out.append(it)
        return out

    def fold_one(self, it: int) -> Node:
        """Add iteration ``it``'s outcome (it must be in :meth:`ready`) to the tree."""
        f = self._flight.pop(it)
        assert f.outcome is not None
        if f.marked:
            self.planner.policy.remove_pending(self.planner.tree, f.source)
        self.counters["expansions"] += 1
        self.counters["lost"] += f.outcome.lost
        sample, result = f.outcome.results()
        node, self._last_fold = commit_timed(self.planner, f.expansion, sample, result,
                                             f.outcome.plan_time_s, self._last_fold)
        return node
