"""Building the manipulation domain from validated scene parameters.

Called by the registrations in :mod:`hcsp.domains.manipulation.registration`; problems are
raised as :class:`~hcsp.core.errors.ParamError` with the key path below the
builder's ``params`` so the user sees e.g. ``domain.params.bodies[2].urdf``.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import replace
from pathlib import Path
from typing import Any

import numpy as np

from hcsp.core.errors import ParamError
from hcsp.core.registry import BuiltDomain
from hcsp.domains.manipulation.assets import REPO_ROOT
from hcsp.domains.manipulation.domain import (
    ManipulationWorld,
    MotionSettings,
    start_state,
)
from hcsp.domains.manipulation.transforms import (  # noqa: F401 (pose_matrix: re-exported)
    matrix_to_pose,
    pose_matrix,
    pose_to_matrix,
    xyzrpy_to_matrix,
)
from hcsp.domains.manipulation.tsr import TSR


def named_arm_configs(robot: Any, name: str) -> list[list[float]]:
    """The arm configurations (rad) of a named goal set of the robot.

    Raises:
        ParamError: at ``goal``, naming the robot's configurations, for an unknown name.
    """
    table = robot.configurations
    if name not in table:
        raise ParamError("goal", f"unknown arm goal {name!r} (the robot {robot.name!r} has: "
                                 f"{', '.join(table)}, or configs)")
    return [list(map(float, q)) for q in table[name]]


def motion_settings(defaults: MotionSettings, params: Mapping[str, Any]) -> MotionSettings:
    """The domain's motion settings with an action's non-null overrides applied."""
    from hcsp.domains.manipulation.motion import check_planner_name

    out = defaults
    if params.get("planner") is not None:
        try:
            out = replace(out, planner=check_planner_name(params["planner"]))
        except ValueError as exc:
            raise ParamError("planner", str(exc)) from None
    if params.get("time_limit") is not None:
        out = replace(out, time_limit_s=float(params["time_limit"]))
    if params.get("simplify") is not None:
        out = replace(out, simplify=bool(params["simplify"]))
    return out


def frame_name(world: ManipulationWorld, name: str, key: str) -> str:
    if name != "world" and name not in world.bodies:
        raise ParamError(key, f"unknown frame {name!r} (known: world, {', '.join(world.bodies)})")
    return name


def check_names(world: ManipulationWorld, args: Mapping[str, Any], prefix: str) -> None:
    """Object, surface, target and container names in ``args`` must name bodies of the
    right kind."""
    movable = world.movable
    static = [n for n in world.bodies if n not in movable]
    for key, value in args.items():
        where = f"{prefix}.{key}" if prefix else key
        if key in ("object", "plate") and value not in movable:
            raise ParamError(where, f"unknown movable object {value!r} "
                                    f"(known: {', '.join(movable) or 'none'})")
        if key == "surface" and value not in static:
            raise ParamError(where, f"unknown static body {value!r} (known: {', '.join(static)})")
        if key == "avoid":
            for body in str(value).split():
                if body not in world.bodies:
                    raise ParamError(where, f"unknown body {body!r} "
                                            f"(known: {', '.join(world.bodies)})")
        if key == "target" and value not in world.bodies:
            raise ParamError(where, f"unknown body {value!r} (known: {', '.join(world.bodies)})")
        if key == "container":
            from hcsp.domains.manipulation.containers import container

            try:
                container(world, value)
            except ValueError as exc:
                raise ParamError(where, str(exc)) from None


def tsr_from(params: Mapping[str, Any], prefix: str) -> TSR:
    try:
        return TSR.from_lists(T0_w=params["T0_w"], Tw_e=params["Tw_e"], Bw=params["Bw"])
    except ValueError as exc:
        raise ParamError(f"{prefix}Bw", str(exc)) from None


def _resolve(ref: str, key: str) -> str:
    """Absolute path of a model reference whose URDF and meshes all exist."""
    from hcsp.domains.manipulation.assets import resolve_urdf, urdf_mesh_files

    try:
        path = resolve_urdf(ref, repo_root=REPO_ROOT)
        urdf_mesh_files(path)
    except (FileNotFoundError, ValueError) as exc:
        raise ParamError(key, str(exc)) from None
    return path


def _body(entry: Mapping[str, Any], key: str, source: str) -> tuple[str, float, Any]:
    """URDF path, pybullet scaling and shape (None for URDF bodies) of a body entry."""
    from hcsp.domains.manipulation.bodies import body_kind, check_urdf_entry, shape_from_entry
    from hcsp.domains.manipulation.body_urdf import write_body_urdf

    kind = body_kind(entry, key)
    if kind == "urdf":
        return _resolve(entry["urdf"], f"{key}.urdf"), check_urdf_entry(entry, key), None
    shape = shape_from_entry(entry, key, kind, source=source)
    try:
        urdf, shape = write_body_urdf(entry["name"], shape)
    except ValueError as exc:
        raise ParamError(f"{key}.mesh", f"cannot read mesh {shape.mesh_ref!r}: {exc}") from None
    return urdf, 1.0, shape


def build_world(params: Mapping[str, Any], *, source: str = "") -> BuiltDomain:
    """The :class:`ManipulationWorld` and start state of a scene's domain parameters
    (``source``: the scene file, which relative mesh paths start from)."""
    from hcsp.domains.manipulation.affordances import affordances_from
    from hcsp.domains.manipulation.kinematics import ArmIK
    from hcsp.domains.manipulation.motion import check_planner_name
    from hcsp.domains.manipulation.robot import load_robot
    from hcsp.domains.manipulation.world import BodySpec, PybulletWorld

    motion = params["motion"]
    try:
        planner = check_planner_name(motion["planner"])
    except ValueError as exc:
        raise ParamError("motion.planner", str(exc)) from None
    settings = MotionSettings(
        planner=planner,
        time_limit_s=motion["time_limit"],
        simplify=motion["simplify"],
        resolution=motion["resolution"],
        max_step=motion["max_step"],
        max_checks=motion["max_checks"],
        range=motion["range"],
    )
    bodies: dict[str, BodySpec] = {}
    for i, entry in enumerate(params["bodies"]):
        name = entry["name"]
        if name in bodies:
            raise ParamError(f"bodies[{i}].name", f"duplicate body name {name!r}")
        if name in ("base", "arm", "gripper", "world"):
            raise ParamError(f"bodies[{i}].name", f"{name!r} is reserved")
        urdf, scale, shape = _body(entry, f"bodies[{i}]", source)
        pose = matrix_to_pose(pose_matrix(entry["pose"], f"bodies[{i}].pose"))
        bodies[name] = BodySpec(name, urdf, tuple(float(v) for v in pose), scale,
                                entry["movable"], shape,
                                affordances_from(entry, f"bodies[{i}]"))
    rp = params["robot"]
    ref, key = ((rp["description"], "robot.description") if rp["description"] is not None
                else (rp["model"], "robot.model"))
    scene_dir = Path(source).resolve().parent if source and Path(source).is_file() else None
    robot = load_robot(ref, key=key, base=rp["base"], scene_dir=scene_dir)
    base = [0.0, 0.0, 0.0] if rp["base"] is None else rp["base"]
    try:
        collision = PybulletWorld(robot, list(bodies.values()), acm_samples=params["acm_samples"],
                                  object_tolerance_m=params["object_contact_tolerance"])
    except FileNotFoundError as exc:
        raise ParamError("bodies", str(exc)) from None
    ik = ArmIK(
        robot.arm_urdf,
        robot.arm_joints,
        robot.hand_link,
        robot.T_hand_tool,
        np.array([robot.joint_limits[j][0] for j in robot.arm_joints]),
        np.array([robot.joint_limits[j][1] for j in robot.arm_joints]),
    )
    if params["workspace"] is None:
        lows, highs = zip(*(collision.body_aabb(n) for n in bodies), strict=True)
        lo, hi = np.min(lows, axis=0), np.max(highs, axis=0)
        workspace = (lo[0] - 1.5, hi[0] + 1.5, lo[1] - 1.5, hi[1] + 1.5)
    else:
        workspace = tuple(params["workspace"])
        if workspace[0] >= workspace[1] or workspace[2] >= workspace[3]:
            raise ParamError("workspace", "expected xmin < xmax and ymin < ymax")
    world = ManipulationWorld(robot, bodies, collision, ik, settings, workspace)  # type: ignore[arg-type]
    world.batch_checks = bool(motion["batch_checks"])
    if not robot.fixed_base:
        world.enclosures = frozenset(
            t.name for t in (world.surface(n) for n in bodies if not bodies[n].movable)
            if abs(base[0] - t.T_world_top[0, 3]) <= t.half_x
            and abs(base[1] - t.T_world_top[1, 3]) <= t.half_y)
    arm = robot.tuck_arm if rp["arm"] is None else rp["arm"]
    gripper = robot.gripper_open if rp["gripper"] is None else rp["gripper"]
    problem = None
    if len(arm) != len(robot.arm_joints):
        problem = ("robot.arm", f"the arm has {len(robot.arm_joints)} joints "
                                f"({', '.join(robot.arm_joints)}), got {len(arm)} values")
    elif robot.gripper_problem(gripper) is not None:
        problem = ("robot.gripper", robot.gripper_problem(gripper))
    if problem is not None:
        world.close()
        raise ParamError(*problem)
    start = start_state(world, base=base, arm=arm, gripper=gripper)
    reason = collision.collision(start)
    if reason is not None:
        world.close()
        raise ParamError("robot", f"the start configuration is in collision: {reason}")
    return BuiltDomain(world, start)
