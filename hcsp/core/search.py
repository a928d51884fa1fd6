"""The step-able planner: one SEARCHCONFIGURATIONSPACE iteration per step (Alg. 1).

Each :meth:`Planner.step`:

1. asks the policy which node to grow (CHOOSESTARTGOALSETS);
2. picks one of the node's options — the primitive the hierarchy offers
   there (several under a Parallel; chosen at random, uniformly unless the
   Parallel weighs its branches);
3. the primitive generates an intermediate state (GENERATEINTERMEDIATESTATES)
   and plans the edge to it (RUNPRIMITIVEPLANNER);
4. adds the outcome to the tree (ADDTRAJECTORIESTOGRAPH) — a failed edge
   becomes a red child — and resolves the hierarchy's agenda in the new state
   (what comes next, goal reached, checkpoints);
5. tells the policy and emits events.

All randomness flows from ``seed``: the policy's generator is
``SeedSequence([seed, 0])`` and iteration ``i`` expands with a generator from
``SeedSequence([seed, 1, i])``, so one expansion is a function of plain data
(source state, action, seed, iteration) and can run elsewhere: steps 1–2 are
:meth:`Planner.propose`, steps 4–5 :meth:`Planner.commit`, and step 3
(:mod:`hcsp.core.expansion`) runs between them — here in :meth:`Planner.step`,
or in another process or on another machine (:mod:`hcsp.parallel`, thesis
§7.1.1). A driver that commits ahead of an outcome (a speculation) can take
the search back with :meth:`Planner.mark` and :meth:`Planner.rewind`.
"""

from __future__ import annotations

import copy
import time
from collections.abc import Iterable
from dataclasses import dataclass, field

import numpy as np

from hcsp.core.action import (
    Action,
    ActionError,
    CheckpointReached,
    ExpansionContext,
    MetaAction,
    Option,
    PlanResult,
    Sample,
    abandoned,
    given_up,
    report_failure,
    resolve_after,
    resolve_root,
)
from hcsp.core.events import (
    Event,
    NodeAdded,
    NodeSelected,
    NodesLocked,
    Observer,
    SearchExhausted,
    SearchStarted,
    SolutionFound,
    StepFinished,
)
from hcsp.core.expansion import (
    Expansion,
    choose_option,
    expand_option,
    expansion_rng,
    plan_sample,
    sample_option,
)
from hcsp.core.policy import Policy, Selection
from hcsp.core.state import State
from hcsp.core.tree import EdgeStatus, Node, TrajectoryTree, TreeMark

__all__ = [  # the expansion's parts are re-exported: callers import them from here
    "Expansion", "ExpansionContext", "Planner", "PlannerMark", "RunResult", "StepResult",
    "choose_option", "expand_option", "expansion_rng", "plan_sample", "sample_option",
]


@dataclass(frozen=True)
class StepResult:
    """What one iteration did."""

    iteration: int
    selection: Selection | None
    node_id: int | None
    status: EdgeStatus | None
    solved: bool
    exhausted: bool = False


@dataclass(frozen=True)
class RunResult:
    solved: bool
    iterations: int
    planning_time_s: float
    stopped_by: str  # "solved" | "budget" | "time_limit" | "exhausted"
    solution: tuple[int, ...] = field(default=())


@dataclass(frozen=True, eq=False)
class PlannerMark:
    """A planner's search state at one moment (:meth:`Planner.mark`), to rewind to once.

    Attributes:
        tree: the tree's mark.
        policy: a copy of the policy then (it becomes the planner's on rewind).
        learned: what each meta action had learned then (:meth:`MetaAction.learned`).
        iteration, planning_time_s, exhausted, solution_announced: the planner's
            counters then.
    """

    tree: TreeMark
    policy: Policy
    learned: tuple
    iteration: int
    planning_time_s: float
    exhausted: bool
    solution_announced: bool


class Planner:
    """Grows a :class:`TrajectoryTree` for an action hierarchy, one step at a time.

    Args:
        root_action: the top of the action hierarchy.
        start_state: the start configuration (the tree's root).
        policy: where to grow (random, normalized, backtracking, mcts).
        seed: the one seed all randomness flows from.
        observers: callables receiving every :data:`Event`.
    """

    def __init__(
        self,
        root_action: Action,
        start_state: State,
        policy: Policy,
        *,
        seed: int = 0,
        observers: Iterable[Observer] = (),
    ) -> None:
        self.root_action = root_action
        self.policy = policy
        self.seed = int(seed)
        self.observers: list[Observer] = list(observers)
        self.iteration = 0
        self.planning_time_s = 0.0
        #: meta actions that may learn from failed edges; a new search starts from nothing
        self._learners = [a for a in root_action.walk() if isinstance(a, MetaAction)]
        for action in self._learners:
            action.restore_learned(None)
        self._any_abandoned = False
        res = resolve_root(root_action, start_state, ExpansionContext(node_id=0, iteration=0))
        self.tree = TrajectoryTree(start_state, options=res.options, is_goal=res.reaches_goal)
        self.policy.reset(
            self.tree, np.random.Generator(np.random.PCG64(np.random.SeedSequence([self.seed, 0])))
        )
        self._started = False
        self._exhausted = False
        self._solution_announced = self.tree.solved

    # -- events -------------------------------------------------------------
    def subscribe(self, observer: Observer) -> None:
        self.observers.append(observer)

    @property
    def exhausted(self) -> bool:
        """Did the last step find nothing expandable (the tree cannot grow)?"""
        return self._exhausted

    def _emit(self, event: Event) -> None:
        for obs in self.observers:
            obs(event)

    # -- one iteration ------------------------------------------------------
    def start(self) -> None:
        """Emit :class:`SearchStarted` (once) and, when the start state already lies in
        the goal set, :class:`SolutionFound` at the root."""
        if self._started:
            return
        self._started = True
        self._emit(SearchStarted(self.tree))
        if self.tree.solved:
            self._emit(SolutionFound(0, self.tree.goal_ids[0], (0,)))

    def emit(self, event: Event) -> None:
        """Send ``event`` to every observer (for drivers stepping the planner themselves,
        such as :class:`hcsp.parallel.TreeDriver`)."""
        self._emit(event)

    def propose(self, *, announce: bool = True) -> Expansion | None:
        """Steps 1–2 of the next iteration: the policy's choice and the option to grow it.

        Counts the iteration and the node's selection; with ``announce`` emits
        :class:`NodeSelected` (a parallel driver announces it when the outcome
        is folded in instead). Returns None, counting nothing, when no node is
        expandable.
        """
        it = self.iteration + 1
        selection = self.policy.select(self.tree, it)
        if selection is None:
            return None
        self.iteration = it
        if announce:
            self._emit(NodeSelected(it, selection))
        parent = self.tree[selection.node_id]
        parent.times_selected += 1
        rng = expansion_rng(self.seed, it)
        options = parent.options
        if self._any_abandoned:  # never grow through what an action gave up on
            options = tuple(o for o in options if not abandoned(o)) or options
        option = choose_option(options, rng)
        return Expansion(it, selection, option, rng)

    def commit(
        self, expansion: Expansion, sample: Sample, result: PlanResult, plan_time_s: float
    ) -> Node:
        """Steps 4–5: add the expansion's outcome to the tree, resolve what comes next,
        tell the policy and emit :class:`NodeAdded` (then any :class:`NodesLocked` and
        :class:`SolutionFound`). The new node gets the next id."""
        it = expansion.iteration
        ctx = ExpansionContext(node_id=len(self.tree), iteration=it)
        node, checkpoints = self._add(
            expansion.selection.node_id, expansion.option, sample, result, plan_time_s, ctx
        )
        self.policy.observe(self.tree, node.id)
        self._emit(NodeAdded(it, node))
        if node.failed and report_failure(expansion.option, node.reason):
            self._abandon(it, node.id)
        # checkpoints complete only after the node exists for the policy and observers
        for event in checkpoints:
            self._lock(event.checkpoint, event.entry_node, node.id, it)
        if node.is_goal and not self._solution_announced:
            self._solution_announced = True
            self._emit(SolutionFound(it, node.id, tuple(self.tree.path_to(node.id))))
        return node

    # -- speculation --------------------------------------------------------
    def mark(self) -> PlannerMark:
        """Everything :meth:`rewind` needs to undo the iterations proposed and committed
        from now on: the tree's mark, a copy of the policy (sharing the tree and the
        action hierarchy, copying its statistics and generator) and the counters."""
        memo = {id(self.tree): self.tree, id(self.root_action): self.root_action}
        learned = tuple(a.learned() for a in self._learners)
        return PlannerMark(self.tree.mark(), copy.deepcopy(self.policy, memo), learned,
                           self.iteration, self.planning_time_s, self._exhausted,
                           self._solution_announced)

    def rewind(self, mark: PlannerMark) -> None:
        """Return to ``mark`` (once: its policy copy becomes the planner's). Events
        emitted since are not taken back; a driver that speculates holds them."""
        self.tree.rewind(mark.tree)
        self.policy = mark.policy
        for action, snapshot in zip(self._learners, mark.learned, strict=True):
            action.restore_learned(snapshot)
        self.iteration, self.planning_time_s = mark.iteration, mark.planning_time_s
        self._exhausted, self._solution_announced = mark.exhausted, mark.solution_announced

    def settle_failure(self, node_id: int, sample: Sample, result: PlanResult,
                       plan_time_s: float) -> Node:
        """Give failed node ``node_id``, committed before its outcome was known (as a
        failure with no sample: a speculation), the failed ``result``'s state, reason and
        planning time, as :meth:`commit` would have. No policy reads these fields of a
        failed node, so the tree grown since is the one the real outcome gives."""
        node = self.tree[node_id]
        if not node.failed or result.ok:
            raise ValueError(f"node {node_id}: only a failed edge settles with a failure")
        assert node.parent is not None
        node.state, node.reason = self._failure(node.parent, sample, result)
        node.planning_time_s = plan_time_s
        return node

    def _failure(self, parent_id: int, sample: Sample, result: PlanResult) -> tuple[State, str]:
        """A failed edge's node state (the sample, else the parent's) and its reason."""
        state = sample.target if sample.target is not None else self.tree[parent_id].state
        return state, result.reason or sample.reason or "failed"

    def step(self) -> StepResult:
        """Perform exactly one SEARCHCONFIGURATIONSPACE iteration."""
        if not self._started:
            self._started = True
            self._emit(SearchStarted(self.tree))
        t0 = time.perf_counter()
        expansion = self.propose()
        if expansion is None:
            self.iteration += 1
            it = self.iteration
            self._exhausted = True
            self._emit(SearchExhausted(it))
            self._finish(it, t0)
            return StepResult(it, None, None, None, self.tree.solved, exhausted=True)
        it = expansion.iteration
        parent = self.tree[expansion.selection.node_id]
        ctx = ExpansionContext(node_id=len(self.tree), iteration=it)
        t_plan = time.perf_counter()
        sample, result = expand_option(expansion.option, parent.state, expansion.rng, ctx)
        plan_time = time.perf_counter() - t_plan
        node = self.commit(expansion, sample, result, plan_time)
        self._finish(it, t0)
        return StepResult(it, expansion.selection, node.id, node.status, self.tree.solved)

    def _add(
        self,
        parent_id: int,
        option: Option,
        sample: Sample,
        result: PlanResult,
        plan_time: float,
        ctx: ExpansionContext,
    ) -> tuple[Node, tuple[CheckpointReached, ...]]:
        """Add the edge's outcome as a child; return it and the checkpoints it completes."""
        common = dict(action_path=option.path, planning_time_s=plan_time, iteration=ctx.iteration)
        if not result.ok:
            state, reason = self._failure(parent_id, sample, result)
            return self.tree.add_child(
                parent_id, state=state, status=EdgeStatus.FAILED, reason=reason, **common
            ), ()
        reached = result.reached if result.reached is not None else sample.target
        try:
            res = resolve_after(option.agenda, reached, ctx)
        except ActionError as exc:
            return self.tree.add_child(
                parent_id, state=reached, status=EdgeStatus.FAILED, reason=str(exc), **common
            ), ()
        node = self.tree.add_child(
            parent_id,
            state=reached,
            status=EdgeStatus.SUCCEEDED,
            trajectory=result.trajectory,
            options=res.options,
            is_goal=res.reaches_goal,
            **common,
        )
        return node, res.events

    def _abandon(self, iteration: int, failed_node: int) -> None:
        """Lock every node whose options all lead where an action gave up (after the
        failed edge ``failed_node`` taught it so)."""
        self._any_abandoned = True
        locked: list[int] = []
        why = ""
        for node in self.tree:
            node_why = "" if node.locked else given_up(node.options)
            if node_why:
                node.locked = True
                locked.append(node.id)
                why = why or node_why
        if locked:
            self.policy.on_locked(self.tree, locked)
            self._emit(NodesLocked(iteration, "gave up", failed_node, tuple(locked), why))

    def _lock(self, checkpoint: str, entry: int, reached: int, iteration: int) -> None:
        """Freeze the checkpoint's region: below ``entry`` but not below ``reached``."""
        keep = set(self.tree.subtree(reached))
        locked = [i for i in self.tree.subtree(entry) if i not in keep and not self.tree[i].locked]
        for i in locked:
            self.tree[i].locked = True
        self.policy.on_locked(self.tree, locked)
        self._emit(NodesLocked(iteration, checkpoint, reached, tuple(locked)))

    def _finish(self, it: int, t0: float) -> None:
        elapsed = time.perf_counter() - t0
        self.planning_time_s += elapsed
        self._emit(StepFinished(it, elapsed))

    # -- loops -----------------------------------------------------------------
    def run(
        self,
        *,
        budget: int | None = None,
        time_limit: float | None = None,
        until_solved: bool = True,
    ) -> RunResult:
        """Step until solved (if ``until_solved``), ``budget`` more iterations,
        ``time_limit`` seconds of planning, or exhaustion — whichever comes first."""
        start_it = self.iteration
        t_start = time.perf_counter()
        stopped_by = "budget"
        self.start()  # the start state may already be a goal
        while True:
            if until_solved and self.tree.solved:
                stopped_by = "solved"
                break
            if self._exhausted:
                stopped_by = "exhausted"
                break
            if budget is not None and self.iteration - start_it >= budget:
                stopped_by = "budget"
                break
            if time_limit is not None and time.perf_counter() - t_start >= time_limit:
                stopped_by = "time_limit"
                break
            if budget is None and time_limit is None and not until_solved:
                raise ValueError("run() needs a budget, a time limit or until_solved=True")
            self.step()
        return RunResult(
            solved=self.tree.solved,
            iterations=self.iteration,
            planning_time_s=self.planning_time_s,
            stopped_by=stopped_by,
            solution=tuple(self.tree.solution()),
        )
