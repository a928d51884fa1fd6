"""``hcsp app``: the web workbench (registered into ``hcsp`` as an entry point)."""

from __future__ import annotations

import argparse


def register(sub: argparse._SubParsersAction) -> None:
    """Add ``hcsp app`` to the ``hcsp`` subcommands."""
    from hcsp.cli import one_line_errors
    from hcsp_app.main import add_arguments, run

    parser = sub.add_parser(
        "app",
        help="the interactive web workbench (viser): watch, step and scrub the planner",
        description=(
            "Start the web workbench: a viser server with the planner embedded. Open the "
            "printed URL in a browser to run, pause and step the search, watch the "
            "trajectory tree grow, inspect why the policy chose a node, and scrub through "
            "the solution."
        ),
    )
    one_line_errors(parser)
    add_arguments(parser)
    parser.set_defaults(func=run)
