"""The README is a front page: short, starting with the two install commands, and
every relative link and image in it resolves to a file of the repository."""

from __future__ import annotations

import re
from pathlib import Path

REPO = Path(__file__).resolve().parents[2]
README = REPO / "README.md"
MAX_LINES = 250
COMMANDS = (
    "python3 -m venv .venv && .venv/bin/pip install -q -e . && .venv/bin/hcsp app",
    "python3 -m venv .venv && .venv/bin/pip install -q -e '.[test]' && "
    ".venv/bin/python -m pytest -q",
)
#: [text](target) and ![alt](target); the target ends at whitespace or ")"
LINK = re.compile(r"!?\[[^\]]*\]\(\s*<?([^)\s>]+)>?(?:\s+\"[^\"]*\")?\s*\)")


def readme_lines() -> list[str]:
    return README.read_text(encoding="utf-8").splitlines()


def relative_targets(text: str) -> list[str]:
    """Every link and image target that is a path in the repository (no URL, no anchor)."""
    out = []
    for target in LINK.findall(text):
        if re.match(r"^[a-z][a-z0-9+.-]*:", target, re.IGNORECASE):  # http:, https:, mailto:
            continue
        path = target.split("#", 1)[0]
        if path:
            out.append(path)
    return out


def test_the_readme_is_short() -> None:
    assert len(readme_lines()) <= MAX_LINES


def test_the_readme_starts_with_the_two_commands() -> None:
    lines = readme_lines()
    assert lines[0].startswith("# hcsp — ")
    body = lines[1:]
    fence = next(i for i, line in enumerate(body) if line.startswith("```"))
    prose = [line for line in body[:fence] if line.strip()]
    assert len(prose) <= 1, prose  # at most one sentence before the commands
    if prose:
        assert prose[0].count(". ") == 0, prose[0]
    blocks: list[list[str]] = []
    i = fence
    while len(blocks) < 2:
        assert body[i].startswith("```"), f"expected a code block, got {body[i]!r}"
        end = next(j for j in range(i + 1, len(body)) if body[j].startswith("```"))
        blocks.append(body[i + 1:end])
        i = end + 1
        while len(blocks) < 2 and not body[i].strip():
            i += 1
    assert blocks == [[COMMANDS[0]], [COMMANDS[1]]]


def test_every_relative_link_and_image_resolves() -> None:
    targets = relative_targets(README.read_text(encoding="utf-8"))
    assert "docs/figures/workbench.png" in targets
    missing = [t for t in targets if not (REPO / t).exists()]
    assert not missing, f"README links to missing files: {missing}"


def test_the_link_finder_sees_links_images_and_skips_urls() -> None:
    text = ("![fig](docs/a.png) [page](docs/b.md#part) [site](https://x.org/y) "
            "[anchor](#top) [m](mailto:a@b.c)")
    assert relative_targets(text) == ["docs/a.png", "docs/b.md"]
