"""Registrations of the table-clearing task (thesis §4.3) in the manipulation domain.

* action ``slide``: push a held object (the plate) along its table in a
  straight line until it overhangs an edge (:class:`~hcsp.domains.manipulation.slide.SlideAction`);
* action ``cartesian_move``: the tool by a fixed offset (world or tool frame)
  in a straight line (:class:`~hcsp.domains.manipulation.slide.CartesianMoveAction`), e.g.
  a lift or a retreat;
* predicate ``plate_at_edge``: the movable body named ``plate`` rests upright,
  not held, on a table top that it overhangs by at least
  :data:`~hcsp.domains.manipulation.tabletop.PLATE_EDGE_OVERHANG_M` (0.04 m) with its
  centre still over the top — the goal of the table-clearing repetition;
* pose samplers ``plate_top_contact``, ``plate_edge_grasp`` and
  ``place_clear_of_slide`` (:mod:`hcsp.domains.manipulation.samplers_table`),
  registered in the sampled pose set action's registry by
  :mod:`hcsp.domains.manipulation` itself (so importing this module pulls in no
  backend, and the registry never lacks them).

See ``scenes/table_clearing.yaml`` for the hierarchy they make up.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from hcsp.core.action import Action
from hcsp.core.errors import ParamError
from hcsp.core.predicate import Predicate
from hcsp.core.registry import BuildContext, ParamSpec, register_action, register_predicate

DOMAIN = "manipulation"
#: the name the ``plate_at_edge`` predicate looks for.
PLATE = "plate"

_LINE = (
    ParamSpec("step", "float", default=0.01, minimum=0.0, exclusive_minimum=True,
              doc="largest tool displacement between IK solutions (m)"),
    ParamSpec("max_joint_step", "float", default=0.2, minimum=0.0, exclusive_minimum=True,
              doc="largest joint change between consecutive IK solutions (rad)"),
)


def _line_settings(params: Mapping[str, Any]):
    from hcsp.domains.manipulation.cartesian import LineSettings

    return LineSettings(step_m=params["step"], max_joint_step=params["max_joint_step"])


def _held_object(ctx: BuildContext, params: Mapping[str, Any]) -> str:
    name = params["object"]
    if name not in ctx.world.movable:
        raise ParamError("object", f"unknown movable object {name!r} "
                                   f"(known: {', '.join(ctx.world.movable) or 'none'})")
    return name


@register_action(
    "slide",
    domain=DOMAIN,
    primitive=True,
    params=(
        ParamSpec("object", "str", required=True, ref="movable",
                  doc="the held object (a plate) to slide"),
        ParamSpec("edge", "choice", choices=("+x", "-x", "+y", "-y"), default="+x",
                  doc="the edge of its table to slide it to (outward normal, table frame)"),
        ParamSpec("overhang_min", "float", default=0.06, minimum=0.0,
                  doc="least final overhang beyond the edge (m)"),
        ParamSpec("overhang_max", "float", default=0.08, minimum=0.0,
                  doc="largest final overhang beyond the edge (m)"),
        ParamSpec("lateral", "float", default=0.0, minimum=0.0,
                  doc="shift the end along the edge by up to this much either way (m)"),
        *_LINE,
    ),
    doc="§4.3: slide a held plate along its table top (straight, level, upright) until it "
        "overhangs an edge; objects in the way fail the edge.",
)
def _build_slide(ctx: BuildContext, name: str, params: Mapping[str, Any]) -> Action:
    from hcsp.domains.manipulation.slide import SlideAction

    obj = _held_object(ctx, params)
    try:
        return SlideAction(name, ctx.world, obj, edge=params["edge"],
                           overhang_min=params["overhang_min"],
                           overhang_max=params["overhang_max"], lateral=params["lateral"],
                           settings=_line_settings(params))
    except ValueError as exc:
        raise ParamError("overhang_max", str(exc)) from None


@register_action(
    "cartesian_move",
    domain=DOMAIN,
    primitive=True,
    params=(
        ParamSpec("offset", "vector", length=3, required=True,
                  doc="the tool's displacement (m) in `frame`"),
        ParamSpec("frame", "choice", choices=("world", "tool"), default="world",
                  doc="`world`, or `tool`: the tool's frame where the move starts "
                      "(z points out of the hand)"),
        *_LINE,
    ),
    doc="Move the tool in a straight line by an offset without turning (a lift, a retreat).",
)
def _build_cartesian_move(ctx: BuildContext, name: str, params: Mapping[str, Any]) -> Action:
    from hcsp.domains.manipulation.slide import CartesianMoveAction

    return CartesianMoveAction(name, ctx.world, params["offset"], frame=params["frame"],
                               settings=_line_settings(params))


@register_predicate(
    "plate_at_edge",
    domain=DOMAIN,
    doc="The body `plate` rests upright, not held, overhanging its table's edge by 0.04 m "
        "or more (its centre still over the table).",
)
def _plate_at_edge(ctx: BuildContext) -> Predicate:
    from hcsp.domains.manipulation.tabletop import PLATE_EDGE_OVERHANG_M, edge_status

    world = ctx.world
    if PLATE not in world.movable:
        raise ValueError(f"the scene has no movable body named {PLATE!r} "
                         f"(movable: {', '.join(world.movable) or 'none'})")
    return Predicate("plate_at_edge",
                     lambda s: edge_status(world, s, PLATE).at_edge(PLATE_EDGE_OVERHANG_M))
