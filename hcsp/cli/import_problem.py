"""``hcsp import tamp2018``: turn a problem written for other planners into a scene file."""

from __future__ import annotations

import argparse
from pathlib import Path

from hcsp.cli import UserError
from hcsp.importers.tamp2018.robot_choice import ROBOTS

DESCRIPTION = """\
Import a problem of the 2018 platform-independent TAMP benchmark (Lagriffoul et al.,
RA-L 2018): its XML scene, PDDL domain and problem become an hcsp scene file that
`hcsp plan` and the workbench load like any other. The objects become mesh bodies
(movable or static) with their grasp templates (gc), placement regions (sssp) and
stable placements (sop); the hierarchy is the PDDL action over the problem, each
operator mapped to picks and places of hcsp primitives by its effects. Paths in the
written scene are relative to its folder; repaired copies of the PDDL files (the
benchmark's are not all valid PDDL) are written beside it.
"""

EPILOG = """\
example:
  hcsp import tamp2018 problem1/hanoi_xml/hanoi3.xml problem1/hanoi_pb_3.pddl --out hanoi3.yaml
  hcsp plan hanoi3.yaml --seed 0
"""


def register(sub: argparse._SubParsersAction) -> None:
    parser = sub.add_parser("import", help="import a problem written for other planners",
                            description="Import problems written for other planners.")
    formats = parser.add_subparsers(dest="format", metavar="FORMAT")
    p = formats.add_parser("tamp2018", help="the 2018 platform-independent TAMP benchmark",
                           description=DESCRIPTION, epilog=EPILOG,
                           formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("xml", type=Path, metavar="SCENE.xml", help="the benchmark's XML scene")
    p.add_argument("problem", type=Path, metavar="PROBLEM.pddl", help="the PDDL problem")
    p.add_argument("--domain", type=Path, metavar="DOMAIN.pddl",
                   help="the PDDL domain (default: the family's domain file beside the problem)")
    p.add_argument("--robot", choices=ROBOTS,
                   help="the shipped robot to use (default: the first that reaches the "
                        "workspace with a fixed base; kuka_iiwa_slim is tried first when most "
                        "grasps come from the side, kuka_iiwa when from above)")
    p.add_argument("--base-pose", type=float, nargs="+", metavar="V",
                   help="where the robot stands instead of the benchmark's basepose: x y theta, "
                        "or x y z roll pitch yaw (m, rad)")
    p.add_argument("--name", action="append", default=[], metavar="PDDL=XML",
                   help="match a PDDL object to an XML object by hand (repeatable)")
    p.add_argument("--out", type=Path, required=True, metavar="OUT.yaml",
                   help="the scene file to write")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from hcsp.domains.symbolic.planner import PDDLError
    from hcsp.importers.tamp2018.hierarchy import MappingError
    from hcsp.importers.tamp2018.importer import ImportError_, import_problem
    from hcsp.importers.tamp2018.names import NameError_
    from hcsp.importers.tamp2018.pddl_text import PDDLTextError
    from hcsp.importers.tamp2018.xml_scene import XmlSceneError

    names = {}
    for pair in args.name:
        if "=" not in pair:
            raise UserError(f"--name {pair}: expected PDDL=XML")
        k, v = pair.split("=", 1)
        names[k.lower()] = v
    if args.base_pose is not None and len(args.base_pose) not in (3, 6):
        raise UserError("--base-pose: give x y theta or x y z roll pitch yaw")
    try:
        done = import_problem(args.xml, args.problem, out=args.out, domain=args.domain,
                              robot=args.robot, base_pose=args.base_pose, names=names)
    except (ImportError_, XmlSceneError, PDDLTextError, PDDLError, NameError_,
            MappingError) as exc:
        raise UserError(str(exc)) from None
    print(f"wrote {done.scene}")
    print(f"robot: {done.robot.reason}")
    for change in done.changes:
        print(f"repaired: {change}")
    return 0
