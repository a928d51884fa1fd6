"""Form fields generated from parameter schemas (:class:`hcsp.scene.ParamSpec`).

:func:`fields_for` turns an action's registered parameters into a list of
:class:`Field` — which widget, which choices, the value shown — with no
per-type code: the kind (``int``, ``float``, ``bool``, ``choice``,
``predicate``, ``str``, vectors, mappings, ...) picks the widget, and a
string's ``ref`` (``movable``, ``static``, ``body``, ``frame``, ``sampler``,
``planner``, ``configuration``) fills a dropdown with the world's bodies, the
registered samplers and planners, or the robot's named configurations. A
``mapping`` whose ``ref`` is ``args:<param>`` is expanded into the fields of
the sampler its sibling ``<param>`` names (``args.target``,
``args.distance_min``, ...). Kinds without a natural widget (vectors, records,
templates) are edited as one line of YAML (flow style),
read with :func:`yaml.safe_load`, so only plain data gets in.

Nothing here imports viser: :mod:`hcsp_app.builder.panel` renders the fields.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any, Literal

import yaml

from hcsp.scene import PREDICATES, ParamSpec, Scene
from hcsp_app.builder.model import ActionNode, EditError, plain_specs

Widget = Literal["int", "float", "bool", "choice", "text", "number_text", "yaml"]
#: the dropdown entry meaning "leave it out: the default applies".
UNSET = "(default)"


@dataclass(frozen=True)
class FieldContext:
    """What references can name in the scene being edited."""

    domain: str
    bodies: tuple[str, ...] = ()
    movable: tuple[str, ...] = ()
    samplers: dict[str, tuple[ParamSpec, ...]] | None = None
    planners: tuple[str, ...] = ()
    predicates: tuple[str, ...] = ()
    #: the robot's named configurations, then ``configs`` (an explicit list)
    configurations: tuple[str, ...] = ()

    @classmethod
    def of(cls, scene: Scene) -> FieldContext:
        """The context of a loaded scene (its world's bodies, the registries)."""
        world = scene.world
        bodies = tuple(getattr(world, "bodies", {}) or ())
        movable = tuple(getattr(world, "movable", ()) or ())
        samplers: dict[str, tuple[ParamSpec, ...]] = {}
        planners: tuple[str, ...] = ()
        configurations: tuple[str, ...] = ()
        if scene.domain == "manipulation":
            from hcsp.domains.manipulation import samplers_blocks  # noqa: F401 (registers samplers)
            from hcsp.domains.manipulation.motion import planner_table
            from hcsp.domains.manipulation.samplers import SAMPLERS

            samplers = {n: SAMPLERS[n].params for n in sorted(SAMPLERS)}
            planners = tuple(sorted(planner_table()))
            configurations = (*world.robot.configurations, "configs")
        preds = tuple(p.name for p in PREDICATES if p.domain in (None, scene.domain))
        return cls(scene.domain, bodies, movable, samplers, planners, preds, configurations)

    def choices(self, ref: str) -> tuple[str, ...] | None:
        """The names a ``ref`` string may take (None: not a reference)."""
        static = tuple(b for b in self.bodies if b not in self.movable)
        table = {
            "movable": self.movable,
            "static": static,
            "body": self.bodies,
            "frame": ("world", *self.bodies),
            "sampler": tuple(self.samplers or ()),
            "planner": self.planners,
            "configuration": self.configurations,
        }
        return table.get(ref)


@dataclass(frozen=True)
class Field:
    """One input of the parameter form.

    Attributes:
        key: where the value lives in ``params`` (``("opening",)``,
            ``("args", "target")``).
        spec: its schema.
        widget: how it is edited.
        value: what the input shows (the given value, else the default).
        given: the value is in the file (else the default applies).
        options: the dropdown's entries (``widget == "choice"``).
    """

    key: tuple[str, ...]
    spec: ParamSpec
    widget: Widget
    value: Any
    given: bool
    options: tuple[str, ...] = ()

    @property
    def label(self) -> str:
        """The GUI label: the key path, e.g. ``args.target``."""
        return ".".join(self.key)

    @property
    def hint(self) -> str:
        """The schema's doc, its bounds and whether a value is required."""
        s = self.spec
        parts = [s.doc] if s.doc else []
        lo = "" if s.minimum is None else f"{'>' if s.exclusive_minimum else '>='} {s.minimum}"
        hi = "" if s.maximum is None else f"<= {s.maximum}"
        if s.kind in ("int", "float") and (lo or hi):
            parts.append(" and ".join(p for p in (lo, hi) if p))
        parts.append("required" if s.required else f"default: {_show(s.default)}")
        if self.widget == "yaml":
            parts.append("YAML, e.g. [0.5, 0.25, 0.6, 0, 0, 0]")
        return "; ".join(parts)

    def text(self) -> str:
        """The value as the text input shows it (``text``/``number_text``/``yaml``)."""
        if self.value is None:
            return ""
        if self.widget == "yaml":
            return yaml.safe_dump(self.value, default_flow_style=True, width=math.inf).strip()
        return str(self.value)


def _show(value: Any) -> str:
    return "null" if value is None else yaml.safe_dump(
        value, default_flow_style=True, width=math.inf).strip().removesuffix("\n...")


def _widget(spec: ParamSpec, ctx: FieldContext, options: tuple[str, ...] | None) -> Widget:
    nullable = spec.nullable or (spec.default is None and not spec.required)
    if spec.kind in ("choice", "predicate") or options is not None:
        return "choice"
    if spec.kind == "bool":
        return "choice" if nullable else "bool"
    if spec.kind in ("int", "float"):
        return "number_text" if nullable else spec.kind  # type: ignore[return-value]
    if spec.kind == "str":
        return "text"
    return "yaml"


def _options(spec: ParamSpec, ctx: FieldContext, value: Any) -> tuple[str, ...] | None:
    if spec.kind == "choice":
        opts: tuple[str, ...] | None = spec.choices
    elif spec.kind == "predicate":
        opts = ctx.predicates
    elif spec.kind == "bool":
        opts = ("true", "false")
    elif spec.kind == "str" and spec.ref:
        opts = ctx.choices(spec.ref)
    else:
        return None
    if opts is None:
        return None
    out = list(opts)
    if spec.nullable or (spec.default is None and not spec.required) or spec.kind == "bool":
        out.insert(0, UNSET)
    shown = choice_text(spec, value)
    if shown not in out:  # a value the world no longer offers: still shown (and invalid)
        out.append(shown)
    return tuple(out)


def choice_text(spec: ParamSpec, value: Any) -> str:
    """A value as its dropdown entry."""
    if value is None:
        return UNSET
    if isinstance(value, bool):
        return "true" if value else "false"
    return str(value)


def _field(key: tuple[str, ...], spec: ParamSpec, given: Mapping[str, Any],
           ctx: FieldContext) -> Field:
    name = key[-1]
    present = name in given
    value = given[name] if present else spec.default
    options = _options(spec, ctx, value)
    widget = _widget(spec, ctx, options)
    return Field(key, spec, widget, value, present, options or ())


def sub_schema(spec: ParamSpec, params: Mapping[str, Any],
               ctx: FieldContext) -> tuple[ParamSpec, ...] | None:
    """The fields of an ``args:<param>`` mapping (None: not one, or nothing named yet)."""
    if spec.kind != "mapping" or not spec.ref.startswith("args:"):
        return None
    named = params.get(spec.ref.split(":", 1)[1])
    return (ctx.samplers or {}).get(named) if isinstance(named, str) else None


def fields_for(node: ActionNode, ctx: FieldContext) -> list[Field]:
    """The parameter form of ``node``: one field per parameter, sampler args expanded."""
    out: list[Field] = []
    for spec in plain_specs(node.type):
        sub = sub_schema(spec, node.params, ctx)
        if sub is not None:
            given = node.params.get(spec.name)
            given = given if isinstance(given, Mapping) else {}
            out += [_field((spec.name, s.name), s, given, ctx) for s in sub]
        else:
            out.append(_field((spec.name,), spec, node.params, ctx))
    return out


def parse(field: Field, raw: Any) -> tuple[bool, Any]:
    """What an input's new value means: ``(True, value)`` to set, ``(False, None)`` to unset.

    Raises:
        EditError: text that is not a number or not YAML (one line).
    """
    w = field.widget
    if w == "choice":
        if raw == UNSET:
            return False, None
        if field.spec.kind == "bool":
            return True, raw == "true"
        return True, raw
    if w == "bool":
        return True, bool(raw)
    if w == "int":
        return True, int(raw) if float(raw).is_integer() else float(raw)
    if w == "float":
        return True, float(raw)
    text = str(raw).strip()
    if w == "text":
        return True, str(raw)
    if not text:
        return False, None
    if w == "number_text":
        try:
            number = float(text)
        except ValueError:
            raise EditError(f"{field.label}: expected a number, got {text!r}") from None
        return True, int(number) if field.spec.kind == "int" and number.is_integer() else number
    if field.spec.kind in ("vector", "vectors") and not text.startswith("["):
        text = f"[{text}]"  # "0.5, 0.25, 0.6" is a vector too
    try:
        return True, yaml.safe_load(text)  # plain data only
    except yaml.YAMLError as exc:
        first = str(exc).splitlines()[0]
        raise EditError(f"{field.label}: not valid YAML ({first})") from None


def starter_value(spec: ParamSpec, ctx: FieldContext) -> Any:
    """A value a new action starts with for a required parameter (then edited)."""
    if spec.default is not None:
        return spec.default
    kind = spec.kind
    if kind == "choice":
        return spec.choices[0]
    if kind == "predicate":
        return ctx.predicates[0] if ctx.predicates else ""
    if kind == "str":
        opts = ctx.choices(spec.ref) if spec.ref else None
        return opts[0] if opts else ""
    if kind in ("int", "float"):
        low = spec.minimum if spec.minimum is not None else 0
        return int(low) if kind == "int" else float(low)
    if kind == "bool":
        return False
    if kind == "vector":
        return [0.0] * (spec.length or 6)
    if kind in ("vectors", "records"):
        return []
    return {}


def starter_params(type_name: str, ctx: FieldContext) -> dict[str, Any]:
    """The required parameters of a new ``type_name`` action, with starter values."""
    out: dict[str, Any] = {}
    for spec in plain_specs(type_name):
        if spec.required:
            out[spec.name] = starter_value(spec, ctx)
    for spec in plain_specs(type_name):
        sub = sub_schema(spec, out, ctx)
        if sub is not None:
            out[spec.name] = {s.name: starter_value(s, ctx) for s in sub if s.required}
    return out


def apply_field(node: ActionNode, field: Field, raw: Any, ctx: FieldContext) -> dict[str, Any]:
    """``node``'s params after the input ``field`` reads ``raw`` (node is not changed).

    Choosing another sampler restarts its ``args`` with the new sampler's
    required ones, keeping the values of keys both samplers have.

    Raises:
        EditError: the input's text cannot be read.
    """
    params = dict(node.params)
    keep, value = parse(field, raw)
    head = field.key[0]
    if len(field.key) == 2:
        sub = dict(params.get(head) or {})
        if keep:
            sub[field.key[1]] = value
        else:
            sub.pop(field.key[1], None)
        params[head] = sub
    elif keep:
        params[head] = value
    else:
        params.pop(head, None)
    for spec in plain_specs(node.type):  # a mapping whose schema this field names
        if spec.ref == f"args:{head}" and keep and value != node.params.get(head):
            fresh = sub_schema(spec, params, ctx) or ()
            old = params.get(spec.name) or {}
            names = {s.name for s in fresh}
            args = {k: v for k, v in old.items() if k in names}
            for s in fresh:
                if s.required and s.name not in args:
                    args[s.name] = starter_value(s, ctx)
            params[spec.name] = args
    return params
