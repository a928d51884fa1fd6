"""General purpose actions of thesis §3.1: Sequence, Parallel, Repetition, Checkpoint,
and Guard (a child offered only where a predicate holds).

Each is a :class:`~hcsp.core.action.MetaAction`: it never plans, it says what
comes next from a state. Program counters (the ``data`` of a frame):

* Sequence: index of the next child.
* Parallel: ``None`` before a branch is chosen, then the chosen branch index.
* Repetition: how many times the child has completed.
* Checkpoint: ``("enter", 0)`` then ``("in", entry_node_id)``.
* Guard: ``False`` before the child, ``True`` after it.
"""

from __future__ import annotations

from collections.abc import Hashable
from collections.abc import Sequence as Seq

from hcsp.core.action import (
    Action,
    Call,
    CheckpointReached,
    Done,
    ExpansionContext,
    MetaAction,
    Step,
)
from hcsp.core.predicate import Predicate
from hcsp.core.state import State


class SequenceAction(MetaAction):
    """§3.1.1: subactions in a fixed order; C_g^i ⊆ C_s^{i+1}."""

    type_name = "sequence"

    def __init__(self, name: str, children: Seq[Action]) -> None:
        super().__init__(name)
        if not children:
            raise ValueError(f"sequence {name!r} needs at least one child")
        self._children = tuple(children)

    def children(self) -> tuple[Action, ...]:
        return self._children

    def begin(self, state: State, ctx: ExpansionContext) -> Hashable:
        return 0

    def advance(self, data: Hashable, state: State, ctx: ExpansionContext) -> list[Step]:
        i = int(data)  # type: ignore[arg-type]
        if i < len(self._children):
            return [Call(self._children[i], i + 1)]
        return [Done()]


class ParallelAction(MetaAction):
    """§3.1.2: alternative subactions, only one of which must be performed.

    Every branch is an option at the node where the Parallel is entered; each
    expansion there picks one branch, so the children of that node spread over
    all the alternatives: uniformly, or in proportion to ``weights`` (one
    positive number per child; §2.2 item 3, "a subaction selected from a
    distribution over actions").
    """

    type_name = "parallel"

    def __init__(self, name: str, children: Seq[Action], *,
                 weights: Seq[float] | None = None) -> None:
        super().__init__(name)
        if not children:
            raise ValueError(f"parallel {name!r} needs at least one child")
        self._children = tuple(children)
        if weights is None:
            weights = [1.0] * len(self._children)
        if len(weights) != len(self._children):
            raise ValueError(f"parallel {name!r}: {len(weights)} weights for "
                             f"{len(self._children)} children")
        if not all(w > 0 for w in weights):
            raise ValueError(f"parallel {name!r}: weights must be > 0, got {list(weights)}")
        self.weights = tuple(float(w) for w in weights)

    def children(self) -> tuple[Action, ...]:
        return self._children

    def begin(self, state: State, ctx: ExpansionContext) -> Hashable:
        return None

    def advance(self, data: Hashable, state: State, ctx: ExpansionContext) -> list[Step]:
        if data is None:
            return [Call(child, i, w)
                    for i, (child, w) in enumerate(zip(self._children, self.weights, strict=True))]
        return [Done()]


class RepetitionAction(MetaAction):
    """§3.1.3: invoke the child until the goal predicate holds.

    Configurations the child produces that are not in the goal set are fed
    back into the child's start set; configurations in the goal set leave the
    repetition. The goal is also tested on entry (zero repetitions when it
    already holds). ``max_repeats`` bounds the loop (a dead end beyond it).
    """

    type_name = "repetition"

    def __init__(
        self, name: str, child: Action, until: Predicate, *, max_repeats: int = 1000
    ) -> None:
        super().__init__(name)
        if max_repeats < 1:
            raise ValueError(f"repetition {name!r}: max_repeats must be >= 1")
        self.child = child
        self.until = until
        self.max_repeats = max_repeats

    def children(self) -> tuple[Action, ...]:
        return (self.child,)

    def begin(self, state: State, ctx: ExpansionContext) -> Hashable:
        return 0

    def advance(self, data: Hashable, state: State, ctx: ExpansionContext) -> list[Step]:
        done = int(data)  # type: ignore[arg-type]
        if self.until(state):
            return [Done()]
        if done >= self.max_repeats:
            return []
        return [Call(self.child, done + 1)]


class CheckpointAction(MetaAction):
    """§3.1.4: once the child reaches its goal set, lock that portion of the plan.

    When a path through the child completes at node ``n``, every node that
    entered this checkpoint instance (the subtree of the entry node) except
    ``n``'s own subtree is locked: planning there stops for good.
    """

    type_name = "checkpoint"

    def __init__(self, name: str, child: Action) -> None:
        super().__init__(name)
        self.child = child

    def children(self) -> tuple[Action, ...]:
        return (self.child,)

    def begin(self, state: State, ctx: ExpansionContext) -> Hashable:
        return ("enter", ctx.node_id)

    def advance(self, data: Hashable, state: State, ctx: ExpansionContext) -> list[Step]:
        phase, entry = data  # type: ignore[misc]
        if phase == "enter":
            return [Call(self.child, ("in", entry))]
        return [Done((CheckpointReached(self.name, int(entry)),))]


class GuardAction(MetaAction):
    """The child, offered only from states where ``when`` holds (elsewhere a dead end).

    Under a Parallel this makes a branch conditional on the state the Parallel
    is entered in — e.g. "move this object aside" only when it stands next to
    the one to be picked — so the search never grows branches that cannot matter.
    """

    type_name = "guard"

    def __init__(self, name: str, child: Action, when: Predicate) -> None:
        super().__init__(name)
        self.child = child
        self.when = when

    def children(self) -> tuple[Action, ...]:
        return (self.child,)

    def begin(self, state: State, ctx: ExpansionContext) -> Hashable:
        return False

    def advance(self, data: Hashable, state: State, ctx: ExpansionContext) -> list[Step]:
        if data:
            return [Done()]
        return [Call(self.child, True)] if self.when(state) else []
