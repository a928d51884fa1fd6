"""The built-in registrations: the general actions of §3.1 and the gate domain (§5.3).

Importing :mod:`hcsp.scene` imports this module, so these names are always
known. Other domains register theirs the same way (see
:mod:`hcsp.scene.registry`).
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np

from hcsp.actions.general import (
    CheckpointAction,
    ParallelAction,
    Predicate,
    RepetitionAction,
    SequenceAction,
)
from hcsp.core.action import Action
from hcsp.domains import gates
from hcsp.scene.errors import ParamError
from hcsp.scene.registry import (
    BuildContext,
    BuiltDomain,
    ParamSpec,
    register_action,
    register_domain,
    register_predicate,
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


# -- the gate domain ------------------------------------------------------------


@register_domain(
    "gates",
    params=(
        ParamSpec("walls", "int", required=True, minimum=1, doc="number of walls to cross"),
        ParamSpec("world_seed", "int", default=0, minimum=0, doc="seed the walls are drawn with"),
        ParamSpec(
            "c",
            "float",
            default=gates.DEFAULT_C,
            minimum=0.0,
            exclusive_minimum=True,
            doc="half-width of a move's sampling interval (wall units)",
        ),
        ParamSpec("gates_per_wall", "int", default=3, minimum=1, doc="openings per wall"),
        ParamSpec(
            "gate_fraction",
            "float",
            default=0.2,
            minimum=0.0,
            exclusive_minimum=True,
            maximum=1.0,
            doc="fraction of each wall that is open",
        ),
    ),
    doc="§5.3: cross walls through unseen gates (Fig. 5.2).",
)
def _build_gates(params: Mapping[str, Any]) -> BuiltDomain:
    world = gates.generate_gate_world(
        params["walls"],
        np.random.default_rng(params["world_seed"]),
        c=params["c"],
        n_gates=params["gates_per_wall"],
        gate_fraction=params["gate_fraction"],
    )
    return BuiltDomain(world, gates.start_state())


@register_action(
    "gate_move",
    domain="gates",
    primitive=True,
    doc="One transition to the next wall: sample p', valid if it lands in an opening.",
)
def _build_gate_move(ctx: BuildContext, name: str, params: Mapping[str, Any]) -> Action:
    return gates.GateMove(name, ctx.world)


@register_predicate(
    "passed_all_walls", domain="gates", doc="The point has crossed the last wall."
)
def _passed_all_walls(ctx: BuildContext) -> Predicate:
    return gates.passed_all(ctx.world)
