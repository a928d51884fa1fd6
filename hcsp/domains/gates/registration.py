"""The gate domain's scene types (thesis §5.3): the ``gates`` domain, the ``gate_move``
primitive and the ``passed_all_walls`` predicate."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np

from hcsp.core.action import Action
from hcsp.core.predicate import Predicate
from hcsp.core.registry import (
    BuildContext,
    BuiltDomain,
    ParamSpec,
    register_action,
    register_domain,
    register_predicate,
)
from hcsp.domains.gates import world as gates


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
