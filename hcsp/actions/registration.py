"""The general actions' scene types: Sequence, Parallel, Repetition, Checkpoint (§3.1)
and Automata (§3.3.2), usable in every domain.

Importing :mod:`hcsp.scene` imports this module, so these names are always
known. Domains register theirs the same way (see :mod:`hcsp.core.registry`).
"""

from __future__ import annotations

import re
from collections.abc import Mapping
from typing import Any

from hcsp.actions.automata import AutomataAction, Transition
from hcsp.actions.general import (
    CheckpointAction,
    GuardAction,
    ParallelAction,
    RepetitionAction,
    SequenceAction,
)
from hcsp.core.action import Action
from hcsp.core.errors import ParamError
from hcsp.core.predicate import Predicate
from hcsp.core.registry import (
    PREDICATES,
    BuildContext,
    ParamSpec,
    geometric_predicate,
    register_action,
)

# -- general actions (any domain) --------------------------------------------


@register_action(
    "sequence",
    params=(
        ParamSpec("children", "actions", required=True, minimum=1, doc="run these in order"),
    ),
    doc="§3.1.1: subactions in a fixed order.",
)
def _build_sequence(ctx: BuildContext, name: str, params: Mapping[str, Any]) -> Action:
    return SequenceAction(name, params["children"])


@register_action(
    "parallel",
    params=(
        ParamSpec(
            "children", "actions", required=True, minimum=1, doc="alternatives; one must succeed"
        ),
        ParamSpec(
            "weights", "vector", default=None, nullable=True,
            doc="relative chance of each child when a node is grown (null: equal)",
        ),
    ),
    doc="§3.1.2: alternative subactions, only one of which must be performed.",
)
def _build_parallel(ctx: BuildContext, name: str, params: Mapping[str, Any]) -> Action:
    weights = params["weights"]
    if weights is not None:
        if len(weights) != len(params["children"]):
            raise ParamError("weights", f"expected {len(params['children'])} weights (one per "
                                        f"child), got {len(weights)}")
        if not all(w > 0 for w in weights):
            raise ParamError("weights", f"weights must be > 0, got {weights}")
    return ParallelAction(name, params["children"], weights=weights)


@register_action(
    "repetition",
    params=(
        ParamSpec("child", "action", required=True, doc="the action to repeat"),
        ParamSpec("until", "predicate", required=True, doc="stop once this holds"),
        ParamSpec(
            "max_repeats", "int", default=1000, minimum=1, doc="give up after this many repeats"
        ),
    ),
    doc="§3.1.3: invoke the child until the goal predicate holds.",
)
def _build_repetition(ctx: BuildContext, name: str, params: Mapping[str, Any]) -> Action:
    return RepetitionAction(
        name, params["child"], params["until"], max_repeats=params["max_repeats"]
    )


@register_action(
    "checkpoint",
    params=(ParamSpec("child", "action", required=True, doc="the action to lock in once done"),),
    doc="§3.1.4: once the child reaches its goal set, lock that portion of the plan.",
)
def _build_checkpoint(ctx: BuildContext, name: str, params: Mapping[str, Any]) -> Action:
    return CheckpointAction(name, params["child"])


@register_action(
    "guard",
    params=(
        ParamSpec("child", "action", required=True, doc="the action offered where `when` holds"),
        ParamSpec("when", "str", required=True,
                  doc="a registered predicate, a geometric atom such as 'NextTo(cup, bowl)', "
                      "'not ...', or such terms joined by 'and' / 'or' (and binds tighter); "
                      "tested in the state the guard is entered in"),
    ),
    doc="the child, offered only from states where a predicate holds (elsewhere a dead end)",
)
def _build_guard(ctx: BuildContext, name: str, params: Mapping[str, Any]) -> Action:
    return GuardAction(name, params["child"], _when(ctx, params["when"], "when"))


_ATOM = re.compile(r"^\s*(\w+)\s*\(([^()]*)\)\s*$")


def _atom_test(ctx: BuildContext, text: str, key: str) -> Predicate:
    """A geometric atom such as ``On(glass, table_2)`` as a predicate on states."""
    m = _ATOM.match(text)
    assert m is not None
    name, args = m.group(1), tuple(a.strip() for a in m.group(2).split(",") if a.strip())
    try:
        pred = geometric_predicate(ctx.domain, name)
    except KeyError as exc:
        raise ParamError(key, str(exc.args[0]).replace("PDDL predicate", "predicate")) from None
    if pred.arity != len(args):
        raise ParamError(key, f"{pred.name} takes {pred.arity} argument(s), got {len(args)}")
    bodies = getattr(ctx.world, "bodies", {})
    for a in args:
        if a not in bodies:
            raise ParamError(key, f"unknown body {a!r} in {text.strip()!r} "
                                  f"(bodies: {', '.join(bodies) or 'none'})")
    world, fn = ctx.world, pred.fn
    return Predicate(f"{pred.name}({','.join(args)})", lambda state: fn(world, state, *args))


def _when(ctx: BuildContext, text: str, key: str) -> Predicate:
    """A transition rule's or guard's condition: ``always``, a registered predicate, a
    geometric atom (``On(glass, table_2)``), ``not`` one of the last two, or such terms
    joined by ``and`` / ``or`` (``and`` binds tighter; no parentheses)."""
    terms = [re.split(r"\s+and\s+", a) for a in re.split(r"\s+or\s+", text.strip())]
    if len(terms) == 1 and len(terms[0]) == 1:
        return _term(ctx, text, key)
    ors = [[_term(ctx, t, key) for t in ands] for ands in terms]
    name = " or ".join(" and ".join(t.name for t in ands) for ands in ors)
    return Predicate(name, lambda state: any(all(t(state) for t in ands) for ands in ors))


def _term(ctx: BuildContext, text: str, key: str) -> Predicate:
    """One term of a condition (:func:`_when`): ``always``, a predicate, an atom, or
    ``not`` one of the last two."""
    body = text.strip()
    negate = body.startswith("not ")
    if negate:
        body = body[4:].strip()
    if _ATOM.match(body):
        test = _atom_test(ctx, body, key)
        if negate:
            return Predicate(f"not {test.name}", lambda state: not test(state))
        return test
    words = body.split()
    name = words[0] if len(words) == 1 else ""
    if not name:
        raise ParamError(key, f"expected 'always', a predicate, an atom like 'On(a, b)', "
                              f"'not ...', or terms joined by 'and' / 'or', got {text!r}")
    if name == "always" and not negate:
        return Predicate("always", lambda state: True)
    if name not in PREDICATES:
        raise ParamError(key, PREDICATES.unknown_message(name) + " (or 'always')")
    owner = PREDICATES.get(name).domain
    if owner is not None and owner != ctx.domain:
        raise ParamError(key, f"predicate {name!r} belongs to domain {owner!r}, not {ctx.domain!r}")
    test = PREDICATES.get(name).build(ctx)
    if negate:
        return Predicate(f"not {name}", lambda state: not test(state))
    return test


@register_action(
    "automata",
    params=(
        ParamSpec("children", "actions", required=True, minimum=1,
                  doc="the nodes: each child's name is its node name"),
        ParamSpec(
            "transitions", "records", required=True, minimum=1,
            doc="rules in order: a configuration produced by `from` goes to `to` when `when` "
                "holds (`from: start` for entering ones, `to: goal` to leave)",
            fields=(
                ParamSpec("from", "str", required=True, doc="a node name, or start"),
                ParamSpec("to", "str", required=True, doc="a node name, or goal"),
                ParamSpec("when", "str", default="always",
                          doc="always, a registered predicate, a geometric atom such as "
                              "'On(glass, table_2)', 'not ...', or such terms joined by "
                              "'and' / 'or' (and binds tighter)"),
            ),
        ),
        ParamSpec("max_rounds", "int", default=100, minimum=1,
                  doc="give up after this many node runs"),
    ),
    doc="§3.3.2: subactions as automaton nodes; transition rules route configurations.",
)
def _build_automata(ctx: BuildContext, name: str, params: Mapping[str, Any]) -> Action:
    nodes = {child.name: child for child in params["children"]}
    rules = [
        Transition(t["from"], t["to"], _when(ctx, t["when"], f"transitions[{i}].when"))
        for i, t in enumerate(params["transitions"])
    ]
    try:
        return AutomataAction(name, nodes, rules, max_rounds=params["max_rounds"])
    except ValueError as exc:
        raise ParamError("transitions", str(exc).split(": ", 1)[-1]) from None
