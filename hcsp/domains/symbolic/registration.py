"""Registration of the PDDL action (thesis §3.3.1): ``type: pddl`` in a scene file.

Parameters (``hierarchy...params``):

* ``domain``, ``problem`` — PDDL text: inline (a string starting with ``(``
  or ``;``, e.g. a YAML block scalar) or the name of a ``.pddl`` file,
  relative to the scene file's folder;
* ``operators`` — operator name (as in the domain, any case) -> an action
  template: a normal hierarchy sub-tree whose string values may hold the
  operator's parameters as ``{param}`` placeholders (``object: "{block}"``).
  Every type-consistent grounding is built when the scene loads, through
  the normal checker, and named ``Operator(Obj1,Obj2)`` — so a tree's action
  paths read ``rearrange/GraspBlock(C)/reach``; an operator without a
  template, or a grounding that cannot be built (while others of its
  operator can), is a failed edge with the reason when a plan uses it;
* ``time_limit`` — Fast Downward's search limit per call (s);
* ``check_goal`` — after the plan's last step, test the goal on the
  geometry of the state reached (a failed edge when it does not hold).

Every predicate of the PDDL domain must have a geometric definition for the
scene's domain (:mod:`hcsp.domains.symbolic.atoms`; for ``manipulation`` see
:mod:`hcsp.domains.manipulation.predicates`), and every PDDL object must be a body of
the scene (names compared case-insensitively). The problem's ``:init`` is
replaced, in every start state, by the atoms that hold there.

``unified_planning`` and Fast Downward are imported only when a scene with a
PDDL action is built. Problems are one-line :class:`SceneError` s: a PDDL
syntax error names the ``.pddl`` file (or, for inline text, the key path) and
the line.
"""

from __future__ import annotations

import os
from collections.abc import Mapping
from typing import Any

from hcsp.core.action import Action
from hcsp.core.errors import ParamError, SceneError
from hcsp.core.params import names_file
from hcsp.core.registry import (
    ActionTemplates,
    BuildContext,
    ParamSpec,
    geometric_predicate,
    register_action,
)


@register_action(
    "pddl",
    params=(
        ParamSpec("domain", "str", required=True, ref="file",
                  doc="PDDL domain: inline text, or a .pddl file next to the scene file"),
        ParamSpec("problem", "str", required=True, ref="file",
                  doc="PDDL problem: inline text, or a .pddl file (its :init is replaced by "
                      "the atoms evaluated in each start state)"),
        ParamSpec("operators", "templates", required=True,
                  doc="operator name -> action template with {param} placeholders"),
        ParamSpec("time_limit", "float", default=30.0, minimum=0.0, exclusive_minimum=True,
                  doc="symbolic planner search limit per call (s)"),
        ParamSpec("check_goal", "bool", default=True,
                  doc="test the goal on the geometry reached after the plan"),
        ParamSpec("objects", "mapping", default=None, nullable=True,
                  doc="PDDL object -> scene body, for names that differ (null: the same "
                      "names, any case)"),
        ParamSpec("static_predicates", "str", default="",
                  doc="predicates read from the problem's :init instead of geometry, "
                      "separated by spaces (e.g. Hanoi's smaller)"),
        ParamSpec("rounds", "int", default=1, minimum=1,
                  doc="when the goal does not hold after a plan, plan again from the state "
                      "reached, up to this many plans in all"),
        ParamSpec("abandon_after", "int", default=0, minimum=0,
                  doc="with a disjunctive goal (one plan per disjunct), give up a plan once "
                      "one of its steps has failed this many times and never succeeded; "
                      "0: never"),
        ParamSpec("commit_after", "str", default="",
                  doc="operators after which the search commits (a checkpoint over the plan "
                      "steps since the last commit), separated by spaces; empty: none"),
    ),
    doc="§3.3.1: plan symbolically from each start state's predicates, then delegate.",
)
def _build_pddl(ctx: BuildContext, name: str, params: Mapping[str, Any]) -> Action:
    from hcsp.domains.symbolic.action import PDDLAction
    from hcsp.domains.symbolic.atoms import describe_atoms, format_atom
    from hcsp.domains.symbolic.planner import FastDownwardPlanner

    task = _read(ctx, name, params)
    static = {p.lower() for p in params["static_predicates"].replace(",", " ").split()}
    predicates = _predicates(ctx, task, static)
    bodies = _bodies(ctx, task, params["objects"] or {})
    templates: ActionTemplates = params["operators"]
    keys = _template_keys(templates, task)
    operators, unbuilt = _ground(templates, keys, task, bodies)
    commit_after = frozenset(p.lower() for p in params["commit_after"].replace(",", " ").split())
    known = {sig.name for sig in task.operators}
    unknown = sorted(commit_after - known)
    if unknown:
        raise ParamError("commit_after", f"{unknown[0]!r} is not an operator of the domain "
                                         f"(operators: {', '.join(sorted(known))})")

    def show(atom: tuple[str, tuple[str, ...]]) -> str:
        return format_atom(atom, names=lambda p: predicates[p].name if p in predicates else p,
                           objects=bodies.__getitem__)

    world = ctx.world
    tests = [(atom, predicates[atom[0]].fn, tuple(bodies[a] for a in atom[1]))
             for atom in task.ground_atoms() if atom[0] not in static]
    fixed = frozenset(atom for atom in task.init if atom[0] in static)

    def abstraction(state: Any) -> frozenset[tuple[str, tuple[str, ...]]]:
        return fixed | frozenset(atom for atom, fn, args in tests if fn(world, state, *args))

    def show_operator(op: tuple[str, tuple[str, ...]]) -> str:
        return f"{keys.get(op[0], op[0])}({','.join(bodies[a] for a in op[1])})"

    goal = task.goal
    return PDDLAction(
        name,
        abstraction=abstraction,
        planner=FastDownwardPlanner(task, time_limit_s=params["time_limit"]),
        operators=operators,
        unbuilt=unbuilt,
        goal_check=(lambda atoms: goal.violations(atoms, show=show)) if params["check_goal"]
        else None,
        show_atoms=lambda atoms: describe_atoms(atoms, show=show),
        show_operator=show_operator,
        rounds=params["rounds"],
        abandon_after=params["abandon_after"],
        commit_after=commit_after,
    )


def _text(ctx: BuildContext, value: str, key: str) -> tuple[str, str, bool]:
    """``(text, label, is_file)`` of a ``domain``/``problem`` parameter."""
    if not value.strip():
        raise ParamError(key, "empty: give PDDL text or the name of a .pddl file")
    if not names_file(value):
        return value, key, False
    path = value if os.path.isabs(value) else os.path.join(os.path.dirname(ctx.source), value)
    try:
        with open(path, encoding="utf-8") as fh:
            return fh.read(), path, True
    except FileNotFoundError:
        raise ParamError(key, f"PDDL file not found: {path}") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise ParamError(key, f"cannot read PDDL file {path}: {exc}") from None


def _read(ctx: BuildContext, name: str, params: Mapping[str, Any]) -> Any:
    from hcsp.domains.symbolic.planner import PDDLError, PDDLText, read_task

    texts = {key: _text(ctx, params[key], key) for key in ("domain", "problem")}
    try:
        return read_task(*(PDDLText(text, label) for text, label, _ in texts.values()))
    except PDDLError as exc:
        key = next(k for k, (_, label, _) in texts.items() if label == exc.label)
        _, label, is_file = texts[key]
        where = f"line {exc.line}" if exc.line else "line unknown"
        if is_file:
            raise SceneError(label, where, f"{exc.message} (PDDL {key} of action {name!r} "
                                           f"in {ctx.source})") from None
        raise ParamError(key, f"{where} of the inline PDDL: {exc.message}") from None


def _predicates(ctx: BuildContext, task: Any, static: set[str]) -> dict[str, Any]:
    """PDDL predicate (lower case) -> its geometric definition in the scene's domain
    (the ``static`` ones, read from :init, have none)."""
    known = {sig.name for sig in task.predicates}
    for p in sorted(static - known):
        raise ParamError("static_predicates", f"no predicate {p!r} in the PDDL domain "
                                              f"(known: {', '.join(sorted(known))})")
    out = {}
    for sig in task.predicates:
        if sig.name in static:
            continue
        try:
            pred = geometric_predicate(ctx.domain, sig.name)
        except KeyError as exc:
            raise ParamError("domain", str(exc.args[0])) from None
        if pred.arity != len(sig.params):
            raise ParamError("domain", f"PDDL predicate {pred.name} has {len(sig.params)} "
                                       f"arguments, its geometric definition {pred.arity}")
        out[sig.name] = pred
    return out


def _bodies(ctx: BuildContext, task: Any, explicit: Mapping[str, Any]) -> dict[str, str]:
    """PDDL object (lower case) -> the scene body: ``explicit`` (the ``objects``
    parameter) first, else the body of that name (compared case-insensitively)."""
    names = list(getattr(ctx.world, "bodies", {}))
    given = {str(k).lower(): str(v) for k, v in explicit.items()}
    for obj, body in given.items():
        if obj not in task.objects:
            raise ParamError(f"objects.{obj}", f"no PDDL object {obj!r} in the problem")
        if body not in names:
            raise ParamError(f"objects.{obj}", f"{body!r} is no body of the scene")
    by_lower: dict[str, str] = {}
    for body in names:
        if body.lower() in by_lower:
            raise ParamError("problem", f"bodies {by_lower[body.lower()]!r} and {body!r} differ "
                                        f"only in case: PDDL cannot tell them apart")
        by_lower[body.lower()] = body
    out = {}
    for obj in task.objects:
        if obj in given:
            out[obj] = given[obj]
            continue
        if obj not in by_lower:
            raise ParamError("problem", f"PDDL object {obj!r} is no body of the scene "
                                        f"(bodies: {', '.join(names) or 'none'})")
        out[obj] = by_lower[obj]
    return out


def _template_keys(templates: ActionTemplates, task: Any) -> dict[str, str]:
    """Operator (lower case) -> its template's key as written."""
    known = {op.name for op in task.operators}
    out: dict[str, str] = {}
    for key in templates.names():
        if key.lower() not in known:
            raise SceneError(templates.source, templates.key_path(key),
                             f"no operator {key!r} in the PDDL domain "
                             f"(known: {', '.join(sorted(known))})")
        if key.lower() in out:
            raise SceneError(templates.source, templates.key_path(key),
                             f"a second template for operator {key!r} (also {out[key.lower()]!r})")
        out[key.lower()] = key
    return out


def _ground(templates: ActionTemplates, keys: Mapping[str, str], task: Any,
            bodies: Mapping[str, str]) -> tuple[dict, dict]:
    """Build every grounding of every operator that has a template.

    A grounding that cannot be built is remembered with the reason (a plan
    using it gets a failed edge), unless no grounding of its operator can be:
    then the template itself is wrong and its first error is raised.
    """
    operators: dict[tuple[str, tuple[str, ...]], Action] = {}
    unbuilt: dict[tuple[str, tuple[str, ...]], str] = {}
    for op in task.operators:
        key = keys.get(op.name)
        if key is None:
            for args in op.groundings():
                unbuilt[(op.name, args)] = (f"operator {op.name!r} has no template under "
                                            f"{templates.path}")
            continue
        first: SceneError | None = None
        built = 0
        for args in op.groundings():
            names = [bodies[a] for a in args]
            try:
                operators[(op.name, args)] = templates.build(
                    key, dict(zip(op.params, names, strict=True)),
                    name=f"{key}({','.join(names)})")
                built += 1
            except SceneError as exc:
                unbuilt[(op.name, args)] = str(exc)
                first = first or exc
        if built == 0 and first is not None:
            raise first
    return operators, unbuilt
