"""The generated scene-file reference covers every registration: each domain, action
type, predicate, pose sampler and geometric predicate, with each of its parameters."""

from __future__ import annotations

import re

import pytest

from hcsp.core.registry import ACTIONS, DOMAINS, GEOMETRIC_PREDICATES, PREDICATES
from hcsp.scene.reference import (
    arguments,
    geometric_predicates,
    param_paths,
    pose_samplers,
    scene_reference,
)


@pytest.fixture(scope="module")
def page() -> str:
    return scene_reference()


def section(page: str, name: str, after: str) -> str:
    """The text under ``### `name``` in the ``## after`` part, up to the next heading."""
    part = page[page.index(f"\n## {after}\n"):]
    start = part.index(f"\n### `{name}`\n")
    rest = part[start + 1:]
    end = re.search(r"\n#{2,3} ", rest)
    return rest[: end.start()] if end else rest


def assert_params_listed(text: str, specs: object, owner: str) -> None:
    for path, _ in param_paths(specs):  # type: ignore[arg-type]
        assert f"| `{path}` |" in text, f"{owner}: parameter {path} not documented"


def test_every_domain_and_its_parameters(page: str) -> None:
    assert len(DOMAINS) >= 2
    for domain in DOMAINS:
        assert_params_listed(section(page, domain.name, "Domains"), domain.params, domain.name)


def test_every_action_type_and_its_parameters(page: str) -> None:
    assert {"sequence", "parallel", "repetition", "checkpoint", "automata", "pddl",
            "gate_move", "sampled_pose_set", "slide", "drop_into"} <= set(ACTIONS.names())
    for action in ACTIONS:
        text = section(page, action.name, "Action types")
        assert_params_listed(text, action.params, action.name)
        if not action.params:
            assert "No parameters." in text


def test_every_predicate(page: str) -> None:
    part = page[page.index("\n## Predicates\n"):page.index("\n## Pose samplers\n")]
    for predicate in PREDICATES:
        assert f"| `{predicate.name}` |" in part, predicate.name


def test_every_pose_sampler_and_its_args(page: str) -> None:
    from hcsp.domains.manipulation.samplers import SAMPLERS

    samplers = pose_samplers()
    assert [s.name for s in samplers] == sorted(SAMPLERS)
    assert {"side_grasp", "block_top_grasp", "plate_edge_grasp", "above_container"} <= set(
        SAMPLERS)
    for sampler in samplers:
        assert sampler.params, sampler.name
        assert_params_listed(section(page, sampler.name, "Pose samplers"), sampler.params,
                             sampler.name)


def test_every_geometric_predicate_and_its_arguments(page: str) -> None:
    listed = geometric_predicates()
    assert len(listed) == len(GEOMETRIC_PREDICATES) >= 5
    part = page[page.index("\n## Geometric predicates\n"):]
    for predicate in GEOMETRIC_PREDICATES.values():
        args = arguments(predicate)
        assert len(args) == predicate.arity
        assert f"| `{predicate.name}({', '.join(args)})` | `{predicate.domain}` |" in part


def test_parameter_details_are_rendered(page: str) -> None:
    walls = section(page, "gates", "Domains")
    assert "| `walls` | int | required | ≥ 1 | number of walls to cross |" in walls
    assert "| `gate_fraction` | float | `0.2` | in (0, 1] |" in walls
    manipulation = section(page, "manipulation", "Domains")
    assert "| `bodies[].urdf` |" in manipulation and "| `motion.range` |" in manipulation
    assert "&lt;path&gt;" in manipulation  # no raw HTML from the docs


def test_the_file_format_is_on_the_page(page: str) -> None:
    for key in ("name:", "description:", "domain:", "hierarchy:", "defaults:"):
        assert key in page
