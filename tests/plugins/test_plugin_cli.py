"""Plugins through the real command line: the example plugin's scene solves with its
entry point; a plugin that fails, or registers a taken name, is one line and exit 2."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from tests.cli_runner import run_hcsp
from tests.plugins.conftest import LIFT_SCENE, PLUGIN_SRC, plugin_env


def one_line(stderr: str) -> str:
    lines = stderr.strip().splitlines()
    assert len(lines) == 1, stderr
    assert "Traceback" not in stderr
    return lines[0]


def write_plugin(folder: Path, name: str, body: str) -> Path:
    folder.mkdir(parents=True, exist_ok=True)
    (folder / f"{name}.py").write_text(body)
    return folder


def test_the_example_plugins_scene_solves_through_its_entry_point(
        example_plugin_site: Path | None, tmp_path: Path) -> None:
    out = run_hcsp("plan", LIFT_SCENE, "--seed", "1", "--json", tmp_path / "r.json",
                   env=plugin_env(example_plugin_site))
    assert out.returncode == 0, out.stdout + out.stderr
    assert "solved      yes" in out.stdout
    assert "lift_glass/reach_glass" in out.stdout and "lift_glass/lift_up" in out.stdout
    nodes = json.loads((tmp_path / "r.json").read_text())["solution_nodes"]
    assert nodes[-1]["action_path"][-1] == "lift_up"
    before, after = nodes[-2]["state"], nodes[-1]["state"]
    assert after["attachments"] and before["attachments"]  # held while lifted
    rise = after["parts"]["glass"][2] - before["parts"]["glass"][2]
    assert 0.06 - 1e-3 <= rise <= 0.12 + 1e-3, rise  # the scene's height range


def test_without_entry_points_the_scene_names_unknown_types(
        example_plugin_site: Path | None) -> None:
    out = run_hcsp("plan", LIFT_SCENE, env=plugin_env(example_plugin_site,
                                                      HCSP_NO_PLUGINS="1"))
    assert out.returncode == 2
    line = one_line(out.stderr)
    assert "lift_glass.yaml" in line and ("'lift'" in line or "'ring_grasp'" in line), line


def test_plugin_by_name_from_the_source_folder(tmp_path: Path) -> None:
    """--plugin MODULE with the package on PYTHONPATH only (not installed): the same."""
    env = plugin_env(PLUGIN_SRC, HCSP_NO_PLUGINS="1")
    out = run_hcsp("plan", LIFT_SCENE, "--seed", "1", "--plugin", "hcsp_example_plugin",
                   env=env)
    assert out.returncode == 0, out.stdout + out.stderr
    assert "lift_glass/lift_up" in out.stdout


def test_a_plugin_that_cannot_be_imported_is_one_line(tmp_path: Path) -> None:
    out = run_hcsp("plan", "scenes/gates_3.yaml", "--plugin", "no_such_plugin_zz")
    assert out.returncode == 2
    line = one_line(out.stderr)
    assert line.startswith("hcsp: error: plugin 'no_such_plugin_zz': cannot import"), line
    assert out.stdout == ""


@pytest.mark.parametrize(("body", "expected"), [
    ("import no_such_dependency_zz\n",
     "cannot import: ModuleNotFoundError: No module named 'no_such_dependency_zz'"),
    ("raise RuntimeError('the plugin is broken\\nsecond line')\n",
     "failed: RuntimeError: the plugin is broken"),
])
def test_a_plugin_raising_on_import_is_one_line(tmp_path: Path, body: str,
                                                expected: str) -> None:
    folder = write_plugin(tmp_path / "p", "broken_plugin_zz", body)
    out = run_hcsp("plan", "scenes/gates_3.yaml", "--plugin", "broken_plugin_zz",
                   env=plugin_env(folder))
    assert out.returncode == 2
    assert one_line(out.stderr) == f"hcsp: error: plugin 'broken_plugin_zz': {expected}"


DUPLICATE_ACTION = '''
from hcsp.core.registry import register_action

@register_action("zz_first_ok", doc="registered before the clash")
def build_ok(ctx, name, params):
    raise AssertionError

@register_action("grasp", doc="a second grasp")
def build_grasp(ctx, name, params):
    raise AssertionError
'''

DUPLICATE_SAMPLER = '''
from hcsp.domains.manipulation.samplers import register_sampler

@register_sampler("block_top_grasp", kind="hand", doc="a second one")
def sampler(mw, state, rng, params):
    raise AssertionError
'''


@pytest.mark.parametrize(("command", "body", "what"), [
    (("plan", "scenes/gates_3.yaml"), DUPLICATE_ACTION, "action type 'grasp'"),
    # a built-in sampler registered lazily (on first use) is refused as early
    (("plan", "scenes/gates_3.yaml"), DUPLICATE_SAMPLER, "pose sampler 'block_top_grasp'"),
    (("app", "scenes/gates_3.yaml", "--port", "0"), DUPLICATE_ACTION, "action type 'grasp'"),
    (("bench", "pick-place", "--trials", "1"), DUPLICATE_ACTION, "action type 'grasp'"),
])
def test_a_plugin_registering_a_taken_name_is_one_line_naming_both(
        tmp_path: Path, command: tuple[str, ...], body: str, what: str) -> None:
    folder = write_plugin(tmp_path / "p", "dup_plugin_zz", body)
    out = run_hcsp(*command, "--plugin", "dup_plugin_zz", env=plugin_env(folder), timeout=60)
    assert out.returncode == 2, out.stdout + out.stderr
    assert one_line(out.stderr) == (
        f"hcsp: error: plugin 'dup_plugin_zz': registers a name twice: {what} is already "
        "registered")


def test_two_plugins_registering_one_name(tmp_path: Path) -> None:
    body = ('from hcsp.core.registry import register_predicate\n'
            '@register_predicate("zz_twice")\n'
            'def build(ctx):\n    raise AssertionError\n')
    folder = write_plugin(tmp_path / "p", "first_zz", body)
    write_plugin(folder, "second_zz", body)
    out = run_hcsp("plan", "scenes/gates_3.yaml", "--plugin", "first_zz", "--plugin",
                   "second_zz", env=plugin_env(folder))
    assert out.returncode == 2
    assert one_line(out.stderr) == ("hcsp: error: plugin 'second_zz': registers a name "
                                    "twice: predicate 'zz_twice' is already registered")


@pytest.mark.slow
def test_parallel_workers_load_the_plugins_too(example_plugin_site: Path | None) -> None:
    """Spawned workers build the scene themselves: they load the same plugins first."""
    env = plugin_env(example_plugin_site)
    out = run_hcsp("plan", LIFT_SCENE, "--seed", "1", "--workers", "2", env=env)
    assert out.returncode == 0, out.stdout + out.stderr
    assert "lift_glass/lift_up" in out.stdout
