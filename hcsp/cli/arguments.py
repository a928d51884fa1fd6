"""Argument types the ``hcsp`` subcommands share (argparse ``type=`` callables)."""

from __future__ import annotations

import argparse
import math
from collections.abc import Callable


def int_at_least(minimum: int) -> Callable[[str], int]:
    """An argparse type: an integer >= ``minimum``."""

    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"expected an integer, got {text!r}") from None
        if value < minimum:
            raise argparse.ArgumentTypeError(f"must be >= {minimum}, got {value}")
        return value

    return parse


positive_int = int_at_least(1)
"""An integer >= 1 (counts: workers, budgets)."""

seed_int = int_at_least(0)
"""An integer >= 0 (seeds)."""


def positive_seconds(text: str) -> float:
    """An argparse type: a finite number of seconds > 0."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number of seconds, got {text!r}") from None
    if not math.isfinite(value) or value <= 0:
        raise argparse.ArgumentTypeError(f"must be a positive number of seconds, got {text}")
    return value


def add_plugin_argument(parser: argparse.ArgumentParser | argparse._ArgumentGroup) -> None:
    """``--plugin MODULE`` (repeatable): plugins :func:`hcsp.cli.main` loads before the
    command runs (after the installed ``hcsp.plugins`` entry points)."""
    parser.add_argument(
        "--plugin",
        dest="plugins",
        action="append",
        default=[],
        metavar="MODULE",
        help="import MODULE (or call MODULE:FUNCTION) first: a plugin registering action "
        "types, predicates, domains or pose samplers (repeatable; installed hcsp.plugins "
        "entry points load anyway unless HCSP_NO_PLUGINS=1)",
    )
