"""Independent trees on shared workers: root parallelization (``hcsp plan --trees T``).

:class:`IndependentTrees` runs ``T`` complete searches of one scene at once,
each an ordinary :class:`~hcsp.parallel.driver.ParallelPlanner` — its own
tree, policy and seed (:func:`tree_seed`), its own expansions in flight —
and all of them on one :class:`~hcsp.parallel.backend.Backend`'s workers.
The trees never exchange anything; the first to reach the goal set is the
run's result and the others are abandoned. This is *root parallelization*
of MCTS (Chaslot, Winands and van den Herik, "Parallel Monte-Carlo Tree
Search", 2008), and for a first-solution planner it is an algorithm
portfolio (Gomes and Selman, 2001).

Why it helps where one shared tree does not: the time a search takes to its
first solution is heavy-tailed for manipulation (table clearing, 1 worker,
60 seeds: 3–60+ s, median 18 s), and a run's length is mostly decided by
early choices — which grasp, which placement — that a single tree commits
to. Two trees with different seeds are two draws of that time; the run
takes the smaller. With a shared tree the two expansions in flight must
follow one policy's dive, so a second worker mostly shortens each
iteration rather than the number of iterations (``hcsp bench
parallel-chain`` bounds that gain). Independent trees need no pending
counts, and each tree's choices are made with all of its own outcomes in:
latency between the driver and the workers (Ray's) costs throughput only.

``deterministic=True`` makes the reported tree independent of timing: each
tree folds in dispatch order (so tree ``i`` is, node for node, the tree of a
:class:`ParallelPlanner` with its seed and in-flight count — with 1 in
flight, the in-process planner's), and the winner is the tree that solved
at the lowest iteration, ties going to the lower index; trees that could
still beat the best so far go on until they cannot. The losing trees'
extents then depend on timing; only the winner is reported.

The iteration budget is per tree: each tree is a complete search, so T
trees with budget B take no longer in wall time than one tree with budget B.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from typing import Any

import numpy as np

from hcsp.core.events import SearchExhausted
from hcsp.core.search import Planner
from hcsp.parallel.backend import Backend
from hcsp.parallel.driver import ParallelPlanner, ParallelRunResult, set_pending
from hcsp.parallel.jobs import SceneSpec


def tree_seed(seed: int, index: int) -> int:
    """The planner seed of tree ``index`` of a run seeded ``seed``: tree 0 keeps
    ``seed`` itself (so one tree is the ordinary run), the others are derived."""
    if index == 0:
        return int(seed)
    return int(np.random.SeedSequence([int(seed), int(index), 7]).generate_state(
        1, dtype=np.uint32)[0])


def split_in_flight(total: int, trees: int) -> list[int]:
    """``total`` expansions in flight shared out over ``trees`` trees, as evenly as
    possible, earlier trees first (ValueError when a tree would get none)."""
    if trees < 1:
        raise ValueError(f"trees must be >= 1, got {trees}")
    if total < trees:
        raise ValueError(f"{trees} trees need at least {trees} expansions in flight, "
                         f"got {total}")
    return [total // trees + (1 if i < total % trees else 0) for i in range(trees)]


@dataclass(frozen=True)
class IndependentTreesResult(ParallelRunResult):
    """:class:`ParallelRunResult` of the reported tree, plus every tree's figures.

    ``solved``, ``iterations``, ``solution`` and ``planning_time_s`` are the
    reported tree's (the winner, or tree 0 when none solved); ``expansions``,
    ``abandoned`` and ``lost`` count over all trees.

    Attributes:
        winner: index of the reported tree (-1: none solved).
        tree_seeds: each tree's planner seed.
        tree_iterations: each tree's iterations when the run stopped.
        tree_solved: whether each tree had solved when the run stopped.
    """

    winner: int = -1
    tree_seeds: tuple[int, ...] = ()
    tree_iterations: tuple[int, ...] = ()
    tree_solved: tuple[bool, ...] = ()


class IndependentTrees:
    """``len(planners)`` independent searches sharing ``backend``'s workers.

    Args:
        planners: fresh planners, one per tree (same scene, different seeds;
            :func:`independent_trees` makes them).
        backend: a started backend, or one this driver starts on ``spec``.
        spec: the scene the workers build.

    Keyword Args:
        in_flight: expansions in flight over all trees (default: the backend's
            workers), shared out by :func:`split_in_flight`.
        deterministic: see the module docstring.
    """

    def __init__(self, planners: list[Planner], backend: Backend, spec: SceneSpec, *,
                 in_flight: int | None = None, deterministic: bool = False) -> None:
        if not planners:
            raise ValueError("IndependentTrees needs at least one planner")
        total = backend.workers if in_flight is None else int(in_flight)
        shares = split_in_flight(total, len(planners))
        self.backend = backend
        self.deterministic = bool(deterministic)
        self.drivers = [ParallelPlanner(p, backend, spec, in_flight=k,
                                        deterministic=deterministic)
                        for p, k in zip(planners, shares, strict=True)]
        self.k = total
        self.winner = -1
        self._solved_at: dict[int, int] = {}  # tree -> iteration whose fold solved it

    @property
    def planner(self) -> Planner:
        """The reported tree's planner (the winner's; tree 0's while none solved)."""
        return self.drivers[max(self.winner, 0)].planner

    @property
    def tree(self):
        return self.planner.tree

    # -- who may still go on ----------------------------------------------------------
    def _best(self) -> tuple[int, int] | None:
        if not self._solved_at:
            return None
        return min((it, i) for i, it in self._solved_at.items())

    def _contends(self, i: int, iteration: int) -> bool:
        """May tree ``i`` fold (or dispatch) ``iteration``: could a solve there win?"""
        if i in self._solved_at:
            return False
        best = self._best()
        if best is None:
            return True
        return self.deterministic and (iteration, i) < best

    def _next_fold(self, d: ParallelPlanner) -> int:
        return min(d.in_flight, default=d.planner.iteration + 1)

    def _open(self, i: int, stop_at: int | None) -> bool:
        """Tree ``i`` has work that may matter: in flight, or more to dispatch."""
        d = self.drivers[i]
        if not self._contends(i, self._next_fold(d)):
            return False
        return bool(d.in_flight) or (not d.exhausted and (
            stop_at is None or d.planner.iteration < stop_at))

    def _fill(self, i: int, stop_at: int | None) -> None:
        d = self.drivers[i]
        if d.exhausted or not self._contends(i, d.planner.iteration + 1):
            return
        until = stop_at
        best = self._best()
        if best is not None:  # deterministic: no iteration past the best solve
            last = best[0] if i < best[1] else best[0] - 1
            until = last if until is None else min(until, last)
        d.fill(until_iteration=until)
        if not d.in_flight and (until is None or d.planner.iteration < until):
            d.exhausted = True
            d.planner.emit(SearchExhausted(d.planner.iteration))

    def _fold_ready(self, i: int, stop_at: int | None) -> int:
        d, folded = self.drivers[i], 0
        for it in d.ready():
            if not self._contends(i, it):
                break
            d.fold(it)
            folded += 1
            if d.planner.tree.solved:
                self._solved_at[i] = it
                break
            self._fill(i, stop_at)
        return folded

    # -- the loop -----------------------------------------------------------------------
    def run(self, *, budget: int | None = None, time_limit: float | None = None
            ) -> IndependentTreesResult:
        """Grow every tree until one is solved (deterministic: until the winner is
        sure), each has had ``budget`` more iterations, ``time_limit`` seconds of
        wall time pass, or every tree is exhausted. Expansions still in flight
        are abandoned."""
        n = len(self.drivers)
        for i, d in enumerate(self.drivers):
            d.planner.start()
            if d.planner.tree.solved:
                self._solved_at.setdefault(i, 0)
        stops = [None if budget is None else d.planner.iteration + budget for d in self.drivers]
        folded = rounds = 0
        lost0 = sum(d.lost for d in self.drivers)
        t0 = time.perf_counter()
        for d in self.drivers:
            d.restart_clock()
        stopped_by = "budget"
        while True:
            if self._solved_at and (not self.deterministic or not any(
                    self._open(i, stops[i]) for i in range(n))):
                stopped_by = "solved"
                break
            if time_limit is not None and time.perf_counter() - t0 >= time_limit:
                stopped_by = "time_limit"
                break
            for i in range(n):
                self._fill(i, stops[i])
            if not any(d.in_flight for d in self.drivers):
                if not self._solved_at and all(d.exhausted for d in self.drivers):
                    stopped_by = "exhausted"
                break
            left = None if time_limit is None else max(time_limit - (time.perf_counter() - t0),
                                                        0.0)
            for ticket, outcome in self.backend.wait(left):
                for d in self.drivers:
                    if d.accept(ticket, outcome):
                        break
            first = rounds % n  # trees take turns folding first, so none falls behind
            rounds += 1
            for i in [*range(first, n), *range(first)]:
                folded += self._fold_ready(i, stops[i])
                if self._solved_at and not self.deterministic:
                    break
        best = self._best()
        self.winner = -1 if best is None else best[1]
        abandoned = sum(d.abandon() for d in self.drivers)
        wall = time.perf_counter() - t0
        p = self.planner
        return IndependentTreesResult(
            solved=p.tree.solved, iterations=p.iteration, planning_time_s=p.planning_time_s,
            stopped_by=stopped_by, solution=tuple(p.tree.solution()), expansions=folded,
            abandoned=abandoned, lost=sum(d.lost for d in self.drivers) - lost0, wall_s=wall,
            winner=self.winner, tree_seeds=tuple(d.planner.seed for d in self.drivers),
            tree_iterations=tuple(d.planner.iteration for d in self.drivers),
            tree_solved=tuple(d.planner.tree.solved for d in self.drivers))


def independent_trees(scene: Any, backend: Backend, *, trees: int,
                      strategy: str | None = None, seed: int | None = None,
                      in_flight: int | None = None, deterministic: bool = False,
                      pending: str | None = None, observers: Any = ()) -> IndependentTrees:
    """``trees`` independent searches of a loaded scene (seeds :func:`tree_seed`).

    ``observers`` see every tree's events (each event names its own tree's
    nodes; attach per-tree observers through ``drivers[i].planner`` instead
    when that matters).

    ``pending`` is each tree's MCTS pending scheme (it matters only with more
    than one expansion in flight per tree; :func:`~hcsp.parallel.driver.set_pending`).

    Raises:
        ValueError: an unknown strategy, ``trees < 1``, fewer in flight than trees,
            or ``pending`` for a policy without it.
    """
    base = scene.defaults.seed if seed is None else int(seed)
    planners = [scene.planner(strategy=strategy, seed=tree_seed(base, i), observers=observers)
                for i in range(int(trees))]
    for planner in planners:
        set_pending(planner, pending)
    return IndependentTrees(planners, backend, SceneSpec.from_scene(scene),
                            in_flight=in_flight, deterministic=deterministic)
