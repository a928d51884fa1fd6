"""The PDDL action of thesis §3.3.1: symbolic planning from each start configuration.

"The PDDL action is a type of parallel meta-action, where its subactions are
sequence actions. The sequences are dynamically generated using symbolic
planning from the PDDL action's start configurations." Here:

1. :meth:`PDDLAction.begin` abstracts the state it is entered in into a
   symbolic state (the true ground atoms, evaluated from geometry by the
   ``abstraction`` it is given) and asks the symbolic planner for a plan from
   it — once per distinct symbolic state: plans are cached by that frozenset;
2. the program counter is ``(symbolic state, step index)``; :meth:`advance`
   delegates step *i* to the action built for the plan's *i*-th grounded
   operator (e.g. ``GraspBlock(C)``), so different start configurations can
   yield different sequences (Fig. 3.8);
3. after the last step, the goal is tested on the geometry of the state
   reached (``goal_check``), and the action is done.

Whatever goes wrong symbolically is a *failed edge with its reason*, never a
dead end or an exception: no plan (an unsolvable goal, a planner error), a
plan step whose operator grounding was not built, or a goal that does not
hold geometrically after the plan each delegate to a tiny
:class:`Unplannable` primitive whose sample fails with that reason, and the
search goes on elsewhere.

This module is core: it knows nothing of PDDL text or of the planner used
(``hcsp.domains.symbolic.planner`` provides Fast Downward); the planner is an object
handed to the action.
"""

from __future__ import annotations

from collections.abc import Callable, Hashable, Mapping
from dataclasses import dataclass, replace
from typing import Protocol

import numpy as np

from hcsp.core.action import (
    Action,
    Call,
    CheckpointReached,
    Done,
    ExpansionContext,
    MetaAction,
    PlanResult,
    PrimitiveAction,
    Sample,
    Step,
)
from hcsp.core.state import State

#: a grounded operator: ``(operator name, (object, ...))``, PDDL names in lower case
GroundOperator = tuple[str, tuple[str, ...]]
#: a symbolic state: the true ground atoms ``(predicate, (object, ...))``
SymbolicState = frozenset[tuple[str, tuple[str, ...]]]

#: program counter step index of a frame whose next action can only fail
_FAILED = -1


@dataclass(frozen=True)
class SymbolicPlan:
    """A symbolic planner's answer.

    Attributes:
        steps: the grounded operators in order, or None when there is no plan.
        reason: the planner's status, or why there is no plan (one line).
    """

    steps: tuple[GroundOperator, ...] | None
    reason: str = ""


class SymbolicPlanner(Protocol):
    """Plans from a symbolic state to the task's goal; must not raise.

    A planner may also offer ``alternatives(atoms) -> list[SymbolicPlan]`` (e.g. one
    plan per disjunct of the goal); the PDDL action then branches over them.
    """

    def plan(self, atoms: SymbolicState) -> SymbolicPlan: ...


class Unplannable(PrimitiveAction):
    """A primitive that always fails with ``reason``: a symbolic failure as a red edge."""

    type_name = "unplannable"

    def __init__(self, name: str, reason: str) -> None:
        super().__init__(name)
        self.reason = reason

    def sample(self, source: State, rng: np.random.Generator, ctx: ExpansionContext) -> Sample:
        return Sample(None, self.reason)

    def plan(self, source: State, target: State, rng: np.random.Generator,
             ctx: ExpansionContext) -> PlanResult:
        return PlanResult(False, reason=self.reason)


class PDDLAction(MetaAction):
    """§3.3.1: delegate to the symbolic plan found from the entry state's predicates.

    Args:
        name: the action's name.
        abstraction: state -> its symbolic state (the true ground atoms).
        planner: the symbolic planner (called once per distinct symbolic state).
        operators: grounded operator -> the action performing it.
        unbuilt: grounded operator -> why no action could be built for it.
        goal_check: symbolic state -> "" when the goal holds, else why not; run
            on the state reached after the plan's last step (None: no check).
        show_atoms: symbolic state -> text for messages.
        show_operator: grounded operator -> its action's name (``GraspBlock(C)``).
        rounds: plans in all: when the goal check fails after a plan and fewer
            than ``rounds`` plans were followed, plan again from the state reached
            (geometry the plan did not foresee, e.g. an object moved out of the way).
        abandon_after: give up one of several alternative plans (one per goal
            disjunct) once one of its steps has failed this many times without ever
            succeeding (e.g. a tower that cannot be topped where the plan builds
            it); the search then grows only the others. 0: never give up.
        commit_after: operators (PDDL names) after which the search commits, as a
            Checkpoint (§3.1.4) spanning the plan steps since the last commit: once
            such a step is done, every other attempt at the steps since the previous
            commit (or since the action began) is locked.
    """

    type_name = "pddl"

    def __init__(
        self,
        name: str,
        *,
        abstraction: Callable[[State], SymbolicState],
        planner: SymbolicPlanner,
        operators: Mapping[GroundOperator, Action],
        unbuilt: Mapping[GroundOperator, str] | None = None,
        goal_check: Callable[[SymbolicState], str] | None = None,
        show_atoms: Callable[[SymbolicState], str] = lambda atoms: str(sorted(atoms)),
        show_operator: Callable[[GroundOperator], str] = lambda op: f"{op[0]}{op[1]}",
        rounds: int = 1,
        abandon_after: int = 0,
        commit_after: frozenset[str] = frozenset(),
    ) -> None:
        super().__init__(name)
        self.abstraction = abstraction
        self.planner = planner
        self.operators = dict(operators)
        self.unbuilt = dict(unbuilt or {})
        self.goal_check = goal_check
        self.show_atoms = show_atoms
        self.show_operator = show_operator
        self.rounds = max(1, int(rounds))
        self.abandon_after = max(0, int(abandon_after))
        self.commit_after = frozenset(commit_after)
        #: (symbolic state, alternative, step index) -> failed edges under that step
        self._step_failures: dict[tuple[SymbolicState, int, int], int] = {}
        #: the (symbolic state, alternative, step index) steps that have succeeded
        self._step_done: set[tuple[SymbolicState, int, int]] = set()
        #: (symbolic state, alternative) -> (step index, why) of the plans given up
        self._given_up: dict[tuple[SymbolicState, int], tuple[int, str]] = {}
        self._plans: dict[SymbolicState, tuple[SymbolicPlan, ...]] = {}
        self._failures: dict[tuple[str, str], Unplannable] = {}
        #: how many times the planner was asked (once per distinct symbolic state)
        self.planner_calls = 0

    def children(self) -> tuple[Action, ...]:
        return tuple(self.operators[k] for k in sorted(self.operators))

    # -- plans -------------------------------------------------------------------

    def plan_for(self, atoms: SymbolicState, alternative: int = 0) -> SymbolicPlan:
        """The (cached) plan from the symbolic state ``atoms`` (one of its alternatives)."""
        plans = self.plans_for(atoms)
        return plans[min(alternative, len(plans) - 1)]

    def plans_for(self, atoms: SymbolicState) -> tuple[SymbolicPlan, ...]:
        """The (cached) alternative plans from ``atoms``: those with steps first in the
        planner's order, or the first failure when none has steps."""
        plans = self._plans.get(atoms)
        if plans is None:
            ask = getattr(self.planner, "alternatives", None)
            try:
                found = list(ask(atoms)) if ask is not None else [self.planner.plan(atoms)]
            except Exception as exc:  # a planner breaking its promise still only fails edges
                found = [SymbolicPlan(None, f"the planner raised {type(exc).__name__}: {exc}")]
            self.planner_calls += len(found)
            good = tuple(dict.fromkeys(p for p in found if p.steps is not None))  # distinct
            plans = self._plans[atoms] = good or (found[0],)
        return plans

    def forget_plans(self) -> None:
        """Drop the cached plans, the call count and what was learned (a new search
        starts from nothing)."""
        self._plans.clear()
        self.planner_calls = 0
        self.restore_learned(None)

    # -- giving up plans whose steps only fail ------------------------------------------

    def learned(self) -> tuple:
        return dict(self._step_failures), set(self._step_done), dict(self._given_up)

    def restore_learned(self, snapshot: tuple | None) -> None:
        if snapshot is None:
            self._step_failures, self._step_done, self._given_up = {}, set(), {}
        else:
            failures, done, given_up = snapshot
            self._step_failures, self._step_done = dict(failures), set(done)
            self._given_up = dict(given_up)

    def edge_failed(self, data: Hashable, reason: str) -> bool:
        key, alt, index, _, _ = data  # type: ignore[misc]
        step = index - 1  # the frame resumes after step ``index - 1``, the one running
        if self.abandon_after <= 0 or step < 0 or (key, alt) in self._given_up:
            return False
        if (key, alt, step) in self._step_done:
            return False
        n = self._step_failures[(key, alt, step)] = self._step_failures.get((key, alt, step), 0) + 1
        plans = self._plans.get(key, ())
        others = [a for a in range(len(plans)) if a != alt and (key, a) not in self._given_up]
        if n < self.abandon_after or not others:
            return False
        op = plans[alt].steps[step]  # type: ignore[index]
        self._given_up[(key, alt)] = (step, (
            f"{self.name}: gave up the plan to goal alternative {alt + 1} of {len(plans)}: "
            f"its step {step + 1} {self.show_operator(op)} failed {n} times and never "
            f"succeeded (last: {reason})"))
        return True

    def abandons(self, data: Hashable) -> str:
        key, alt, index, _, _ = data  # type: ignore[misc]
        given_up = self._given_up.get((key, alt))
        if given_up is None:
            return ""
        step, why = given_up
        return why if index == _FAILED or step >= index - 1 else ""

    def plan_names(self, state: State) -> list[str] | None:
        """The plan from ``state`` as action names (``GraspBlock(C)``, ...), None if none."""
        plan = self.plan_for(self.abstraction(state))
        return None if plan.steps is None else [self.show_operator(op) for op in plan.steps]

    def _fail(self, kind: str, reason: str, key: SymbolicState) -> list[Step]:
        action = self._failures.get((kind, reason))
        if action is None:
            action = self._failures[(kind, reason)] = Unplannable(kind, reason)
        return [Call(action, (key, 0, _FAILED, 0, -1))]

    # -- MetaAction ------------------------------------------------------------------

    def begin(self, state: State, ctx: ExpansionContext) -> Hashable:
        atoms = self.abstraction(state)
        self.plans_for(atoms)
        # program counter: (symbolic state, alternative, next step, round, last commit node)
        return (atoms, 0, 0, 1, ctx.node_id)

    def advance(self, data: Hashable, state: State, ctx: ExpansionContext) -> list[Step]:
        key, alt, index, round_, since = data  # type: ignore[misc]
        if index == _FAILED:
            return []  # only reached if an Unplannable succeeded, which it cannot
        plans = self.plans_for(key)
        plan = plans[min(alt, len(plans) - 1)]
        events: tuple[CheckpointReached, ...] = ()
        if index > 0:
            self._step_done.add((key, alt, index - 1))
            if plan.steps is not None and plan.steps[index - 1][0] in self.commit_after:
                events, since = (CheckpointReached(self.name, int(since)),), ctx.node_id
        if index == 0 and len(plans) > 1:  # branch over the alternatives (a Parallel)
            live = [a for a in range(len(plans)) if (key, a) not in self._given_up]
            steps = [step for a in live
                     for step in self._step(plans[a], key, a, 0, round_, since, state, ctx)]
        else:
            steps = self._step(plan, key, alt, index, round_, since, state, ctx)
        if events and steps:  # the commit travels with the first step taken from here
            steps[0] = replace(steps[0], events=steps[0].events + events)
        return steps

    def _step(self, plan: SymbolicPlan, key: SymbolicState, alt: int, index: int, round_: int,
              since: int, state: State, ctx: ExpansionContext) -> list[Step]:
        if plan.steps is None:
            return self._fail("no_plan", f"{self.name}: no symbolic plan from "
                                         f"{self.show_atoms(key)}: {plan.reason}", key)
        given_up = self._given_up.get((key, alt))
        if given_up is not None and given_up[0] >= index:
            return self._fail("gave_up", given_up[1], key)
        if index < len(plan.steps):
            op = plan.steps[index]
            action = self.operators.get(op)
            if action is None:
                why = self.unbuilt.get(op, "no template for the operator")
                return self._fail("unbuilt", f"{self.name}: plan step {index + 1} "
                                             f"{self.show_operator(op)} was not built: {why}", key)
            return [Call(action, (key, alt, index + 1, round_, since))]
        if self.goal_check is not None:
            atoms = self.abstraction(state)
            why = self.goal_check(atoms)
            if why and round_ < self.rounds:
                return self.advance((atoms, 0, 0, round_ + 1, since), state, ctx)
            if why:
                return self._fail("goal_check", f"{self.name}: after the plan, {why}", key)
        return [Done()]
