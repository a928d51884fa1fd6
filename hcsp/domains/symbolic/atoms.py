"""Ground atoms, geometric predicates and goal formulas (standard library only).

A *ground atom* is ``(predicate, (object, ...))`` spelled with PDDL names in
lower case (PDDL is case-insensitive; ``unified_planning`` reports names in
lower case), e.g. ``("on", ("c", "a"))``. A *symbolic state* is the frozenset
of the atoms that are true (closed world: every other atom is false).

A *geometric predicate* decides one PDDL predicate from a configuration-space
state: a function ``fn(world, state, *object_names) -> bool`` a domain
registers (:data:`hcsp.core.registry.GEOMETRIC_PREDICATES`; e.g. ``On`` of
``manipulation``, :mod:`hcsp.domains.manipulation.predicates`). Scene files
never name functions: the PDDL action looks each predicate of its PDDL domain
up there by name (case-insensitively).
"""

from __future__ import annotations

from collections.abc import Callable, Iterable
from dataclasses import dataclass

Atom = tuple[str, tuple[str, ...]]
#: a symbolic state: the true ground atoms
Atoms = frozenset[Atom]

def format_atom(atom: Atom, *, names: Callable[[str], str] = str,
                objects: Callable[[str], str] = str) -> str:
    """``On(C,A)``-style text of an atom; ``names``/``objects`` respell its parts."""
    pred, args = atom
    return f"{names(pred)}({','.join(objects(a) for a in args)})"


# -- goal formulas -------------------------------------------------------------------


@dataclass(frozen=True)
class Formula:
    """A quantifier-free formula over ground atoms (a PDDL goal, quantifiers expanded).

    ``op`` is ``"atom"`` (``atom`` set), ``"not"``, ``"and"``, ``"or"`` (over
    ``args``) or ``"true"`` / ``"false"``.
    """

    op: str
    args: tuple[Formula, ...] = ()
    atom: Atom | None = None

    def holds(self, atoms: Atoms) -> bool:
        """Is the formula true in the symbolic state ``atoms`` (closed world)?"""
        if self.op == "atom":
            return self.atom in atoms
        if self.op == "not":
            return not self.args[0].holds(atoms)
        if self.op == "and":
            return all(a.holds(atoms) for a in self.args)
        if self.op == "or":
            return any(a.holds(atoms) for a in self.args)
        return self.op == "true"

    def literals(self) -> list[tuple[bool, Atom]]:
        """The ``(positive, atom)`` literals a conjunction of literals asks for (else [])."""
        if self.op == "atom":
            return [(True, self.atom)]  # type: ignore[list-item]
        if self.op == "not" and self.args[0].op == "atom":
            return [(False, self.args[0].atom)]  # type: ignore[list-item]
        if self.op == "and":
            out: list[tuple[bool, Atom]] = []
            for a in self.args:
                sub = a.literals()
                if not sub and a.op not in ("true",):
                    return []
                out.extend(sub)
            return out
        return []

    def violations(self, atoms: Atoms, *, show: Callable[[Atom], str] = format_atom) -> str:
        """Why the formula is false in ``atoms`` (one line), "" when it holds."""
        if self.holds(atoms):
            return ""
        lits = self.literals()
        if lits:
            bad = [("" if pos else "not ") + show(a) for pos, a in lits if (a in atoms) != pos]
            return "goal atoms false: " + ", ".join(bad)
        return "the goal formula is false"


def conjunction(parts: Iterable[Formula]) -> Formula:
    """``and`` of ``parts`` (``true`` when empty)."""
    items = tuple(parts)
    if not items:
        return Formula("true")
    return items[0] if len(items) == 1 else Formula("and", items)


def describe_atoms(atoms: Iterable[Atom], *, show: Callable[[Atom], str] = format_atom) -> str:
    """The atoms as sorted text, e.g. ``"On(A,T) On(C,A)"`` ("nothing" when empty)."""
    text = sorted(show(a) for a in atoms)
    return " ".join(text) if text else "nothing"
