"""Small toy domains and helpers for the core tests.

Everything here is deliberately tiny and fully controlled by the test that
uses it: a 1-D counter ``x`` moved by primitives whose success rule the test
chooses, primitives that always fail, produce no sample, or raise, a meta
action that dead-ends, fixed-choice policies and an event recorder.

Import as ``from tests.toy import ...`` (``python -m pytest`` from the repo
root puts the root on ``sys.path``).
"""

from __future__ import annotations

from collections.abc import Callable, Hashable
from dataclasses import dataclass, field

import numpy as np

from hcsp.actions.general import Predicate
from hcsp.core.action import (
    ExpansionContext,
    MetaAction,
    PlanResult,
    PrimitiveAction,
    Sample,
    Step,
)
from hcsp.core.policy import Candidate, Policy, Selection
from hcsp.core.state import State
from hcsp.core.trajectory import Trajectory
from hcsp.core.tree import TrajectoryTree

Rule = Callable[[State, State, np.random.Generator], bool]


def start(x: float = 0.0, **parts: float) -> State:
    """A start state with the counter ``x`` (and any other scalar parts)."""
    return State({"x": [x], **{k: [v] for k, v in parts.items()}})


def x_of(state: State) -> float:
    return state.scalar("x")


def at_least(value: float, part: str = "x") -> Predicate:
    return Predicate(f"{part}>={value}", lambda s: s.scalar(part) >= value)


def _always(source: State, target: State, rng: np.random.Generator) -> bool:
    return True


class Increment(PrimitiveAction):
    """Sample ``part := part + by``; plan succeeds iff ``ok(source, target, rng)``.

    The trajectory is the straight segment ``[[old], [new]]`` of ``part``.
    Every call is counted in :attr:`samples` / :attr:`plans`.
    """

    type_name = "increment"

    def __init__(self, name: str, *, part: str = "x", by: float = 1.0, ok: Rule = _always) -> None:
        super().__init__(name)
        self.part, self.by, self.ok = part, by, ok
        self.samples = 0
        self.plans = 0

    def sample(self, source: State, rng: np.random.Generator, ctx: ExpansionContext) -> Sample:
        self.samples += 1
        return Sample(source.with_parts(**{self.part: [source.scalar(self.part) + self.by]}))

    def plan(self, source, target, rng, ctx) -> PlanResult:
        self.plans += 1
        if not self.ok(source, target, rng):
            value = target.scalar(self.part)
            return PlanResult(False, reason=f"{self.name}: rule rejected {value}")
        traj = Trajectory(self.part, [[source.scalar(self.part)], [target.scalar(self.part)]])
        return PlanResult(True, traj)


class UniformSet(PrimitiveAction):
    """Sample ``part ~ U[lo, hi]`` from the expansion generator; plan by ``ok``."""

    type_name = "uniform_set"

    def __init__(self, name: str, *, part: str = "x", lo: float = 0.0, hi: float = 1.0,
                 ok: Rule = _always) -> None:
        super().__init__(name)
        self.part, self.lo, self.hi, self.ok = part, lo, hi, ok

    def sample(self, source, rng, ctx) -> Sample:
        return Sample(source.with_parts(**{self.part: [float(rng.uniform(self.lo, self.hi))]}))

    def plan(self, source, target, rng, ctx) -> PlanResult:
        if not self.ok(source, target, rng):
            return PlanResult(False, reason=f"{self.name}: rejected")
        return PlanResult(True, Trajectory(self.part, [[source.scalar(self.part)],
                                                        [target.scalar(self.part)]]))


class AlwaysFail(PrimitiveAction):
    """Samples a state (``x`` set to -1) but can never plan to it."""

    type_name = "always_fail"

    def __init__(self, name: str, reason: str = "blocked by design") -> None:
        super().__init__(name)
        self.reason = reason
        self.plans = 0

    def sample(self, source, rng, ctx) -> Sample:
        return Sample(source.with_parts(x=[-1.0]))

    def plan(self, source, target, rng, ctx) -> PlanResult:
        self.plans += 1
        return PlanResult(False, reason=self.reason)


class NoSample(PrimitiveAction):
    """Cannot generate any intermediate state (like an IK failure)."""

    type_name = "no_sample"

    def __init__(self, name: str, reason: str = "no IK solution") -> None:
        super().__init__(name)
        self.reason = reason

    def sample(self, source, rng, ctx) -> Sample:
        return Sample(None, self.reason)

    def plan(self, source, target, rng, ctx) -> PlanResult:  # pragma: no cover - never reached
        raise AssertionError("plan() must not be called without a sample")


class Raises(PrimitiveAction):
    """Raises ``exc`` from :meth:`sample` (``where="sample"``) or :meth:`plan`."""

    type_name = "raises"

    def __init__(self, name: str, *, where: str = "plan", exc: Exception | None = None) -> None:
        super().__init__(name)
        assert where in ("sample", "plan")
        self.where = where
        self.exc = exc if exc is not None else RuntimeError("backend exploded")

    def sample(self, source, rng, ctx) -> Sample:
        if self.where == "sample":
            raise self.exc
        return Sample(source.with_parts(x=[source.scalar("x") + 1.0]))

    def plan(self, source, target, rng, ctx) -> PlanResult:
        raise self.exc


class DeadEnd(MetaAction):
    """A meta action that offers nothing at all (every state is a dead end)."""

    type_name = "dead_end"

    def begin(self, state: State, ctx: ExpansionContext) -> Hashable:
        return 0

    def advance(self, data: Hashable, state: State, ctx: ExpansionContext) -> list[Step]:
        return []


class FixedPolicy(Policy):
    """Always selects ``choose(tree)`` (default: the root) while it is expandable."""

    name = "fixed"

    def __init__(self, choose: Callable[[TrajectoryTree], int] = lambda tree: 0) -> None:
        self.choose = choose
        self.observed: list[int] = []
        self.locked: list[int] = []

    def select(self, tree: TrajectoryTree, iteration: int) -> Selection | None:
        node_id = self.choose(tree)
        if node_id is None or not tree[node_id].expandable:
            return None
        return Selection(node_id, "fixed", (Candidate(node_id, {}, True),))

    def observe(self, tree: TrajectoryTree, node_id: int) -> None:
        self.observed.append(node_id)

    def on_locked(self, tree, node_ids) -> None:
        self.locked.extend(node_ids)


def deepest_expandable(tree: TrajectoryTree) -> int | None:
    """The deepest expandable node (latest on ties): a greedy depth-first choice."""
    ids = [n.id for n in tree if n.expandable]
    if not ids:
        return None
    return max(ids, key=lambda i: (tree[i].depth, i))


@dataclass
class Recorder:
    """An observer that keeps every event."""

    events: list = field(default_factory=list)

    def __call__(self, event) -> None:
        self.events.append(event)

    def of(self, kind: type) -> list:
        return [e for e in self.events if isinstance(e, kind)]

    def kinds(self) -> list[str]:
        return [type(e).__name__ for e in self.events]
