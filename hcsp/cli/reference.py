"""The command-line reference, generated from the argument parsers (``docs/reference/cli.md``).

:func:`cli_reference` walks :func:`hcsp.cli.build_parser` — every subcommand,
including those other packages add through the ``hcsp.commands`` entry point
(``hcsp app``), and the sub-subcommands of ``hcsp bench`` — and renders each
command's ``--help`` at a fixed width. The documentation site's build hook
(``docs/hooks/reference.py``) calls it, so the page cannot drift from the flags.
"""

from __future__ import annotations

import argparse
import functools
from dataclasses import dataclass

#: columns of the rendered help (independent of the terminal that builds the site)
HELP_WIDTH = 100


@dataclass(frozen=True)
class Command:
    """One (sub)command: its full name (``hcsp bench gates``), one-line summary, parser."""

    name: str
    summary: str
    parser: argparse.ArgumentParser


def commands(parser: argparse.ArgumentParser | None = None) -> list[Command]:
    """``hcsp`` and every (sub-)subcommand, depth first, in the order ``--help`` lists them."""
    if parser is None:
        from hcsp.cli import build_parser

        parser = build_parser()
    out = [Command(parser.prog, parser.description or "", parser)]
    out.extend(_below(parser))
    return out


def _below(parser: argparse.ArgumentParser) -> list[Command]:
    out: list[Command] = []
    for action in parser._actions:
        if not isinstance(action, argparse._SubParsersAction):
            continue
        summaries = {a.dest: a.help or "" for a in action._get_subactions()}
        seen: set[int] = set()
        for name, sub in action.choices.items():
            if id(sub) in seen:  # an alias of a command already listed
                continue
            seen.add(id(sub))
            out.append(Command(sub.prog, summaries.get(name, ""), sub))
            out.extend(_below(sub))
    return out


def option_strings(parser: argparse.ArgumentParser) -> list[str]:
    """Every option string of ``parser`` (``-h``, ``--seed``, ...), subcommands not included."""
    return [s for a in parser._actions for s in a.option_strings]


def subcommand_names(parser: argparse.ArgumentParser) -> list[str]:
    """The names of ``parser``'s direct subcommands (empty if it has none)."""
    return [name for a in parser._actions if isinstance(a, argparse._SubParsersAction)
            for name in a.choices]


def help_text(parser: argparse.ArgumentParser, width: int = HELP_WIDTH) -> str:
    """``parser.format_help()`` at ``width`` columns, whatever the terminal's size."""
    original = parser.formatter_class
    parser.formatter_class = functools.partial(original, width=width)  # type: ignore[assignment]
    try:
        return parser.format_help()
    finally:
        parser.formatter_class = original


def cli_reference() -> str:
    """The whole command-line reference page, as Markdown."""
    cmds = commands()
    lines = [
        "# Command line\n",
        "*Generated from the argument parsers when the site is built "
        "(`hcsp/cli/reference.py`); each section is the command's `--help`.*\n",
        "Bad input to any command (a bad flag, a scene file with errors) is one line on "
        "stderr, naming the file and key path where there is one, and exit status 2, "
        "without a traceback; `hcsp plan` and `hcsp replay` list their other exit "
        "statuses below.\n",
        "| command | what it does |",
        "|---|---|",
    ]
    for cmd in cmds[1:]:
        lines.append(f"| [`{cmd.name}`](#{_anchor(cmd.name)}) | {_cell(cmd.summary)} |")
    lines.append("")
    for cmd in cmds:
        depth = min(cmd.name.count(" ") + 1, 3)
        lines.append(f"{'#' * (depth + 1)} `{cmd.name}` {{ #{_anchor(cmd.name)} }}\n")
        if cmd.summary and cmd is not cmds[0]:
            lines.append(_cell(cmd.summary) + "\n")
        lines.append("```text\n" + help_text(cmd.parser).rstrip() + "\n```\n")
    return "\n".join(lines)


def _anchor(name: str) -> str:
    return name.replace(" ", "-")


def _cell(text: str) -> str:
    return " ".join(text.split()).replace("|", "\\|").replace("<", "&lt;")
