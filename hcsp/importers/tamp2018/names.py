"""Which XML object each PDDL object names.

The benchmark's PDDL and XML name things differently (``d1`` / ``disc1``,
``a`` / ``block_a``, ``red-tray`` / ``red_tray``, ``bs1`` / ``stick_blue1``,
``gt1`` / ``target_green1``). Each PDDL object is matched by the first of
these rules that gives exactly one XML object not matched yet:

1. the same name, ignoring case and ``-`` versus ``_``;
2. an XML name whose last ``_``-separated word is the PDDL name (``block_a``);
3. an abbreviation: the PDDL name's letters are the initials of the XML
   name's words, in any order, and their digits equal (``bs1``:
   ``stick_blue1``), or one letter and the digits for a one-word name
   (``d1``: ``disc1``).

Explicit ``PDDL=XML`` pairs (``--name``) come first. A PDDL object that no
rule matches, or that two XML objects match equally, is an error naming both.
"""

from __future__ import annotations

import re
from collections.abc import Iterable, Mapping, Sequence


class NameError_(ValueError):
    """A PDDL object that names no XML object (or several)."""


def _norm(name: str) -> str:
    return name.lower().replace("-", "_")


def _parts(name: str) -> tuple[list[str], str]:
    """``stick_blue1`` -> ``(["stick", "blue"], "1")``."""
    m = re.fullmatch(r"(.*?)(\d*)", _norm(name))
    assert m is not None
    words = [w for w in m.group(1).split("_") if w]
    return words, m.group(2)


def _abbreviates(pddl: str, xml: str) -> bool:
    m = re.fullmatch(r"([a-z]+)(\d*)", _norm(pddl))
    if m is None:
        return False
    letters, digits = m.groups()
    words, xml_digits = _parts(xml)
    if digits != xml_digits or not words:
        return False
    initials = sorted(w[0] for w in words)
    if sorted(letters) == initials:
        return True
    return len(letters) == 1 and len(words) == 1 and words[0].startswith(letters)


_RULES = (
    lambda p, x: _norm(p) == _norm(x),
    lambda p, x: _norm(x).split("_")[-1] == _norm(p) and "_" in _norm(x),
    _abbreviates,
)


def match_names(pddl_objects: Sequence[str], xml_objects: Iterable[str], *,
                explicit: Mapping[str, str] | None = None) -> dict[str, str]:
    """PDDL object -> XML object name (the module docstring gives the rules).

    Raises:
        NameError_: a PDDL object with no match or an ambiguous one.
    """
    xml = list(xml_objects)
    out: dict[str, str] = {}
    for p, x in (explicit or {}).items():
        if x not in xml:
            raise NameError_(f"--name {p}={x}: {x!r} is no object of the XML scene")
        out[p] = x
    for rule in _RULES:
        for p in pddl_objects:
            if p in out:
                continue
            taken = set(out.values())
            hits = [x for x in xml if x not in taken and rule(p, x)]
            if len(hits) == 1:
                out[p] = hits[0]
            elif len(hits) > 1:
                raise NameError_(f"PDDL object {p!r} could be any of the XML objects "
                                 f"{', '.join(hits)}: give --name {p}=<xml name>")
    missing = [p for p in pddl_objects if p not in out]
    if missing:
        raise NameError_(f"PDDL object {missing[0]!r} names no object of the XML scene "
                         f"(give --name {missing[0]}=<xml name>)")
    return out
