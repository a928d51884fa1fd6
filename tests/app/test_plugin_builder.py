"""The builder offers a plugin's types like built-in ones: it reads the registries."""

from __future__ import annotations

from collections.abc import Iterator

import pytest

from hcsp.domains.manipulation.samplers import SAMPLERS
from tests.app.conftest import WorkbenchFactory
from tests.plugins.conftest import LIFT_SCENE, example_plugin_loaded


@pytest.fixture(scope="module")
def example_plugin() -> Iterator[None]:
    yield from example_plugin_loaded()


def test_the_builder_offers_the_plugins_action_and_sampler(
        example_plugin: None, workbench: WorkbenchFactory) -> None:
    from hcsp_app.builder.fields import FieldContext
    from hcsp_app.builder.panel import palette

    assert "ring_grasp" in SAMPLERS and "lift" in palette("manipulation")
    assert "lift" not in palette("gates")  # a manipulation type only
    bench = workbench(LIFT_SCENE, project_dir=LIFT_SCENE.parent)
    assert "lift" in bench.builder.type_menu.options
    assert "ring_grasp" in FieldContext.of(bench.session.scene).samplers
    assert [n.type for n in bench.builder.draft.hierarchy][-1] == "lift"
