"""Arguments and entry of ``hcsp app``."""

from __future__ import annotations

import argparse
from pathlib import Path

from hcsp.cli.arguments import add_plugin_argument
from hcsp.cli.parallel_flags import add_schedule_arguments, add_worker_arguments
from hcsp_app.paths import DEFAULT_SCENE, REPO


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "scene",
        nargs="?",
        type=Path,
        default=None,
        help=f"scene file to open (default: {DEFAULT_SCENE.relative_to(REPO)})",
    )
    parser.add_argument(
        "--host",
        default="127.0.0.1",
        help="address to listen on (default 127.0.0.1: this machine only; "
        "0.0.0.0 exposes the workbench to the network)",
    )
    parser.add_argument("--port", type=int, default=8080, help="port (default 8080)")
    parser.add_argument(
        "--seed", type=int, default=None, help="planner seed (default: the scene's)"
    )
    parser.add_argument(
        "--strategy", default=None, help="search strategy (default: the scene's)"
    )
    parser.add_argument(
        "--scenes",
        type=Path,
        default=None,
        help="folder whose *.yaml files the Scene dropdown lists (default: the scene's folder)",
    )
    parser.add_argument(
        "--replay",
        type=Path,
        default=None,
        metavar="RUN.rrd",
        help="open a recorded run (hcsp plan SCENE --record RUN.rrd) and scrub its iterations",
    )
    par = parser.add_argument_group(
        "parallel search (thesis §7.1.1; the tree shows expansions on workers as dashed "
        "orange edges)")
    add_worker_arguments(par, ray_workers_help="default: plan in the workbench itself; "
                         "with --ray, one per CPU")
    add_schedule_arguments(par)
    add_plugin_argument(parser)
    parser.add_argument(
        "--allow-save-anywhere",
        action="store_true",
        help="let the builder save and load scene files outside the project folder",
    )


def run(args: argparse.Namespace) -> int:
    """Start the workbench and serve until interrupted."""
    from hcsp.cli.parallel_flags import refuse_schedule_without_workers, schedule_of
    from hcsp_app.serving import serve_command

    if args.workers is None and args.ray is None:
        refuse_schedule_without_workers(args)
    args.schedule = schedule_of(args)
    return serve_command(args)
