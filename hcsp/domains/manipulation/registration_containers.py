"""Registrations for putting objects into containers (thesis §6.2, Fig. 6.2).

* the hand sampler ``above_container``, usable in a ``sampled_pose_set``
  action: a held object over a free spot of a container's opening. Like the
  block samplers it registers itself in its module,
  :mod:`hcsp.domains.manipulation.samplers_containers`, which the ``sampled_pose_set``
  builder imports (importing it here would make a cycle: the sampler registry
  imports :mod:`hcsp.core.params`);
* the action type ``drop_into`` (:mod:`hcsp.domains.manipulation.drop_into`), a virtual
  primitive: the held object lands upright on the container's floor straight
  below, or the edge fails with what it would land in.

A container is a static body with the bin model (``assets:bin``, any scale
and yaw; :mod:`hcsp.domains.manipulation.containers`). The pybullet-backed parts are
imported inside the builder, so loading a gate scene never imports them.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from hcsp.core.action import Action
from hcsp.core.registry import BuildContext, ParamSpec, register_action


@register_action(
    "drop_into",
    domain="manipulation",
    primitive=True,
    params=(
        ParamSpec("object", "str", required=True, ref="movable", doc="the held object"),
        ParamSpec("container", "str", required=True, ref="static",
                  doc="a container body (assets:bin)"),
        ParamSpec("margin", "float", default=0.0, minimum=0.0,
                  doc="the object's side must be this far inside the walls (m)"),
        ParamSpec("clearance", "float", default=0.001, minimum=0.0,
                  doc="height of the landed object's bottom above the floor (m)"),
        ParamSpec("max_tilt", "float", default=0.2, minimum=0.0, maximum=3.1416,
                  doc="largest tilt (rad) of the held object from upright"),
    ),
    doc="Virtual: let go of a held object over a container; it lands upright on the "
        "floor below (fails if it would land in something).",
)
def _build_drop_into(ctx: BuildContext, name: str, params: Mapping[str, Any]) -> Action:
    from hcsp.domains.manipulation.build import check_names
    from hcsp.domains.manipulation.drop_into import DropIntoAction

    check_names(ctx.world, {"object": params["object"], "container": params["container"]}, "")
    return DropIntoAction(name, ctx.world, params["object"], params["container"],
                          margin=params["margin"], clearance=params["clearance"],
                          max_tilt=params["max_tilt"])
