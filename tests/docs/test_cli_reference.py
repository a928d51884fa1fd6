"""The generated command-line reference lists every subcommand of ``hcsp`` and of
``hcsp bench``, with every option string of each."""

from __future__ import annotations

import pytest

from hcsp.cli import build_parser
from hcsp.cli.reference import (
    HELP_WIDTH,
    cli_reference,
    commands,
    help_text,
    option_strings,
    subcommand_names,
)


@pytest.fixture(scope="module")
def page() -> str:
    return cli_reference()


def test_every_command_has_a_section(page: str) -> None:
    parser = build_parser()
    top = subcommand_names(parser)
    assert {"plan", "replay", "bench", "app"} <= set(top)
    bench = next(c.parser for c in commands(parser) if c.name == "hcsp bench")
    assert {"gates", "mcts-scaling", "pick-place", "table-clearing", "interleave",
            "record"} <= set(subcommand_names(bench))
    for name in top:
        assert f"`hcsp {name}` {{ #hcsp-{name} }}" in page, name
    for name in subcommand_names(bench):
        assert f"`hcsp bench {name}` {{ #hcsp-bench-{name} }}" in page, name


def test_every_option_string_of_every_command(page: str) -> None:
    cmds = commands()
    assert len(cmds) >= 10
    for cmd in cmds:
        start = page.index(f"`{cmd.name}` {{ #")
        end = page.index("\n```\n", page.index("```text", start))
        text = page[start:end]
        for option in option_strings(cmd.parser):
            assert option in text, f"{cmd.name}: {option} not documented"


def test_help_is_rendered_at_a_fixed_width() -> None:
    plan = next(c.parser for c in commands() if c.name == "hcsp plan")
    text = help_text(plan)
    assert max(len(line) for line in text.splitlines()) <= HELP_WIDTH
    assert help_text(plan, width=60) != text
    assert help_text(plan) == text  # the parser is left as it was
