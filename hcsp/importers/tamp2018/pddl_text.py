"""The benchmark's PDDL files as s-expressions, and the repairs they need.

The benchmark's domains type their parameters (``?x - objs``) without
declaring the types or the ``:typing`` requirement, and one problem's
``:init`` names an object it never declares (``(clear d)``); PDDL readers
(``unified_planning``, Fast Downward) reject both. :func:`repair` makes the
smallest change that makes them valid PDDL, and says what it changed:

* every type used in a typed list of the domain but not declared is declared
  (under ``object``), and ``:typing`` is added to ``:requirements``;
* an ``:init`` atom naming an object the problem does not declare is dropped
  (the hcsp PDDL action replaces ``:init`` by the atoms that hold
  geometrically anyway; only static predicates are read from it).

Nothing else is touched. A text that is not a balanced s-expression is a
:class:`PDDLTextError` with the file and the line.
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from pathlib import Path

#: an s-expression: a token or a list of them
Expr = str | list


class PDDLTextError(ValueError):
    """``file: line N: what``."""

    def __init__(self, path: Path | str, line: int | None, message: str) -> None:
        self.path, self.line, self.message = str(path), line, message
        super().__init__(f"{path}: line {line}: {message}" if line else f"{path}: {message}")


_TOKEN = re.compile(r"\(|\)|[^\s()]+")


def parse(text: str, path: Path | str, *, changes: list[str] | None = None) -> list:
    """The top-level expression of ``text`` (comments after ``;`` removed).

    When ``changes`` is given, a ``(define`` left open at the end of the text
    (and nothing else) is closed, and the change is appended to it.
    """
    stack: list[list] = [[]]
    opened: list[int] = []
    for lineno, line in enumerate(text.splitlines(), 1):
        for tok in _TOKEN.findall(line.split(";", 1)[0]):
            if tok == "(":
                stack.append([])
                opened.append(lineno)
            elif tok == ")":
                if len(stack) == 1:
                    raise PDDLTextError(path, lineno, "a ')' closes nothing")
                done = stack.pop()
                opened.pop()
                stack[-1].append(done)
            else:
                stack[-1].append(tok)
    if len(stack) == 2 and changes is not None and stack[1] and \
            str(stack[1][0]).lower() == "define":
        stack[0].append(stack.pop())
        changes.append(f"{path}: closed the (define ...) left open at the end of the file")
    if len(stack) > 1:
        raise PDDLTextError(path, opened[-1], "a '(' opened here is never closed")
    top = [e for e in stack[0] if isinstance(e, list)]
    if len(top) != 1 or not top[0] or str(top[0][0]).lower() != "define":
        raise PDDLTextError(path, None, "not one (define ...) expression")
    return top[0]


def dump(expr: Expr, indent: int = 0) -> str:
    """PDDL text of ``expr``: sections of ``define`` one per line."""
    if isinstance(expr, str):
        return expr
    flat = "(" + " ".join(dump(e) for e in expr) + ")"
    if len(flat) + indent <= 90 or not expr:
        return flat
    pad = " " * (indent + 2)
    head = dump(expr[0]) if isinstance(expr[0], str) else dump(expr[0], indent + 2)
    return "(" + head + "".join("\n" + pad + dump(e, indent + 2) for e in expr[1:]) + ")"


def section(define: list, key: str) -> list | None:
    """The ``(:key ...)`` section of a ``define``, or None."""
    for e in define[1:]:
        if isinstance(e, list) and e and str(e[0]).lower() == key:
            return e
    return None


def typed_names(items: list) -> list[tuple[str, str]]:
    """``a b - t c`` -> ``[(a, t), (b, t), (c, object)]`` (names as written)."""
    out: list[tuple[str, str]] = []
    pending: list[str] = []
    i = 0
    while i < len(items):
        tok = items[i]
        if tok == "-" and i + 1 < len(items) and isinstance(items[i + 1], str):
            out.extend((n, str(items[i + 1])) for n in pending)
            pending = []
            i += 2
            continue
        if isinstance(tok, str):
            pending.append(tok)
        i += 1
    out.extend((n, "object") for n in pending)
    return out


def _typed_lists(expr: Expr) -> list[list]:
    """Every list in ``expr`` that contains a ``-`` token (parameter and predicate lists)."""
    if isinstance(expr, str):
        return []
    found = [expr] if "-" in expr else []
    for e in expr:
        found.extend(_typed_lists(e))
    return found


@dataclass(frozen=True)
class Repaired:
    """A repaired domain and problem: the texts and one line per change."""

    domain: str
    problem: str
    changes: tuple[str, ...]


def repair(domain_text: str, domain_path: Path | str, problem_text: str,
           problem_path: Path | str) -> Repaired:
    """Make the benchmark's PDDL valid (the module docstring lists the changes)."""
    changes: list[str] = []
    domain = parse(domain_text, domain_path, changes=changes)
    problem = parse(problem_text, problem_path, changes=changes)
    declared = {"object"}
    types = section(domain, ":types")
    if types is not None:
        for name, parent in typed_names(types[1:]):
            declared.update((name.lower(), parent.lower()))
    used: list[str] = []
    for lst in _typed_lists([e for e in domain if e is not types]):
        for _, t in typed_names(lst):
            if t.lower() not in declared and t.lower() not in used:
                used.append(t.lower())
    objects = section(problem, ":objects")
    for _, t in typed_names(objects[1:] if objects else []):
        if t.lower() not in declared and t.lower() not in used:
            used.append(t.lower())
    if used:
        if types is None:
            at = 2 if len(domain) > 1 else 1
            req = section(domain, ":requirements")
            if req is not None:
                at = domain.index(req) + 1
            domain.insert(at, [":types", *used])
        else:
            types.extend(used)
        changes.append(f"{domain_path}: declared the types it uses: {', '.join(used)}")
        req = section(domain, ":requirements")
        if req is None:
            domain.insert(2, [":requirements", ":typing"])
        elif ":typing" not in [str(r).lower() for r in req]:
            req.append(":typing")
    names = {n.lower() for n, _ in typed_names(objects[1:] if objects else [])}
    init = section(problem, ":init")
    if init is not None and objects is not None:
        kept = [init[0]]
        for atom in init[1:]:
            args = atom[1:] if isinstance(atom, list) else []
            bad = [a for a in args if isinstance(a, str) and a.lower() not in names]
            if bad:
                text = " ".join(map(str, atom))
                changes.append(f"{problem_path}: dropped the :init atom ({text}): "
                               f"{', '.join(bad)} is not declared in :objects")
            else:
                kept.append(atom)
        init[:] = kept
    return Repaired(dump(domain) + "\n", dump(problem) + "\n", tuple(changes))
