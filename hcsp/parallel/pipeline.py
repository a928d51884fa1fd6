"""Pipelined search: overlap the dive, keep the sequential tree (thesis §7.1.1).

In manipulation tasks MCTS dives: after an edge succeeds it almost always
expands the new child next (``hcsp bench parallel-chain``: 95–100 % on table
clearing), so expansions of different nodes in flight
(:class:`~hcsp.parallel.ParallelPlanner`) mostly go where the sequential
planner would not. The child's state is, however, known before its edge is
planned: it is the *sample*. :class:`PipelinedPlanner` splits each expansion
into a sample job and a plan job (:attr:`ExpansionJob.phase`) and, as soon as
the sample of the newest expansion is back, sends the plan job *and* a
speculative expansion of the would-be child — the option drawn from the
child's options with the next iteration's generator, exactly as the
sequential planner will draw it if it chooses the child. Up to ``depth``
iterations are in flight along the chain.

Outcomes are folded in iteration order. After each fold the real next
iteration is proposed (:meth:`Planner.propose`, the policy's own choice on
the real tree): if it is the speculated one — the same source node, which
succeeded and whose state is the sample, and the same option — the
speculation's jobs become that iteration's; otherwise they are discarded
(their workers finish and are ignored) and the real choice is sent. Every
folded expansion is therefore exactly what the sequential planner computes,
so **the tree is the in-process tree, node for node, whatever the timing or
backend** (lost expansions aside), and the policy is never asked anything
the sequential planner would not ask. The speed-up is bounded by the dive's
share of the search (``hcsp bench parallel-chain`` simulates it).

Times are wall-clock seconds.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field, replace

from hcsp.core.action import ActionError, ExpansionContext, PlanResult, Sample, resolve_after
from hcsp.core.events import SearchExhausted
from hcsp.core.search import Expansion, Planner, choose_option, expansion_rng, plan_sample
from hcsp.core.state import State
from hcsp.core.tree import EdgeStatus
from hcsp.parallel.backend import Backend
from hcsp.parallel.driver import commit_timed
from hcsp.parallel.jobs import (
    ExpansionJob,
    ExpansionOutcome,
    SceneSpec,
    decode_state,
    encode_state,
)
from hcsp.parallel.refine import Refinements, RefiningRunResult


@dataclass(eq=False)
class _Stage:
    """One iteration in flight: verified (the policy chose it) or speculative."""

    expansion: Expansion
    source_id: int
    source: State
    node_id: int
    verified: bool
    tickets: list[int] = field(default_factory=list)
    sample: Sample | None = None
    rng_after_sample: dict | None = None
    result: PlanResult | None = None
    work_s: float = 0.0


@dataclass(frozen=True)
class PipelinedRunResult(RefiningRunResult):
    """:class:`~hcsp.parallel.refine.RefiningRunResult` (its refinements: with
    ``defer_shortening``) plus the run's speculations: sent, chosen by the policy
    (hits) and discarded."""

    speculated: int = 0
    hits: int = 0
    discarded: int = 0


class PipelinedPlanner:
    """Grows ``planner``'s tree exactly as the sequential planner would, the dive overlapped.

    Args:
        planner: a fresh planner (e.g. ``scene.planner(seed=...)``).
        backend: a started backend (or one this driver starts on ``spec``).
        spec: the scene the workers built.

    Keyword Args:
        depth: most iterations in flight along the chain (default: twice the
            backend's workers, so that a worker freed early — a sample that
            found no target — can take the next stage while the oldest is
            still being planned).
        defer_shortening: plan edges with their shortening deferred and run
            the shortenings on workers the chain leaves idle
            (:mod:`hcsp.parallel.refine`); the run ends when they are back, so
            the trajectories too are the sequential planner's.
    """

    def __init__(self, planner: Planner, backend: Backend, spec: SceneSpec, *,
                 depth: int | None = None, defer_shortening: bool = False) -> None:
        depth = 2 * backend.workers if depth is None else int(depth)
        if depth < 1:
            raise ValueError(f"depth must be >= 1, got {depth}")
        self.planner, self.backend, self.spec, self.depth = planner, backend, spec, depth
        self._index = {id(a): i for i, a in enumerate(planner.root_action.walk())}
        self._chain: list[_Stage] = []
        self._by_ticket: dict[int, tuple[_Stage, str]] = {}
        self._last_fold = time.perf_counter()
        self.lost = 0
        self.speculated = self.hits = self.discarded = 0
        self.exhausted = False
        self.refinements = Refinements(planner, backend, spec) if defer_shortening else None
        backend.ensure_started(spec)

    @property
    def tree(self):
        return self.planner.tree

    @property
    def in_flight(self) -> dict[int, int]:
        """Iteration -> source node of every iteration in flight (speculative ones too)."""
        return {s.expansion.iteration: s.source_id for s in self._chain}

    # -- jobs -------------------------------------------------------------------------------
    def _send(self, stage: _Stage, phase: str) -> None:
        exp = stage.expansion
        job = ExpansionJob.of(exp, stage.source, node_id=stage.node_id,
                              action_index=self._index[id(exp.option.primitive)],
                              scene_key=self.spec.key, phase=phase,
                              defer_refinement=self.refinements is not None)
        if phase == "plan":
            assert stage.sample is not None and stage.sample.target is not None
            assert stage.rng_after_sample is not None
            job = replace(job, rng_state=stage.rng_after_sample,
                          target=encode_state(stage.sample.target),
                          sample_reason=stage.sample.reason)
        ticket = self.backend.submit(job)
        stage.tickets.append(ticket)
        self._by_ticket[ticket] = (stage, phase)

    def _start(self, exp: Expansion) -> None:
        """Send a verified iteration (the policy's choice) at the end of the chain."""
        tree = self.planner.tree
        source = exp.selection.node_id
        stage = _Stage(exp, source, tree[source].state, len(tree) + len(self._chain), True)
        self._chain.append(stage)
        self._send(stage, "sample")

    def _speculate(self, after: _Stage, stop_at: int | None) -> None:
        """Send the expansion of ``after``'s would-be child (its state: the sample)."""
        it = after.expansion.iteration + 1
        if (len(self._chain) >= self.depth or after.sample is None
                or after.sample.target is None or (stop_at is not None and it > stop_at)):
            return
        child = after.sample.target
        ctx = ExpansionContext(node_id=after.node_id, iteration=after.expansion.iteration)
        try:
            res = resolve_after(after.expansion.option.agenda, child, ctx)
        except ActionError:
            return
        if not res.options or res.reaches_goal:
            return
        rng = expansion_rng(self.planner.seed, it)
        option = choose_option(res.options, rng)
        stage = _Stage(Expansion(it, None, option, rng),  # type: ignore[arg-type]
                       after.node_id, child, after.node_id + 1, False)
        self._chain.append(stage)
        self.speculated += 1
        self._send(stage, "sample")

    def _arrived(self, ticket: int, out: ExpansionOutcome, stop_at: int | None) -> None:
        entry = self._by_ticket.pop(ticket, None)
        if entry is None:
            if self.refinements is not None:
                self.refinements.accept(ticket, out)
            return
        stage, phase = entry
        if stage not in self._chain:
            return
        stage.work_s += out.plan_time_s
        if out.lost:
            self.lost += 1
            stage.sample, stage.result = out.results()
            return
        if phase == "plan":
            stage.result = out.results()[1]
            return
        target = None if out.target is None else decode_state(out.target)
        stage.sample = Sample(target, out.sample_reason)
        if target is None:  # nothing to plan: the failure the sequential planner records
            stage.result = plan_sample(stage.expansion.option, stage.source, stage.sample,
                                       stage.expansion.rng,
                                       ExpansionContext(stage.node_id, stage.expansion.iteration))
            return
        stage.rng_after_sample = out.rng_state
        self._send(stage, "plan")
        if stage is self._chain[-1]:
            self._speculate(stage, stop_at)

    def _discard_from(self, i: int) -> None:
        gone = self._chain[i:]
        del self._chain[i:]
        self.backend.discard([t for s in gone for t in s.tickets])
        self.discarded += sum(not s.verified for s in gone)

    # -- folding ----------------------------------------------------------------------------
    def _fold_head(self, *, until_solved: bool) -> None:
        """Fold the oldest iteration, then check the next one in flight against the
        policy's real choice (not once solved, if the run stops there)."""
        head = self._chain.pop(0)
        assert head.sample is not None and head.result is not None and head.verified
        planner = self.planner
        node, self._last_fold = commit_timed(planner, head.expansion, head.sample, head.result,
                                             head.work_s, self._last_fold)
        if (self.refinements is not None and head.result.refinement is not None
                and node.trajectory is not None):
            self.refinements.add(head.expansion, node.id, head.result.refinement)
        if (until_solved and planner.tree.solved) or not self._chain:
            return
        nxt = self._chain[0]
        real = planner.propose(announce=False)  # the sequential planner's next choice
        if real is None:
            self._discard_from(0)
            return
        hit = (real.selection.node_id == nxt.source_id == node.id
               and node.status == EdgeStatus.SUCCEEDED and node.state == nxt.source
               and real.option.path == nxt.expansion.option.path)
        if hit:
            nxt.expansion, nxt.verified = real, True
            self.hits += 1
        else:
            self._discard_from(0)
            self._start(real)

    def restart_clock(self) -> None:
        self._last_fold = time.perf_counter()

    def abandon(self) -> int:
        """Drop every iteration in flight; how many verified ones were dropped."""
        n = sum(s.verified for s in self._chain)
        self._discard_from(0)
        return n

    # -- the loop ---------------------------------------------------------------------------
    def run(self, *, budget: int | None = None, time_limit: float | None = None,
            until_solved: bool = True) -> PipelinedRunResult:
        """Grow the tree until solved (if ``until_solved``), ``budget`` more iterations,
        ``time_limit`` seconds of wall time, or exhaustion; as
        :meth:`ParallelPlanner.run`."""
        if budget is None and time_limit is None and not until_solved:
            raise ValueError("run() needs a budget, a time limit or until_solved=True")
        planner = self.planner
        planner.start()
        counts0 = None if self.refinements is None else self.refinements.counts()
        start_it, lost0 = planner.iteration, self.lost
        spec0, hits0, disc0 = self.speculated, self.hits, self.discarded
        stop_at = None if budget is None else start_it + budget
        folded = 0
        t0 = self._last_fold = time.perf_counter()
        stopped_by = "budget"
        while True:
            if until_solved and planner.tree.solved:
                stopped_by = "solved"
                break
            if time_limit is not None and time.perf_counter() - t0 >= time_limit:
                stopped_by = "time_limit"
                break
            if not self._chain:
                if stop_at is not None and planner.iteration >= stop_at:
                    break
                exp = planner.propose(announce=False)
                if exp is None:
                    self.exhausted = True
                    planner.emit(SearchExhausted(planner.iteration))
                    stopped_by = "exhausted"
                    break
                self._start(exp)
            left = None if time_limit is None else max(
                time_limit - (time.perf_counter() - t0), 0.0)
            arrived = self.backend.wait(left)
            for ticket, out in arrived:
                self._arrived(ticket, out, stop_at)
            if not arrived and self.backend.outstanding == 0 and self._chain[0].result is None:
                raise RuntimeError("pipeline: an iteration waits on no job")  # a bug
            while self._chain and self._chain[0].result is not None:
                self._fold_head(until_solved=until_solved)
                folded += 1
                if until_solved and planner.tree.solved:
                    break
                if self._chain and self._chain[-1].sample is not None:
                    self._speculate(self._chain[-1], stop_at)
            if self.refinements is not None:  # workers the chain leaves idle
                self.refinements.top_up()
        abandoned = self.abandon()
        search_wall = time.perf_counter() - t0
        unrefined = self._finish_refinements(time_limit, t0)
        refined = ({} if self.refinements is None or counts0 is None
                   else self.refinements.since(counts0, unrefined=unrefined))
        return PipelinedRunResult(
            solved=planner.tree.solved, iterations=planner.iteration,
            planning_time_s=planner.planning_time_s, stopped_by=stopped_by,
            solution=tuple(planner.tree.solution()), expansions=folded, abandoned=abandoned,
            lost=self.lost - lost0, wall_s=time.perf_counter() - t0,
            search_wall_s=search_wall, **refined,  # type: ignore[arg-type]
            speculated=self.speculated - spec0, hits=self.hits - hits0,
            discarded=self.discarded - disc0)

    def _finish_refinements(self, time_limit: float | None, t0: float) -> int:
        """Wait (within the time limit) for the refinements left; how many were not done."""
        r = self.refinements
        if r is None:
            return 0
        while len(r) and (time_limit is None or time.perf_counter() - t0 < time_limit):
            r.top_up()
            left = None if time_limit is None else max(time_limit - (time.perf_counter() - t0),
                                                        0.0)
            for ticket, out in self.backend.wait(left):
                r.accept(ticket, out)  # outcomes of discarded speculations never come back
        return r.abandon()
