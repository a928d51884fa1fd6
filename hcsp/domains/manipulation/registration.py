"""Registrations of the manipulation domain (§3.2, §4.1): world, actions, samplers.

Heavy backends (pybullet, OMPL) are imported inside the builders, so loading
a gate scene never imports them. Everything a file names is looked up here or
in :data:`hcsp.domains.manipulation.samplers.SAMPLERS`.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from hcsp.core.action import Action
from hcsp.core.errors import ParamError, SceneError
from hcsp.core.registry import (
    BuildContext,
    BuiltDomain,
    ParamSpec,
    register_action,
    register_domain,
)
from hcsp.domains.manipulation.affordances import AFFORDANCE_FIELDS
from hcsp.domains.manipulation.robot_fields import DESCRIPTION_FIELDS

DOMAIN = "manipulation"

_POSITIVE = {"minimum": 0.0, "exclusive_minimum": True}
_BODY_FIELDS = (
    ParamSpec("name", "str", required=True, doc="unique body name"),
    ParamSpec(
        "urdf",
        "str",
        default=None,
        nullable=True,
        doc="pybullet_data:<path>, assets:<object> or a repo-relative path (a body gives "
            "exactly one of urdf, box, cylinder, sphere, mesh)",
    ),
    ParamSpec("box", "vector", length=3, default=None, nullable=True, **_POSITIVE,
              doc="a box primitive: full sizes x y z (m); origin at its bottom centre"),
    ParamSpec("cylinder", "record", default=None, nullable=True,
              fields=(ParamSpec("radius", "float", required=True, **_POSITIVE, doc="m"),
                      ParamSpec("length", "float", required=True, **_POSITIVE,
                                doc="along z (m)")),
              doc="a cylinder primitive, axis along z; origin at the centre of its bottom face"),
    ParamSpec("sphere", "record", default=None, nullable=True,
              fields=(ParamSpec("radius", "float", required=True, **_POSITIVE, doc="m"),),
              doc="a sphere primitive; origin at its lowest point"),
    ParamSpec("mesh", "str", default=None, nullable=True,
              doc="a mesh file (.obj, .stl, .dae) relative to the scene file's folder or the "
                  "repository, absolute, pybullet_data:<path> or assets:<object>; origin: the "
                  "mesh's own frame (after scale)"),
    ParamSpec("collision", "choice", choices=("hull", "decomposition", "fine_decomposition",
                                              "mesh"), default=None,
              nullable=True,
              doc="a mesh's collision shape: its convex hull, a V-HACD convex decomposition "
                  "(fine_decomposition: 10x the voxels, for tight fits), "
                  "or the triangles as they are (static bodies only); null: mesh when "
                  "static, hull when movable"),
    ParamSpec("color", "vector", length=4, default=None, nullable=True, minimum=0.0,
              maximum=1.0,
              doc="r g b a (0..1) of a primitive or mesh; null: grey for primitives, the "
                  "file's materials for meshes"),
    ParamSpec("mass", "float", default=None, nullable=True, minimum=0.0,
              doc="kg of a primitive or mesh; null: 1000 kg/m³ times its volume when "
                  "movable, 0 when static"),
    ParamSpec(
        "pose", "vector", required=True, doc="x y z roll pitch yaw, or x y z qx qy qz qw"
    ),
    ParamSpec("scale", "vector", length=3, scalar=True, default=1.0, **_POSITIVE,
              doc="URDF: one number (pybullet globalScaling); mesh: one number or x y z "
                  "factors; primitives: 1"),
    ParamSpec("movable", "bool", default=False, doc="can be grasped (a part of the state)"),
    *AFFORDANCE_FIELDS,
)
_ROBOT_FIELDS = (
    ParamSpec("model", "str", default="panda",
              doc="a built-in robot (assets/robots/<name>.yaml: panda, xarm6, kuka_iiwa, "
                  "kuka_iiwa_slim) or a robot description .yaml file; ignored when "
                  "`description` is given"),
    ParamSpec("description", "record", default=None, nullable=True, fields=DESCRIPTION_FIELDS,
              doc="the robot described inline: its URDF, and an SRDF or the same facts"),
    ParamSpec("base", "vector", default=None, nullable=True,
              doc="a planar base's start x y theta (m, rad; null: 0 0 0); a fixed base's "
                  "place: x y theta on the floor or x y z roll pitch yaw (null: the "
                  "description's pose)"),
    ParamSpec("arm", "vector", default=None, nullable=True,
              doc="arm joints (rad); null: the robot's tuck configuration"),
    ParamSpec("gripper", "float", default=None, nullable=True,
              doc="the gripper drive's value (the Panda: each finger's opening, m); "
                  "null: open"),
)
_MOTION_FIELDS = (
    ParamSpec("planner", "str", default="rrtconnect", ref="planner", doc="OMPL geometric planner"),
    ParamSpec("time_limit", "float", default=5.0, minimum=0.0, exclusive_minimum=True,
              doc="seconds per planner call (a safety net; max_checks decides first)"),
    ParamSpec("max_checks", "int", default=20000, minimum=1, nullable=True,
              doc="validity checks per planner call: a machine-independent budget"),
    ParamSpec("range", "float", default=0.5, minimum=0.0, exclusive_minimum=True,
              nullable=True,
              doc="longest motion RRT-Connect adds at once (rad or m; null: OMPL's, "
                  "a fifth of the space's extent)"),
    ParamSpec("simplify", "bool", default=True, doc="shorten paths after planning"),
    ParamSpec("resolution", "float", default=0.02, minimum=0.0, exclusive_minimum=True,
              doc="edge collision-check step (rad or m)"),
    ParamSpec("max_step", "float", default=0.05, minimum=0.0, exclusive_minimum=True,
              doc="largest joint change between trajectory waypoints (rad or m)"),
    ParamSpec("batch_checks", "bool", default=False,
              doc="check each edge's configurations in one batch with a conservative sphere "
                  "broad phase first (pybullet decides the rest; the same trees; not yet "
                  "faster, see docs/experiments/pick-and-place.md)"),
)


def _motion_defaults() -> dict[str, Any]:
    return {f.name: f.default for f in _MOTION_FIELDS}


def _load_predicates() -> None:
    """On, NextTo, RobotIsGrasping, Graspable (they import the pybullet world)."""
    from hcsp.domains.manipulation import predicates  # noqa: F401 (registers them)


@register_domain(
    DOMAIN,
    params=(
        ParamSpec("robot", "record", fields=_ROBOT_FIELDS, default={},
                  doc="the robot (any URDF + SRDF) and its start configuration"),
        ParamSpec("bodies", "records", fields=_BODY_FIELDS, required=True, minimum=1,
                  doc="static bodies and movable objects"),
        ParamSpec("workspace", "vector", length=4, default=None, nullable=True,
                  doc="xmin xmax ymin ymax the base may drive in; null: around the bodies"),
        ParamSpec("motion", "record", fields=_MOTION_FIELDS, default={},
                  doc="default motion planning settings"),
        ParamSpec("object_contact_tolerance", "float", default=0.001, minimum=0.0,
                  doc="contacts with a movable object shallower than this are not collisions "
                      "(m; others: 1 mm); raise it for convex decompositions that bulge "
                      "(imported benchmark meshes: 0.003)"),
        ParamSpec("acm_samples", "int", default=1000, minimum=10,
                  doc="configurations sampled for the allowed-collision set"),
    ),
    doc="§4.1: a robot (a mobile Panda by default) among tables and objects, pybullet "
        "collisions, OMPL motions.",
    load_predicates=_load_predicates,
    wants_source=True,
)
def _build_manipulation(params: Mapping[str, Any], *, source: str = "") -> BuiltDomain:
    from hcsp.domains.manipulation.build import build_world

    return build_world(params, source=source)


# -- motion overrides shared by the planned actions ----------------------------------

_OVERRIDES = (
    ParamSpec("planner", "str", default=None, nullable=True, ref="planner",
              doc="OMPL planner for this action's edges (null: the domain's)"),
    ParamSpec("time_limit", "float", default=None, nullable=True, minimum=0.0,
              exclusive_minimum=True, doc="seconds per planner call (null: the domain's)"),
    ParamSpec("simplify", "bool", default=None, nullable=True,
              doc="shorten paths (null: the domain's)"),
)


def _settings(ctx: BuildContext, params: Mapping[str, Any]):
    from hcsp.domains.manipulation.build import motion_settings

    return motion_settings(ctx.world.motion, params)


@register_action(
    "plan_configuration",
    domain=DOMAIN,
    primitive=True,
    params=(
        ParamSpec("group", "choice", choices=("arm", "base"), required=True),
        ParamSpec("goal", "str", default="configs", ref="configuration",
                  doc="a named configuration set of the robot (the Panda: tuck, ready, carry, "
                      "carry_side, carry_top), or `configs`"),
        ParamSpec("configs", "vectors", default=None, nullable=True, minimum=1,
                  doc="the goal set when goal is `configs` (one list per configuration)"),
        ParamSpec("jitter", "float", default=0.0, minimum=0.0,
                  doc="perturb the chosen goal by up to this much per joint"),
        *_OVERRIDES,
    ),
    doc="§3.2.1: plan a group (arm or base) to one of a set of configurations.",
)
def _build_plan_configuration(ctx: BuildContext, name: str, params: Mapping[str, Any]) -> Action:
    from hcsp.domains.manipulation.actions import ConfigurationPlanningAction

    robot = ctx.world.robot
    if params["goal"] == "configs":
        if not params["configs"]:
            raise ParamError("configs", "give the goal configurations (or a named goal)")
        goals = params["configs"]
    else:
        if params["group"] != "arm":
            raise ParamError("goal", f"named goal {params['goal']!r} is an arm configuration")
        from hcsp.domains.manipulation.build import named_arm_configs

        goals = named_arm_configs(robot, params["goal"])
    if params["group"] == "base" and robot.fixed_base:
        raise ParamError("group", f"the robot {robot.name!r} has a fixed base: no base group")
    dof = len(ctx.world.space(params["group"]).names)
    for i, g in enumerate(goals):
        if len(g) != dof:
            raise ParamError(f"configs[{i}]", f"group {params['group']} has {dof} joints, "
                                               f"got {len(g)} values")
    return ConfigurationPlanningAction(
        name, ctx.world, params["group"], goals, _settings(ctx, params), jitter=params["jitter"]
    )


@register_action(
    "pose",
    domain=DOMAIN,
    primitive=True,
    params=(
        ParamSpec("pose", "vector", required=True,
                  doc="tool pose in `frame`: x y z roll pitch yaw, or x y z qx qy qz qw"),
        ParamSpec("frame", "str", default="world", ref="frame", doc="`world` or a body name"),
        *_OVERRIDES,
    ),
    doc="§3.2.2: move the arm so the tool reaches a pose (IK, then a planned edge).",
)
def _build_pose(ctx: BuildContext, name: str, params: Mapping[str, Any]) -> Action:
    from hcsp.domains.manipulation.actions import PoseAction
    from hcsp.domains.manipulation.build import frame_name, pose_matrix

    return PoseAction(
        name,
        ctx.world,
        pose_matrix(params["pose"], "pose"),
        _settings(ctx, params),
        frame=frame_name(ctx.world, params["frame"], "frame"),
    )


@register_action(
    "sampled_pose_set",
    domain=DOMAIN,
    primitive=True,
    params=(
        ParamSpec("sampler", "str", required=True, ref="sampler",
                  doc="a registered pose sampler (the scene-file reference lists them all)"),
        ParamSpec("args", "mapping", default={}, ref="args:sampler",
                  doc="the sampler's parameters"),
        *_OVERRIDES,
    ),
    doc="§3.2.3: move to a pose drawn from a named sampler (arm via IK, or the base).",
)
def _build_sampled_pose_set(ctx: BuildContext, name: str, params: Mapping[str, Any]) -> Action:
    from hcsp.domains.manipulation import (  # noqa: F401 (they register their samplers)
        samplers_affordances,
        samplers_blocks,
        samplers_containers,
    )
    from hcsp.domains.manipulation.actions import SampledPoseSetAction
    from hcsp.domains.manipulation.build import check_names
    from hcsp.domains.manipulation.samplers import SAMPLERS

    sname = params["sampler"]
    if sname not in SAMPLERS:
        raise ParamError("sampler", f"unknown pose sampler {sname!r} "
                                    f"(known: {', '.join(sorted(SAMPLERS))})")
    stype = SAMPLERS[sname]
    if stype.kind == "base" and ctx.world.robot.fixed_base:
        raise ParamError("sampler", f"{sname!r} samples base poses, but the robot "
                                    f"{ctx.world.robot.name!r} has a fixed base")
    try:
        assert ctx.check_params is not None, "built outside a scene loader"
        args = ctx.check_params(stype.params, params["args"], "args", f"sampler {sname!r}")
    except SceneError as exc:
        raise ParamError(exc.key_path, exc.message) from None
    check_names(ctx.world, args, "args")
    return SampledPoseSetAction(name, ctx.world, stype, args, _settings(ctx, params))


_TSR_FIELDS = (
    ParamSpec("T0_w", "vector", length=6, default=[0, 0, 0, 0, 0, 0],
              doc="the region's frame in `frame`: x y z roll pitch yaw"),
    ParamSpec("Tw_e", "vector", length=6, default=[0, 0, 0, 0, 0, 0],
              doc="the tool's offset in the region's frame"),
    ParamSpec("Bw", "vectors", length=2, required=True, minimum=6, maximum=6,
              doc="6 [min, max] bounds: x y z (m), roll pitch yaw (rad)"),
)


@register_action(
    "tsr",
    domain=DOMAIN,
    primitive=True,
    params=(
        *_TSR_FIELDS,
        ParamSpec("frame", "str", default="world", ref="frame",
                  doc="`world` or the body T0_w is relative to"),
        ParamSpec("path_tsr", "record", fields=_TSR_FIELDS, default=None, nullable=True,
                  doc="a region (world frame) the tool must stay in along the edge"),
        ParamSpec("tolerance", "float", default=1e-3, minimum=0.0, exclusive_minimum=True,
                  doc="allowed distance outside the path region"),
        *_OVERRIDES,
    ),
    doc="§3.2.4: move the tool into a Task Space Region, optionally constrained on the way.",
)
def _build_tsr(ctx: BuildContext, name: str, params: Mapping[str, Any]) -> Action:
    from hcsp.domains.manipulation.actions import TSRAction
    from hcsp.domains.manipulation.build import frame_name, tsr_from

    path = params["path_tsr"]
    return TSRAction(
        name,
        ctx.world,
        tsr_from(params, ""),
        _settings(ctx, params),
        frame=frame_name(ctx.world, params["frame"], "frame"),
        path_tsr=None if path is None else tsr_from(path, "path_tsr."),
        tolerance=params["tolerance"],
    )


@register_action(
    "hand",
    domain=DOMAIN,
    primitive=True,
    params=(
        ParamSpec("opening", "float", required=True,
                  doc="the gripper drive's target value, within the robot's open and closed "
                      "values (the Panda: each finger's opening, m; 0.04 is fully open)"),
        ParamSpec("onto", "str", default=None, nullable=True, ref="movable",
                  doc="close towards the opening but stop just before the fingers touch this "
                      "object (null: go all the way)"),
    ),
    doc="§3.2.5: move the gripper to an opening.",
)
def _build_hand(ctx: BuildContext, name: str, params: Mapping[str, Any]) -> Action:
    from hcsp.domains.manipulation.actions import HandMovementAction

    problem = ctx.world.robot.gripper_problem(params["opening"])
    if problem is not None:
        raise ParamError("opening", problem)
    if params["onto"] is not None and params["onto"] not in ctx.world.movable:
        raise ParamError("onto", f"{params['onto']!r} is no movable object of the scene")
    return HandMovementAction(name, ctx.world, params["opening"], onto=params["onto"])


_OBJ = ParamSpec("object", "str", required=True, ref="movable", doc="a movable object")


@register_action(
    "grasp",
    domain=DOMAIN,
    primitive=True,
    params=(
        _OBJ,
        ParamSpec("max_distance", "float", default=0.05, minimum=0.0,
                  doc="the tool must be this close to the object's axis (m)"),
    ),
    doc="Virtual: mark the object held, attached at its current pose relative to the tool.",
)
def _build_grasp(ctx: BuildContext, name: str, params: Mapping[str, Any]) -> Action:
    from hcsp.domains.manipulation.actions import GraspAction
    from hcsp.domains.manipulation.build import check_names

    check_names(ctx.world, params, "")
    return GraspAction(name, ctx.world, params["object"], max_distance=params["max_distance"])


@register_action(
    "release",
    domain=DOMAIN,
    primitive=True,
    params=(_OBJ,),
    doc="Virtual: mark the object not held, resting where the hand left it.",
)
def _build_release(ctx: BuildContext, name: str, params: Mapping[str, Any]) -> Action:
    from hcsp.domains.manipulation.actions import ReleaseAction
    from hcsp.domains.manipulation.build import check_names

    check_names(ctx.world, params, "")
    return ReleaseAction(name, ctx.world, params["object"])
