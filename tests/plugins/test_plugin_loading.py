"""Loading plugins in-process: what they register, all or nothing, undone on unload,
documented in the scene reference (the builder: tests/app/test_plugin_builder.py)."""

from __future__ import annotations

import itertools
from collections.abc import Iterator
from pathlib import Path

import pytest

from hcsp.core.registry import ACTIONS, PREDICATES
from hcsp.scene.plugins import (
    PluginError,
    load_plugin,
    loaded_plugins,
    plugin_targets,
    registered_by,
    unload_plugin,
)
from hcsp.scene.reference import scene_reference
from tests.plugins.conftest import example_plugin_loaded

_names = itertools.count()

GOOD = '''
from hcsp.core.action import Action
from hcsp.core.predicate import Predicate
from hcsp.core.registry import register_action, register_predicate

@register_action("{p}_wave", doc="Wave (a test plugin's action).")
def build(ctx, name, params):
    raise AssertionError

@register_predicate("{p}_never", doc="Never true.")
def never(ctx):
    return Predicate("{p}_never", lambda s: False)
'''


@pytest.fixture
def plugin_dir(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Iterator[Path]:
    monkeypatch.syspath_prepend(str(tmp_path))
    before = plugin_targets()
    yield tmp_path
    for target in plugin_targets():
        if target not in before:
            unload_plugin(target)


def module(folder: Path, body: str) -> str:
    name = f"plug_zz{next(_names)}"
    (folder / f"{name}.py").write_text(body.replace("{p}", name))
    return name


def test_a_plugin_registers_and_unloading_takes_it_back(plugin_dir: Path) -> None:
    name = module(plugin_dir, GOOD)
    plugin = load_plugin(name)
    assert plugin.registered == (("action type", f"{name}_wave"), ("predicate", f"{name}_never"))
    assert f"{name}_wave" in ACTIONS and f"{name}_never" in PREDICATES
    assert registered_by("action type", f"{name}_wave") == name
    assert registered_by("action type", "grasp") is None  # built in
    assert load_plugin(name) is plugin  # loading again does nothing
    assert name in plugin_targets() and plugin in loaded_plugins()
    unload_plugin(name)
    assert f"{name}_wave" not in ACTIONS and f"{name}_never" not in PREDICATES
    assert name not in plugin_targets()
    assert load_plugin(name).registered == plugin.registered  # it runs again


def test_a_failing_plugin_leaves_nothing_behind(plugin_dir: Path) -> None:
    name = module(plugin_dir, GOOD + '\nfrom hcsp.core.registry import register_action\n'
                  '@register_action("grasp")\ndef again(ctx, name, params):\n    pass\n')
    actions, predicates = ACTIONS.names(), PREDICATES.names()
    grasp = ACTIONS.get("grasp")
    with pytest.raises(PluginError, match=rf"^plugin '{name}': registers a name twice: "
                                          r"action type 'grasp' is already registered$"):
        load_plugin(name)
    assert ACTIONS.names() == actions and PREDICATES.names() == predicates
    assert ACTIONS.get("grasp") is grasp
    assert name not in plugin_targets()


def test_replace_true_overrides_a_built_in_until_unloaded(plugin_dir: Path) -> None:
    name = module(plugin_dir, 'from hcsp.core.registry import register_action\n'
                  '@register_action("hand", doc="Mine.", replace=True)\n'
                  'def build(ctx, name, params):\n    raise AssertionError\n')
    built_in = ACTIONS.get("hand")
    load_plugin(name)
    assert ACTIONS.get("hand").doc == "Mine." and registered_by("action type", "hand") == name
    unload_plugin(name)
    assert ACTIONS.get("hand") is built_in


def test_a_callable_target_is_called(plugin_dir: Path) -> None:
    name = module(plugin_dir, "def register():\n" + "".join(
        "    " + line + "\n" for line in GOOD.strip().splitlines()))
    assert f"{name}_wave" not in ACTIONS  # importing alone registers nothing
    plugin = load_plugin(f"{name}:register")
    assert ("action type", f"{name}_wave") in plugin.registered
    with pytest.raises(PluginError, match="has no attribute 'nope'"):
        load_plugin(f"{name}:nope")


@pytest.fixture(scope="module")
def example_plugin() -> Iterator[None]:
    yield from example_plugin_loaded()


def test_the_reference_lists_plugin_types_like_built_in_ones(example_plugin: None) -> None:
    page = scene_reference()
    lift = page[page.index("\n### `lift`\n"):]
    lift = lift[: lift.index("\n### ", 5)]
    assert "*primitive, domain `manipulation`, from plugin `hcsp_example_plugin`*" in lift
    for param in ("object", "height_min", "height_max", "step"):
        assert f"| `{param}` |" in lift
    ring = page[page.index("\n### `ring_grasp`\n"):]
    assert "hand sampler, domain `manipulation`, from plugin `hcsp_example_plugin`" in ring
    assert "| `count` |" in ring
    grasp = page[page.index("\n### `grasp`\n"):]
    assert "plugin" not in grasp[: grasp.index("\n### ", 5)]
    unload_plugin("hcsp_example_plugin")
    try:
        assert "\n### `lift`\n" not in scene_reference()
    finally:
        load_plugin("hcsp_example_plugin")

