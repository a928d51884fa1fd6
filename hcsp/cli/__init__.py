"""The ``hcsp`` command line: ``hcsp plan``, ``hcsp bench ...`` and more.

Each subcommand lives in its own module exposing ``register(subparsers)``;
it sets ``func`` on its parser, a callable ``(args) -> int`` exit code.
Errors a user can fix (bad scene, bad flag, a plugin that does not load) are
:class:`UserError`: one line on stderr, exit 2, no traceback.

Before a command runs, :func:`main` loads the plugins (:mod:`hcsp.scene.plugins`):
every installed ``hcsp.plugins`` entry point (unless ``HCSP_NO_PLUGINS=1``), then
each ``--plugin MODULE`` of the commands that load scenes.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence


class UserError(Exception):
    """A problem with the user's input: printed as one line, exit code 2."""


def one_line_errors(parser: argparse.ArgumentParser) -> argparse.ArgumentParser:
    """Make ``parser`` report usage errors as one line (no usage dump), exit 2."""

    def error(message: str) -> None:
        parser.exit(2, f"{parser.prog}: error: {message}\n")

    parser.error = error  # type: ignore[method-assign]
    return parser


def build_parser() -> argparse.ArgumentParser:
    from hcsp.cli import bench, import_problem, plan, replay

    parser = argparse.ArgumentParser(
        prog="hcsp",
        description=(
            "Hierarchical configuration-space task planning (Shapiro, CMU 2015): "
            "plan scenes, benchmark search strategies."
        ),
    )
    one_line_errors(parser)
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    plan.register(sub)
    replay.register(sub)
    bench.register(sub)
    import_problem.register(sub)
    add_plugin_subcommands(sub, "hcsp.commands")
    return parser


def add_plugin_subcommands(sub: argparse._SubParsersAction, group: str) -> None:
    """Add the subcommands other installed packages declare in the entry point ``group``
    (each a ``register(subparsers)``), in name order.

    This is how the web workbench (``app/``) adds ``hcsp app`` (group ``hcsp.commands``)
    and ``hcsp bench workbench`` (``hcsp.benchmarks``) while ``hcsp`` itself never
    imports it.
    """
    from importlib.metadata import entry_points

    for entry in sorted(entry_points(group=group), key=lambda e: e.name):
        entry.load()(sub)


def load_plugins(names: Sequence[str]) -> None:
    """Load the entry-point plugins, then ``names`` (``--plugin``); UserError naming the
    plugin that fails."""
    from hcsp.scene.plugins import PluginError, load_entry_point_plugins
    from hcsp.scene.plugins import load_plugins as load_named

    try:
        load_entry_point_plugins()
        load_named(names)
    except PluginError as exc:
        raise UserError(str(exc)) from None


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    if not getattr(args, "func", None):
        parser.print_help()
        return 2
    try:
        load_plugins(getattr(args, "plugins", None) or ())
        return int(args.func(args) or 0)
    except UserError as exc:
        print(f"hcsp: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("hcsp: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
