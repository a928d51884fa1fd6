"""The scene-file reference, generated from the registries (``docs/reference/scene-files.md``).

:func:`scene_reference` renders, as Markdown, the file format and every registered
domain, action type, predicate, pose sampler and geometric predicate with its
parameters (name, kind, required or default, bounds, doc). The documentation
site's build hook (``docs/hooks/reference.py``) calls it, so the page is made from
the code each time the site is built and cannot drift from it. Whatever plugins
loaded (:mod:`hcsp.scene.plugins`) registered is listed like the built-in types,
marked *from plugin `name`*.

Rendering the pose samplers and geometric predicates imports the manipulation
domain's sampler modules and its predicates (which import pybullet); nothing is
imported until :func:`scene_reference` is called.
"""

from __future__ import annotations

import inspect
import json
from collections.abc import Iterable, Iterator, Mapping
from typing import Any

from hcsp.core.params import ParamSpec
from hcsp.core.registry import (
    ACTIONS,
    DOMAINS,
    GEOMETRIC_PREDICATES,
    PREDICATES,
    GeometricPredicate,
)
from hcsp.scene.plugins import registered_by

FORMAT = """\
A scene is a YAML file holding plain data: the world to build, the action
hierarchy to plan and the planner's defaults. Files are parsed with a YAML
`SafeLoader`; every name in them is looked up in a registry, and nothing in a
file is evaluated or imported. Commented examples: `scenes/gates_3.yaml` and
`scenes/pick_and_place.yaml`.

## Top-level keys

Any key not listed here is an error, at every level of the file.

```yaml
name: gates_3                    # required: a non-empty string
description: Three walls.        # optional: free text
domain:                          # required: which world to build
  type: gates                    #   a registered domain (below)
  params:                        #   its parameters (below)
    walls: 3
    world_seed: 0
hierarchy:                       # required: the root action
  type: repetition               #   a registered action type (below)
  name: traverse                 #   optional, unique in the scene
  params:                        #   the type's plain parameters
    until: passed_all_walls      #     a predicate: a registered name
    max_repeats: 3
  child:                         #   sub-actions sit beside params:
    type: gate_move              #     `child:` one mapping, `children:` a list
    name: move
defaults:                        # optional: how `hcsp plan` runs it
  strategy: mcts                 #   mcts | normalized | random | backtracking
  seed: 0                        #   the planner's seed (not the world's)
  budget: 10000                  #   maximum iterations
  time_limit: null               #   maximum planning seconds, null = none
  parallel: null                 #   schedule of `--workers N`: shortening | tree |
                                 #   tree-ordered, null = by the hierarchy
```

## Actions

An action mapping has the keys `type` (required), `name` (optional), `params`
(an optional mapping) and the sub-action keys its type declares (`children`
for sequence, parallel and automata, `child` for repetition and checkpoint;
they are marked *sub-action* below). An action without a name is named after
its type and position: the root after its type (`repetition`), the others
`type@path`, e.g. `gate_move@child` or `gate_move@children[1]` (`@` is
reserved for these names). Parameters left out take their defaults; required
ones must be given.

Three parameter kinds need a word:

* `predicate`: the name of a registered predicate (below). An `automata`
  rule's `when` (a string) also accepts `always`, a geometric atom such as
  `On(glass, table_2)`, and `not` before either.
* `templates` (the `pddl` action's `operators`): operator name → an action
  mapping whose strings may hold the operator's parameters as `{param}`
  placeholders (`{{` and `}}` for literal braces). Every type-consistent
  grounding is validated and built when the scene loads, like any
  sub-action, and named after it, e.g. `GraspBlock(C)`. PDDL objects are the
  scene's bodies, compared case-insensitively.
* `mapping` with a sampler's parameters (`sampled_pose_set`'s `args`): its
  keys are the parameters of the pose sampler named by `sampler` (below).

A string parameter may name something of the scene (the *refers to* note):
`movable` a movable object, `static` a static body, `body` any body, `frame`
`world` or a body, `sampler` a pose sampler, `planner` an OMPL geometric
planner, `file` a file relative to the scene file's folder (or inline text).
In the manipulation domain a static body whose model is `assets:bin` (any
`scale` and yaw) is a container, for `above_container` and `drop_into`.

## Errors

Problems raise `SceneError` (`hcsp/core/errors.py`), whose message is one line
naming the file and the key path, e.g. `scenes/x.yaml: hierarchy.children[1].type:
unknown action type 'foo' (known: automata, checkpoint, ...)`. `hcsp plan`
prints it and exits 2, without a traceback.

## From Python

```python
from hcsp.scene import load_scene

scene = load_scene("scenes/gates_3.yaml")
planner = scene.planner(strategy="mcts", seed=1)
result = planner.run(budget=scene.defaults.budget, until_solved=True)
```
"""


def scene_reference() -> str:
    """The whole scene-file reference page, as Markdown."""
    samplers = pose_samplers()
    geometric = geometric_predicates()
    parts = [
        "# Scene files\n",
        "*Generated from the registries when the site is built "
        "(`hcsp/scene/reference.py`).*\n",
        FORMAT,
        "## Domains\n",
        "`domain.type` names one of these; `domain.params` holds its parameters.\n",
    ]
    for domain in DOMAINS:
        parts.append(_entry(domain.name, domain.doc, domain.params,
                            note=_plugin_note("domain", domain.name)))
    parts.append("## Action types\n")
    parts.append("`type` of an action mapping. *Meta* actions decide what comes next "
                 "from a state; *primitive* ones sample a state and plan the edge to it.\n")
    for action in ACTIONS:
        scope = f"domain `{action.domain}`" if action.domain else "every domain"
        role = "primitive" if action.primitive else "meta action"
        parts.append(_entry(action.name, action.doc, action.params,
                            note=f"{role}, {scope}" + _plugin_note("action type", action.name,
                                                                  ", ")))
    parts.append("## Predicates\n")
    parts.append("Named goal tests, for `repetition`'s `until` and `automata` rules.\n")
    parts.append(_table(("predicate", "domain", "what it tests"),
                        ((_code(p.name), _code(p.domain) if p.domain else "every domain",
                          _text(p.doc + _plugin_note("predicate", p.name, " ")))
                         for p in PREDICATES)))
    parts.append("## Pose samplers\n")
    parts.append("For `sampled_pose_set` (`sampler:` and its `args:`). A *hand* sampler "
                 "proposes a tool pose, a *base* sampler a planar base pose (x, y, θ).\n")
    for sampler in samplers:
        parts.append(_entry(sampler.name, sampler.doc, sampler.params,
                            note=f"{sampler.kind} sampler, domain `manipulation`"
                            + _plugin_note("pose sampler", sampler.name, ", "),
                            heading="`args`"))
    parts.append("## Geometric predicates\n")
    parts.append("They decide PDDL predicates (`pddl` action) and atoms such as "
                 "`On(glass, table_2)` in `automata` rules from a state's geometry; "
                 "arguments are body names, and names compare case-insensitively.\n")
    parts.append(_table(("predicate", "domain", "arguments", "what it tests"),
                        ((_code(f"{g.name}({', '.join(arguments(g))})"), _code(g.domain),
                          ", ".join(_code(a) for a in arguments(g)), _text(g.doc))
                         for g in geometric)))
    return "\n".join(parts)


def pose_samplers() -> list[Any]:
    """Every registered pose sampler (``SamplerType``), by name, all modules loaded."""
    from hcsp.domains.manipulation import (  # noqa: F401 (they register their samplers)
        samplers_affordances,
        samplers_blocks,
        samplers_containers,
        samplers_table,
    )
    from hcsp.domains.manipulation.samplers import SAMPLERS

    return [SAMPLERS[name] for name in sorted(SAMPLERS)]


def geometric_predicates() -> list[GeometricPredicate]:
    """Every domain's geometric predicates (loaded first), by domain and name."""
    for domain in DOMAINS:
        if domain.load_predicates is not None:
            domain.load_predicates()
    return [GEOMETRIC_PREDICATES[key] for key in sorted(GEOMETRIC_PREDICATES)]


def arguments(predicate: GeometricPredicate) -> list[str]:
    """The argument names of a geometric predicate: its function's parameters after
    ``(world, state)``, or ``a``, ``b``, ... when the function takes ``*names``."""
    try:
        params = list(inspect.signature(predicate.fn).parameters.values())[2:]
    except (TypeError, ValueError):
        params = []
    names = [p.name for p in params if p.kind is p.POSITIONAL_OR_KEYWORD]
    if len(names) != predicate.arity:
        names = [chr(ord("a") + i) for i in range(predicate.arity)]
    return names


def param_paths(specs: Iterable[ParamSpec], prefix: str = "") -> Iterator[tuple[str, ParamSpec]]:
    """``(path, spec)`` for each parameter and, depth first, its fields: a ``record``'s
    field ``f`` of ``p`` is ``p.f``, a ``records`` entry's ``p[].f``."""
    for spec in specs:
        path = f"{prefix}{spec.name}"
        yield path, spec
        if spec.fields:
            inner = f"{path}[]." if spec.kind == "records" else f"{path}."
            yield from param_paths(spec.fields, inner)


# -- rendering --------------------------------------------------------------


def _plugin_note(kind: str, name: str, sep: str = "") -> str:
    """``"{sep}from plugin `x`"`` when plugin ``x`` registered ``name``, else ""."""
    plugin = registered_by(kind, name)
    return f"{sep}from plugin `{plugin}`" if plugin else ""


def _entry(name: str, doc: str, params: Iterable[ParamSpec], *, note: str = "",
           heading: str = "parameters") -> str:
    lines = [f"### `{name}`\n"]
    if note:
        lines.append(f"*{note}*\n")
    if doc:
        lines.append(_text(doc) + "\n")
    rows = [_row(path, spec) for path, spec in param_paths(params)]
    if rows:
        lines.append(_table((heading, "kind", "required / default", "bounds", "doc"), rows))
    else:
        lines.append("No parameters.\n")
    return "\n".join(lines)


def _row(path: str, spec: ParamSpec) -> tuple[str, ...]:
    return (_code(path), _kind(spec), _default(spec), _bounds(spec), _text(spec.doc))


def _kind(spec: ParamSpec) -> str:
    kind = spec.kind
    if kind == "action":
        text = "sub-action (`child:`)"
    elif kind == "actions":
        text = f"sub-actions (`{spec.name}:`, a list)"
    elif kind == "choice":
        text = "choice: " + ", ".join(_code(c) for c in spec.choices)
    elif kind in ("vector", "vectors") and spec.length is not None:
        text = f"{kind} of {spec.length}"
        if spec.scalar and kind == "vector":
            text = f"number or {text}"
    else:
        text = kind
    if spec.ref:
        ref = spec.ref.split(":", 1)
        what = f"the parameters of `{ref[1]}`" if ref[0] == "args" else ref[0]
        text += f", refers to {what}"
    if spec.nullable:
        text += ", or `null`"
    return text


def _default(spec: ParamSpec) -> str:
    if spec.required:
        return "required"
    if spec.structural:
        return "optional"
    return _code(_yaml(spec.default))


def _bounds(spec: ParamSpec) -> str:
    low, high = spec.minimum, spec.maximum
    if low is None and high is None:
        return ""
    what = {"actions": "entries ", "vectors": "vectors ", "records": "entries ",
            "vector": "each entry "}.get(spec.kind, "")
    if low is not None and high is not None:
        left = "(" if spec.exclusive_minimum else "["
        return f"{what}in {left}{_num(low)}, {_num(high)}]"
    if low is not None:
        return f"{what}{'>' if spec.exclusive_minimum else '≥'} {_num(low)}"
    return f"{what}≤ {_num(high)}"  # type: ignore[arg-type]


def _num(x: float) -> str:
    return str(int(x)) if float(x).is_integer() else f"{x:.6g}"


def _yaml(value: Any) -> str:
    """Plain data as one line of YAML (flow style, JSON-compatible)."""
    if isinstance(value, float):
        return _num(value) if not value.is_integer() else repr(value)
    if isinstance(value, list | tuple):
        return "[" + ", ".join(_yaml(v) for v in value) + "]"
    if isinstance(value, Mapping):
        return "{" + ", ".join(f"{k}: {_yaml(v)}" for k, v in value.items()) + "}"
    if isinstance(value, str) and value:
        return value
    return json.dumps(value)


def _code(text: str) -> str:
    return f"`{text}`"


def _text(text: str) -> str:
    """Prose for a table cell: ``|`` escaped, ``<``/``>`` escaped outside code spans."""
    pieces = text.replace("\n", " ").split("`")
    for i in range(0, len(pieces), 2):  # even pieces are outside backticks
        pieces[i] = pieces[i].replace("<", "&lt;").replace(">", "&gt;")
    return "`".join(pieces).replace("|", "\\|")


def _table(header: tuple[str, ...], rows: Iterable[tuple[str, ...]]) -> str:
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    lines.extend("| " + " | ".join(row) + " |" for row in rows)
    return "\n".join(lines) + "\n"
