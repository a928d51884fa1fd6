"""The action interface of thesis §2.2 and the agenda that flattens it.

An *action* is one level of SEARCHCONFIGURATIONSPACE (Alg. 1). Two kinds:

* :class:`PrimitiveAction` plans directly: GENERATEINTERMEDIATESTATES is
  :meth:`PrimitiveAction.sample` (a new target state from a source state) and
  RUNPRIMITIVEPLANNER is :meth:`PrimitiveAction.plan` (a trajectory to it, or a
  failure with its reason).
* :class:`MetaAction` (Sequence, Parallel, Repetition, Checkpoint, PDDL, ...)
  decides *what comes next* from a state: CHOOSESTARTGOALSETS / GETSUBGRAPH.

How the hierarchy maps onto one trajectory tree (our reading, see docs/architecture.md):
a tree node is ``(state, agenda)`` where the agenda is the stack of meta-action
frames still open above it — the remaining work in the hierarchy. Resolving
the agenda against the node's state yields the primitive *options* that can
grow the node (more than one under a Parallel), whether the node already lies
in the goal set, and checkpoint events. Expanding a node samples a successor
through one option's primitive; a sample that cannot be planned to becomes a
failed (red) child, as in Fig. 5.1.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from collections.abc import Hashable, Sequence
from dataclasses import dataclass, field
from typing import Any, ClassVar

import numpy as np

from hcsp.core.state import State
from hcsp.core.trajectory import Trajectory

MAX_RESOLUTION_DEPTH = 256


class ActionError(RuntimeError):
    """A hierarchy that cannot be resolved (e.g. a loop with no primitive)."""


@dataclass(frozen=True)
class Sample:
    """Result of generating an intermediate state (a target for an edge).

    ``target`` is None when no state could be generated (e.g. IK failed);
    ``reason`` then says why.
    """

    target: State | None
    reason: str = ""


@dataclass(frozen=True)
class PlanResult:
    """Result of planning an edge from a source state to a target state."""

    ok: bool
    trajectory: Trajectory | None = None
    reason: str = ""
    #: the state actually reached (defaults to the target); lets a planner
    #: snap or adjust the target.
    reached: State | None = None
    #: plain data of the shortening left to do on the trajectory — it changes
    #: neither the outcome nor the state reached — when the context asked to
    #: defer it; :meth:`PrimitiveAction.shorten` does it.
    shortening: Any = None


@dataclass(frozen=True)
class ExpansionContext:
    """What an action may know about where it is being expanded.

    Attributes:
        node_id: id the new node will get (or the node being resolved).
        iteration: the planner iteration (1-based).
    """

    node_id: int
    iteration: int
    #: hand back the trajectory's shortening in :attr:`PlanResult.shortening`
    #: instead of doing it (a parallel driver runs it on another worker).
    defer_shortening: bool = False


class Action(ABC):  # noqa: B024 (abstract methods live in the two subclasses)
    """A node of the action hierarchy (Fig. 3.1: start set, goal set)."""

    #: registry name of the action type (e.g. ``"sequence"``).
    type_name: ClassVar[str] = "action"

    def __init__(self, name: str) -> None:
        self.name = name

    def children(self) -> tuple[Action, ...]:
        """Direct subactions (empty for primitives)."""
        return ()

    @property
    def is_primitive(self) -> bool:
        return False

    def walk(self) -> list[Action]:
        """This action and all its descendants, depth first."""
        out: list[Action] = [self]
        for child in self.children():
            out.extend(child.walk())
        return out

    def __repr__(self) -> str:
        return f"{type(self).__name__}({self.name!r})"


class PrimitiveAction(Action):
    """An action that finds trajectories directly (§2.2 item 4)."""

    @property
    def is_primitive(self) -> bool:
        return True

    @abstractmethod
    def sample(self, source: State, rng: np.random.Generator, ctx: ExpansionContext) -> Sample:
        """Generate an intermediate state reachable (perhaps) from ``source``."""

    @abstractmethod
    def plan(
        self, source: State, target: State, rng: np.random.Generator, ctx: ExpansionContext
    ) -> PlanResult:
        """Plan a trajectory from ``source`` to ``target``."""

    def shorten(self, source: State, shortening: Any) -> Trajectory | None:
        """Do the shortening ``plan`` deferred (:attr:`PlanResult.shortening`) for an
        edge from ``source``: the trajectory ``plan`` would have returned without
        deferral, or None when that is the one already returned. Must be a
        deterministic function of its arguments (it may run in another process)."""
        raise NotImplementedError(f"{type(self).__name__} defers no shortening")


# -- agenda --------------------------------------------------------------


@dataclass(frozen=True)
class Frame:
    """An open meta action with its program counter ``data``."""

    action: MetaAction
    data: Hashable


Agenda = tuple[Frame, ...]  # bottom of the stack first


@dataclass(frozen=True)
class Call:
    """A meta action's step: run ``child``, then resume self with ``data``.

    ``weight`` (> 0) is the step's relative chance among the alternatives
    offered together (a weighted Parallel, §2.2 item 3: "a subaction selected
    from a distribution over actions"); it multiplies into the weight of every
    option found below it.
    """

    child: Action
    data: Hashable
    weight: float = 1.0
    #: checkpoints completed by taking this step (e.g. a plan step that commits)
    events: tuple[CheckpointReached, ...] = ()


@dataclass(frozen=True)
class CheckpointReached:
    """A checkpoint's child reached its goal set: lock the region below ``entry_node``."""

    checkpoint: str
    entry_node: int


@dataclass(frozen=True)
class Done:
    """A meta action's step: this action is finished (its goal set is reached)."""

    events: tuple[CheckpointReached, ...] = ()


Step = Call | Done


class MetaAction(Action):
    """An action that delegates to subactions (§3.1, §3.3)."""

    @abstractmethod
    def begin(self, state: State, ctx: ExpansionContext) -> Hashable:
        """Initial program counter when the action is entered in ``state``."""

    @abstractmethod
    def advance(self, data: Hashable, state: State, ctx: ExpansionContext) -> Sequence[Step]:
        """The steps available from program counter ``data`` in ``state``.

        Several steps are alternatives (e.g. a Parallel's branches); an empty
        list is a dead end.
        """

    # -- learning from failed edges (optional; the defaults learn nothing) -------------

    def edge_failed(self, data: Hashable, reason: str) -> bool:
        """A primitive run below this action's frame, at program counter ``data``,
        failed with ``reason``. True when the action now gives up on some program
        counters (:meth:`abandons`): the planner then locks the nodes that lead only there."""
        return False

    def abandons(self, data: Hashable) -> str:
        """Why this action gave up on program counter ``data`` ("" when it did not)."""
        return ""

    def learned(self) -> Any:
        """A snapshot of what the action learned in the current search (for rewinding)."""
        return None

    def restore_learned(self, snapshot: Any) -> None:
        """Return to a :meth:`learned` snapshot; None forgets everything (a new search)."""


@dataclass(frozen=True)
class Option:
    """One way to grow a node: run ``primitive``, then continue with ``agenda``.

    ``path`` names the actions from the hierarchy's root to the primitive;
    ``weight`` is the option's relative chance of being chosen when a node is
    grown (the product of the :class:`Call` weights that led to it).
    """

    primitive: PrimitiveAction
    agenda: Agenda
    path: tuple[str, ...]
    weight: float = 1.0


@dataclass(frozen=True)
class Resolution:
    """What an agenda means in a given state."""

    options: tuple[Option, ...] = ()
    reaches_goal: bool = False
    events: tuple[CheckpointReached, ...] = field(default=())


def abandoned(option: Option) -> str:
    """Why an open action of ``option``'s agenda gave up on it ("" when none did)."""
    for frame in option.agenda:
        why = frame.action.abandons(frame.data)
        if why:
            return why
    return ""


def given_up(options: Sequence[Option]) -> str:
    """Why open actions gave up on every one of ``options`` (the first reason); "" when
    one is still live or there are none."""
    whys = [abandoned(o) for o in options]
    return whys[0] if whys and all(whys) else ""


def report_failure(option: Option, reason: str) -> bool:
    """Tell every open action of ``option``'s agenda that it failed with ``reason``;
    True when one of them gave something up (:meth:`MetaAction.edge_failed`)."""
    return any([frame.action.edge_failed(frame.data, reason) for frame in option.agenda])


def _frame_names(agenda: Agenda) -> tuple[str, ...]:
    return tuple(f.action.name for f in agenda)


def _enter(action: Action, rest: Agenda, state: State, ctx: ExpansionContext, out: _Acc, d: int,
           w: float = 1.0):
    if d > MAX_RESOLUTION_DEPTH:
        raise ActionError(
            f"action {action.name!r}: hierarchy resolves without reaching a primitive"
        )
    if isinstance(action, PrimitiveAction):
        out.options.append(Option(action, rest, (*_frame_names(rest), action.name), w))
        return
    assert isinstance(action, MetaAction)
    _advance(Frame(action, action.begin(state, ctx)), rest, state, ctx, out, d + 1, w)


def _advance(frame: Frame, rest: Agenda, state: State, ctx: ExpansionContext, out: _Acc, d: int,
             w: float = 1.0):
    if d > MAX_RESOLUTION_DEPTH:
        raise ActionError(f"action {frame.action.name!r}: hierarchy loops without a primitive")
    for step in frame.action.advance(frame.data, state, ctx):
        if isinstance(step, Call):
            out.events.extend(step.events)
            _enter(step.child, (*rest, Frame(frame.action, step.data)), state, ctx, out, d + 1,
                   w * step.weight)
        else:
            out.events.extend(step.events)
            _continue(rest, state, ctx, out, d + 1, w)


def _continue(agenda: Agenda, state: State, ctx: ExpansionContext, out: _Acc, d: int,
              w: float = 1.0):
    if not agenda:
        out.goal = True
        return
    _advance(agenda[-1], agenda[:-1], state, ctx, out, d, w)


@dataclass
class _Acc:
    options: list[Option] = field(default_factory=list)
    events: list[CheckpointReached] = field(default_factory=list)
    goal: bool = False


def resolve_root(root: Action, state: State, ctx: ExpansionContext) -> Resolution:
    """Resolve a fresh hierarchy at its start state (the tree's root)."""
    acc = _Acc()
    _enter(root, (), state, ctx, acc, 0)
    return Resolution(tuple(acc.options), acc.goal, tuple(acc.events))


def resolve_after(agenda: Agenda, state: State, ctx: ExpansionContext) -> Resolution:
    """Resolve what remains after a primitive finished in ``state``."""
    acc = _Acc()
    _continue(agenda, state, ctx, acc, 0)
    return Resolution(tuple(acc.options), acc.goal, tuple(acc.events))


def describe(action: Action, indent: int = 0) -> str:
    """An indented text outline of a hierarchy."""
    lines = [f"{'  ' * indent}{action.type_name} {action.name}"]
    for child in action.children():
        lines.append(describe(child, indent + 1))
    return "\n".join(lines)


def find_action(root: Action, name: str) -> Any:
    """The action called ``name`` in the hierarchy below ``root`` (or None)."""
    for a in root.walk():
        if a.name == name:
            return a
    return None
