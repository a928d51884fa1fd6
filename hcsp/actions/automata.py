"""The automata action of thesis §3.3.2 (Fig. 3.9).

An automaton's nodes are subactions; a configuration enters the start node,
and each configuration a node's subaction produces is passed on by the
transition rules — predicates on the state — to other nodes or to the
automaton's goal set ``C_g``.

The thesis builds it from the general actions: "a repetition action
containing a parallel action", the parallel's subactions being the nodes.
:class:`AutomataAction` is exactly that loop made explicit: every round is a
Parallel over the nodes the rules allow from where the configuration is (only
those branches are offered), and the rounds repeat — feeding each produced
configuration back, as the Repetition does (§3.1.3) — until a rule sends it
to the goal. Where the configuration is in the automaton travels with it in
the program counter, so two start configurations can take different paths
through the same automaton (Fig. 3.9).

Program counter: ``(node, rounds)`` — the node whose subaction just ran
(:data:`START` before the first) and how many rounds have run.
"""

from __future__ import annotations

from collections.abc import Hashable, Mapping, Sequence
from dataclasses import dataclass

from hcsp.core.action import Action, Call, Done, ExpansionContext, MetaAction, Step
from hcsp.core.predicate import Predicate
from hcsp.core.state import State

#: the pseudo node a configuration is at when it enters the automaton.
START = "start"
#: the pseudo node of the automaton's goal set.
GOAL = "goal"


@dataclass(frozen=True)
class Transition:
    """A rule: a configuration produced by ``source`` goes to ``target`` when ``when`` holds.

    ``source`` may be :data:`START` (rules for entering configurations);
    ``target`` may be :data:`GOAL`.
    """

    source: str
    target: str
    when: Predicate


class AutomataAction(MetaAction):
    """§3.3.2: subactions as automaton nodes, routed by transition rules.

    Args:
        name: the action's name.
        nodes: node name -> subaction (the Parallel's branches).
        transitions: the rules, tried in order; every rule that holds is an
            alternative (a Parallel), so a configuration may go to several nodes.
        max_rounds: give up (a dead end) after this many node runs.

    Raises:
        ValueError: a rule names an unknown node, a node is unreachable, or
            no rule leads to the goal.
    """

    type_name = "automata"

    def __init__(self, name: str, nodes: Mapping[str, Action], transitions: Sequence[Transition],
                 *, max_rounds: int = 100) -> None:
        super().__init__(name)
        if not nodes:
            raise ValueError(f"automata {name!r} needs at least one node")
        if max_rounds < 1:
            raise ValueError(f"automata {name!r}: max_rounds must be >= 1")
        for reserved in (START, GOAL):
            if reserved in nodes:
                raise ValueError(f"automata {name!r}: {reserved!r} is reserved, not a node name")
        self.nodes = dict(nodes)
        self.transitions = tuple(transitions)
        self.max_rounds = int(max_rounds)
        for k, t in enumerate(self.transitions):
            if t.source != START and t.source not in self.nodes:
                raise ValueError(f"automata {name!r}: transition {k} leaves unknown node "
                                 f"{t.source!r} (nodes: {', '.join(self.nodes)})")
            if t.target != GOAL and t.target not in self.nodes:
                raise ValueError(f"automata {name!r}: transition {k} enters unknown node "
                                 f"{t.target!r} (nodes: {', '.join(self.nodes)})")
        if not any(t.source == START for t in self.transitions):
            raise ValueError(f"automata {name!r}: no transition from {START!r}")
        if not any(t.target == GOAL for t in self.transitions):
            raise ValueError(f"automata {name!r}: no transition reaches {GOAL!r}")
        reached, frontier = set(), [START]
        while frontier:
            here = frontier.pop()
            for t in self.transitions:
                if t.source == here and t.target not in reached and t.target != GOAL:
                    reached.add(t.target)
                    frontier.append(t.target)
        unreachable = [n for n in self.nodes if n not in reached]
        if unreachable:
            raise ValueError(f"automata {name!r}: node(s) {', '.join(unreachable)} cannot be "
                             f"reached from {START!r}")

    def children(self) -> tuple[Action, ...]:
        return tuple(self.nodes.values())

    def routes(self, source: str, state: State) -> list[str]:
        """Where a configuration produced by ``source`` may go (nodes or :data:`GOAL`), in
        rule order, without repeats."""
        out: list[str] = []
        for t in self.transitions:
            if t.source == source and t.target not in out and t.when(state):
                out.append(t.target)
        return out

    def begin(self, state: State, ctx: ExpansionContext) -> Hashable:
        return (START, 0)

    def advance(self, data: Hashable, state: State, ctx: ExpansionContext) -> list[Step]:
        here, rounds = data  # type: ignore[misc]
        steps: list[Step] = []
        for target in self.routes(here, state):
            if target == GOAL:
                steps.append(Done())
            elif rounds < self.max_rounds:
                steps.append(Call(self.nodes[target], (target, rounds + 1)))
        return steps
