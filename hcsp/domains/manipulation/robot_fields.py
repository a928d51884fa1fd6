"""The fields of a robot description (:mod:`.robot_description`), as parameter specs.

Kept apart so the domain's registration (and the scene reference generated from
it) can name them without importing the backends.
"""

from __future__ import annotations

from hcsp.core.params import ParamSpec

_ZERO6 = [0.0] * 6
DESCRIPTION_FIELDS: tuple[ParamSpec, ...] = (
    ParamSpec("urdf", "str", required=True, doc="the robot's URDF: pybullet_data:<path>, absolute, "
              "or relative to the description's file"),
    ParamSpec("srdf", "str", default=None, nullable=True,
              doc="MoveIt SRDF: arm group, end effector, group states, disabled collisions"),
    ParamSpec("name", "str", default=None, nullable=True,
              doc="name of the composed model (null: the URDF's robot name)"),
    ParamSpec("base", "record", default={}, doc="how the robot stands", fields=(
        ParamSpec("type", "choice", choices=("planar", "fixed"), default="fixed",
                  doc="fixed at `pose`, or planar: x, y, theta joints around the arm's root"),
        ParamSpec("pose", "vector", length=6, default=_ZERO6,
                  doc="fixed: the URDF root's pose in the world (x y z roll pitch yaw)"),
        ParamSpec("mount", "vector", length=6, default=_ZERO6,
                  doc="planar: the URDF root's pose in the base link (x y z roll pitch yaw)"),
        ParamSpec("box", "vector", length=3, default=None, nullable=True,
                  doc="planar: the base's body, a box (m) standing on the floor; null: none"),
        ParamSpec("mass", "float", default=40.0, minimum=0.0, exclusive_minimum=True,
                  doc="planar: the base box's mass (kg)"),
        ParamSpec("range", "float", default=10.0, minimum=0.0, exclusive_minimum=True,
                  doc="planar: half-range of the x and y joints (m)"),
        ParamSpec("link", "str", default="base_link", doc="planar: name of the base link"),
    )),
    ParamSpec("arm", "record", default={}, doc="the arm: a chain, or an SRDF group", fields=(
        ParamSpec("base_link", "str", default=None, nullable=True, doc="the chain's root link"),
        ParamSpec("tip_link", "str", default=None, nullable=True,
                  doc="the chain's last link (the tool is fixed to it)"),
        ParamSpec("group", "str", default=None, nullable=True,
                  doc="the SRDF planning group (null: the SRDF's only chain group)"),
    )),
    ParamSpec("tool", "record", default={}, doc="the tool frame: z out of the hand, "
              "fingers closing along y", fields=(
        ParamSpec("link", "str", default=None, nullable=True,
                  doc="the link it is fixed to (null: the SRDF end effector's parent link, "
                      "else the arm's tip)"),
        ParamSpec("offset", "vector", length=6, default=_ZERO6,
                  doc="its pose in that link (x y z roll pitch yaw)"),
    )),
    ParamSpec("gripper", "record", default={}, doc="the gripper's joints", fields=(
        ParamSpec("joints", "mapping", default=None, nullable=True,
                  doc="joint -> [open, closed] (rad or m); the first is the drive, the "
                      "URDF's mimic joints of it follow (null: the SRDF end effector's group)"),
        ParamSpec("open_state", "str", default="open", doc="SRDF group state: open"),
        ParamSpec("closed_state", "str", default="closed", doc="SRDF group state: closed"),
    )),
    ParamSpec("configurations", "mapping", default={},
              doc="name -> arm configuration or list of them (rad); `tuck` is required"),
    ParamSpec("acm_configuration", "str", default="ready",
              doc="the named configuration whose contacts are allowed (missing: tuck)"),
    ParamSpec("attach", "records", default=[], doc="other URDFs fixed onto a link (e.g. a "
              "gripper on a flange)", fields=(
        ParamSpec("urdf", "str", required=True, doc="the part's URDF"),
        ParamSpec("parent", "str", required=True, doc="the link it is fixed to"),
        ParamSpec("pose", "vector", length=6, default=_ZERO6,
                  doc="its root's pose in the parent link (x y z roll pitch yaw)"),
    )),
)
