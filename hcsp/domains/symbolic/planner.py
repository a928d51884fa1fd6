"""PDDL tasks read with ``unified_planning`` and solved with Fast Downward.

:func:`read_task` parses a domain and a problem (texts, with labels naming
where they came from) and describes them as plain data: the objects, the
predicates with the objects each argument may take, the operators and the
goal as a :class:`~hcsp.domains.symbolic.atoms.Formula`. A parse error becomes a
:class:`PDDLError` naming the text and the line (``unified_planning`` puts the
line into most messages; for the others the offending name is looked up in
the text).

:class:`FastDownwardPlanner` solves the problem from a given symbolic state:
the problem's ``:init`` is replaced by the given atoms (closed world), and
Fast Downward's ``lama-first`` configuration (deterministic) searches. It
never raises: an unsolvable goal, a timeout or a crash of the planner is a
:class:`~hcsp.domains.symbolic.action.SymbolicPlan` without steps and with the reason.

``unified_planning`` and ``up_fast_downward`` are imported here only, lazily
(inside the functions), and UP's credits banner is silenced.
"""

from __future__ import annotations

import itertools
import math
import os
import re
import time
import warnings
from dataclasses import dataclass, field
from typing import Any

from hcsp.domains.symbolic.action import GroundOperator, SymbolicPlan
from hcsp.domains.symbolic.atoms import Atom, Atoms, Formula, conjunction


class PDDLError(ValueError):
    """A PDDL text that cannot be read.

    Attributes:
        label: which text (a file path, or a scene key path for inline text).
        line: 1-based line in that text, None when unknown.
        message: what is wrong (one line).
    """

    def __init__(self, label: str, line: int | None, message: str) -> None:
        self.label = label
        self.line = line
        self.message = " ".join(str(message).split())
        super().__init__(f"{label}: line {line}: {self.message}" if line else
                         f"{label}: {self.message}")


@dataclass(frozen=True)
class PDDLText:
    """A PDDL text and where it came from (``label``: a file path or a key path)."""

    text: str
    label: str


@dataclass(frozen=True)
class Signature:
    """A predicate's or an operator's name and, per argument, the objects it may take.

    Attributes:
        name: lower case, as ``unified_planning`` reports it.
        params: the argument names (lower case, without ``?``).
        candidates: for each argument, the sorted object names of its type.
    """

    name: str
    params: tuple[str, ...]
    candidates: tuple[tuple[str, ...], ...]

    def groundings(self) -> list[tuple[str, ...]]:
        """Every type-consistent argument tuple, in sorted order."""
        return list(itertools.product(*self.candidates))


@dataclass(frozen=True, eq=False)
class PDDLTask:
    """A parsed PDDL task as plain data (plus the ``unified_planning`` problem).

    Attributes:
        problem: the ``unified_planning`` Problem.
        objects: the object names, sorted (lower case).
        predicates: the boolean fluents, sorted by name.
        operators: the actions, sorted by name.
        goal: the goal formula (quantifiers expanded over the objects).
        init: the atoms the problem's ``:init`` makes true.
        effects: operator -> its unconditional effects ``(predicate, parameter
            names, added)`` (an effect argument that is a constant appears by name).
    """

    problem: Any
    objects: tuple[str, ...]
    predicates: tuple[Signature, ...]
    operators: tuple[Signature, ...]
    goal: Formula
    init: frozenset[Atom] = frozenset()
    effects: dict[str, tuple[tuple[str, tuple[str, ...], bool], ...]] = field(
        default_factory=dict)

    def ground_atoms(self) -> list[Atom]:
        """Every type-consistent ground atom, sorted."""
        return [(p.name, args) for p in self.predicates for args in p.groundings()]


def _up() -> Any:
    """``unified_planning.shortcuts`` with the credits banner silenced."""
    import unified_planning.shortcuts as shortcuts

    shortcuts.get_environment().credits_stream = None
    return shortcuts


_LINE_PATTERNS = (re.compile(r"\(line:\s*(\d+)"), re.compile(r"\bline:?\s*(\d+)"))


def _error_line(exc: BaseException, text: str) -> int | None:
    """The 1-based line an exception of the PDDL reader points at, if any."""
    line = getattr(exc, "lineno", None)
    if isinstance(line, int) and line > 0:
        return line
    message = str(exc)
    for pattern in _LINE_PATTERNS:
        match = pattern.search(message)
        if match:
            return int(match.group(1))
    # no line in the message: find the name it complains about
    match = re.search(r"Name (\S+) already defined", message)
    if match:
        return _word_line(text, match.group(1), occurrence=2)
    if isinstance(exc, KeyError) and exc.args:
        return _word_line(text, str(exc.args[0]), occurrence=1)
    return None


def _word_line(text: str, word: str, *, occurrence: int) -> int | None:
    """Line of the ``occurrence``-th whole-word, case-insensitive ``word`` in ``text``."""
    pattern = re.compile(rf"(?<![\w?-]){re.escape(word)}(?![\w-])", re.IGNORECASE)
    found = 0
    for number, line in enumerate(_strip_comments(text).splitlines(), 1):
        found += len(pattern.findall(line))
        if found >= occurrence:
            return number
    return None


def _strip_comments(text: str) -> str:
    return "\n".join(line.split(";", 1)[0] for line in text.splitlines())


def _error_text(exc: BaseException) -> str:
    message = str(exc).strip().strip("'\"") if isinstance(exc, KeyError) else str(exc)
    if isinstance(exc, KeyError):
        message = f"unknown name {message!r}"
    message = re.sub(r"\s*\(at char \d+\), \(line:\d+, col:(\d+)\)", r" (column \1)", message)
    message = re.sub(r"\s*Error (?:in expression )?from line.*$", "", message, flags=re.S)
    message = re.sub(r"\s*found at line: \d+.*$", "", message, flags=re.S)
    message = re.sub(r"\s*From line: \d+.*$", "", message, flags=re.S)
    return " ".join(message.split()) or type(exc).__name__


def read_task(domain: PDDLText, problem: PDDLText) -> PDDLTask:
    """Parse ``domain`` and ``problem`` into a :class:`PDDLTask`.

    The domain is parsed alone first, so an error is reported in the text it
    is in.

    Raises:
        PDDLError: naming the text (domain or problem) and the line.
    """
    up = _up()
    from unified_planning.io import PDDLReader

    def parse(where: PDDLText, *texts: str) -> Any:
        try:
            with warnings.catch_warnings():  # the reader's own pyparsing deprecations
                warnings.simplefilter("ignore", DeprecationWarning)
                return PDDLReader(up.get_environment()).parse_problem_string(*texts)
        except Exception as exc:  # the reader raises many kinds; all are bad input here
            raise PDDLError(where.label, _error_line(exc, where.text),
                            f"not valid PDDL: {_error_text(exc)}") from None

    parse(domain, domain.text)
    parsed = parse(problem, domain.text, problem.text)
    _check_domain_name(domain, problem)
    return _describe(parsed, domain, problem)


def _check_domain_name(domain: PDDLText, problem: PDDLText) -> None:
    name = re.search(r"\(\s*domain\s+([^\s()]+)", _strip_comments(domain.text), re.I)
    used = re.search(r"\(\s*:domain\s+([^\s()]+)", _strip_comments(problem.text), re.I)
    if name and used and name.group(1).lower() != used.group(1).lower():
        raise PDDLError(problem.label, _word_line(problem.text, used.group(1), occurrence=1),
                        f"the problem is for domain {used.group(1)!r}, the domain is "
                        f"{name.group(1)!r}")


def _describe(problem: Any, domain: PDDLText, source: PDDLText) -> PDDLTask:
    objects = tuple(sorted(o.name for o in problem.all_objects))

    def candidates(params: Any) -> tuple[tuple[str, ...], ...]:
        return tuple(tuple(sorted(o.name for o in problem.objects(p.type))) for p in params)

    predicates = []
    for fluent in problem.fluents:
        if not fluent.type.is_bool_type():
            raise PDDLError(domain.label, _word_line(domain.text, fluent.name, occurrence=1),
                            f"fluent {fluent.name!r} is not a predicate (numeric fluents "
                            f"cannot be evaluated from geometry)")
        predicates.append(Signature(fluent.name, tuple(p.name for p in fluent.signature),
                                    candidates(fluent.signature)))
    operators = [
        Signature(a.name, tuple(p.name for p in a.parameters), candidates(a.parameters))
        for a in problem.actions
    ]
    try:
        goal = conjunction(_formula(problem, g) for g in problem.goals)
    except ValueError as exc:
        raise PDDLError(source.label, _word_line(source.text, ":goal", occurrence=1),
                        str(exc)) from None
    init = frozenset(
        (k.fluent().name, tuple(a.object().name for a in k.args))
        for k, v in problem.initial_values.items()
        if k.is_fluent_exp() and v.is_bool_constant() and v.bool_constant_value())
    effects = {}
    for a in problem.actions:
        effects[a.name] = tuple(
            (e.fluent.fluent().name,
             tuple(x.parameter().name if x.is_parameter_exp() else str(x) for x in e.fluent.args),
             bool(e.value.is_bool_constant() and e.value.bool_constant_value()))
            for e in getattr(a, "effects", ()) if not e.is_conditional())
    return PDDLTask(problem, objects, tuple(sorted(predicates, key=lambda s: s.name)),
                    tuple(sorted(operators, key=lambda s: s.name)), goal, init, effects)


def _formula(problem: Any, node: Any) -> Formula:
    """A UP goal expression as a :class:`Formula` (quantifiers expanded)."""
    if node.is_bool_constant():
        return Formula("true" if node.bool_constant_value() else "false")
    if node.is_fluent_exp():
        args = tuple(a.object().name for a in node.args)
        return Formula("atom", atom=(node.fluent().name, args))
    if node.is_not():
        return Formula("not", (_formula(problem, node.arg(0)),))
    if node.is_and() or node.is_or():
        return Formula("and" if node.is_and() else "or",
                       tuple(_formula(problem, a) for a in node.args))
    if node.is_implies():
        a, b = (_formula(problem, x) for x in node.args)
        return Formula("or", (Formula("not", (a,)), b))
    if node.is_equals():
        a, b = (x.object().name for x in node.args)
        return Formula("true" if a == b else "false")
    if node.is_forall() or node.is_exists():
        em = problem.environment.expression_manager
        variables = node.variables()
        cases = []
        for values in itertools.product(*(problem.objects(v.type) for v in variables)):
            mapping = {em.VariableExp(v): em.ObjectExp(o)
                       for v, o in zip(variables, values, strict=True)}
            cases.append(_formula(problem, node.arg(0).substitute(mapping)))
        return Formula("and" if node.is_forall() else "or", tuple(cases))
    raise ValueError(f"the goal uses {node.node_type.name.lower()}, which the geometric "
                     f"goal check cannot evaluate: {node}")


class FastDownwardPlanner:
    """Fast Downward (``lama-first``) on a task, from any symbolic state.

    Args:
        task: the parsed task.
        time_limit_s: search time limit of one call (s).

    Attributes:
        calls: how many times the planner has run.
        seconds: wall time spent in it (s).
    """

    def __init__(self, task: PDDLTask, *, time_limit_s: float = 30.0) -> None:
        self.task = task
        self.time_limit_s = float(time_limit_s)
        self.calls = 0
        self.seconds = 0.0
        problem = task.problem
        self._fluents = {f.name: f for f in problem.fluents}
        self._objects = {o.name: o for o in problem.all_objects}
        self._ground = task.ground_atoms()

    def plan(self, atoms: Atoms) -> SymbolicPlan:
        """A plan from the symbolic state ``atoms`` to the goal (never raises)."""
        self.calls += 1
        t0 = time.perf_counter()
        try:
            return self._solve(atoms)
        except Exception as exc:  # the planner must never crash the search
            return SymbolicPlan(None, f"Fast Downward failed: {type(exc).__name__}: {exc}")
        finally:
            self.seconds += time.perf_counter() - t0

    def alternatives(self, atoms: Atoms) -> list[SymbolicPlan]:
        """One plan per disjunct when the goal is a disjunction (``(:goal (or A B))``:
        a plan to A and a plan to B), else the one plan; never raises."""
        goals = list(self.task.problem.goals)
        if len(goals) != 1 or not goals[0].is_or():
            return [self.plan(atoms)]
        out = []
        for disjunct in goals[0].args:
            self.calls += 1
            t0 = time.perf_counter()
            try:
                out.append(self._solve(atoms, goal=disjunct))
            except Exception as exc:
                out.append(SymbolicPlan(None, f"Fast Downward failed: {type(exc).__name__}: "
                                              f"{exc}"))
            finally:
                self.seconds += time.perf_counter() - t0
        return out

    def _solve(self, atoms: Atoms, goal: Any = None) -> SymbolicPlan:
        problem = self.task.problem.clone()
        if goal is not None:
            problem.clear_goals()
            problem.add_goal(goal)
        for pred, args in self._ground:
            exp = self._fluents[pred](*(self._objects[a] for a in args))
            problem.set_initial_value(exp, (pred, args) in atoms)
        with _engine(self.time_limit_s) as engine:
            result = engine.solve(problem)
        status = result.status.name
        if result.plan is None:
            return SymbolicPlan(None, f"Fast Downward found no plan ({status})")
        steps: list[GroundOperator] = [
            (a.action.name, tuple(p.object().name for p in a.actual_parameters))
            for a in result.plan.actions
        ]
        return SymbolicPlan(tuple(steps), status)


def _engine(time_limit_s: float) -> Any:
    """A Fast Downward engine whose intermediate ``output.sas`` goes to the engine's
    temporary folder (by default the driver writes it into the current directory,
    where two planners running at once would overwrite each other's)."""
    from up_fast_downward import FastDownwardPDDLPlanner

    class _Planner(FastDownwardPDDLPlanner):  # type: ignore[misc]
        def _base_cmd(self, plan_filename: str) -> list[str]:
            cmd = super()._base_cmd(plan_filename)
            return [*cmd, "--sas-file", os.path.join(os.path.dirname(plan_filename), "output.sas")]

    return _Planner(fast_downward_search_time_limit=f"{max(1, math.ceil(time_limit_s))}s")
