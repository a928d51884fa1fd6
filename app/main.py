"""Arguments and entry of ``hcsp app``."""

from __future__ import annotations

import argparse
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
DEFAULT_SCENE = REPO / "scenes" / "pick_and_place.yaml"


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
    parser.add_argument(
        "--workers",
        type=int,
        default=0,
        metavar="N",
        help="plan expansions on N worker processes, N in flight at once (thesis §7.1.1; "
        "the tree shows them as dashed orange edges); default 0: in the workbench itself",
    )
    parser.add_argument(
        "--ray",
        nargs="?",
        const="",
        default=None,
        metavar="ADDRESS",
        help="run the workers as Ray actors: on a new local Ray instance, or on the cluster "
        "at ADDRESS (HOST:PORT, ray://HOST:PORT or auto); without --workers one per CPU",
    )
    parser.add_argument(
        "--allow-save-anywhere",
        action="store_true",
        help="let the builder save and load scene files outside the project folder",
    )


def run(args: argparse.Namespace) -> int:
    """Start the workbench and serve until interrupted."""
    from app.workbench import serve

    return serve(args)
