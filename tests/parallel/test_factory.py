"""One factory for every driver: the schedule ``--workers N`` picks per scene, the
settings each schedule takes, and the one protocol both drivers keep."""

from __future__ import annotations

import inspect
from dataclasses import fields

import pytest

from hcsp.parallel import (
    MODES,
    Driver,
    DriverResult,
    LocalBackend,
    SceneSpec,
    Schedule,
    ShorteningDriver,
    TreeDriver,
    default_mode,
    make_driver,
)
from hcsp.parallel.driver import COUNTED
from hcsp.parallel.factory import check_mode, defers_shortening
from hcsp.scene import load_scene
from tests.parallel.conftest import SCENES


@pytest.mark.parametrize("path", sorted(SCENES.glob("*.yaml")), ids=lambda p: p.stem)
def test_planned_motions_get_the_shortening_schedule_cheap_edges_the_tree(path) -> None:
    """Without a scene's own choice, the hierarchy decides; with one, the scene does."""
    scene = load_scene(path)
    planner = scene.planner()
    want = "tree" if scene.data["domain"]["type"] == "gates" else "shortening"
    assert default_mode(planner) == want
    assert defers_shortening(planner) == (want == "shortening")
    spec = SceneSpec.from_scene(scene)
    assert spec.parallel == scene.data.get("defaults", {}).get("parallel")
    assert default_mode(planner, spec) == (spec.parallel or want)


def test_pick_and_place_names_the_tree_schedule_measured_best_for_it() -> None:
    """docs/experiments/parallel-search.md: tree beats shortening on pick and place."""
    scene = load_scene(SCENES / "pick_and_place.yaml")
    assert scene.defaults.parallel == "tree"
    with LocalBackend(workers=2) as backend:
        spec = SceneSpec.from_scene(scene)
        backend.start(spec)
        driver = make_driver(scene.planner(seed=1), backend, spec)
    assert isinstance(driver, TreeDriver) and driver.mode == "tree"


def test_every_mode_makes_its_driver(gates8, gates8_spec) -> None:
    with LocalBackend(workers=2) as backend:
        backend.start(gates8_spec)
        made = {mode: make_driver(gates8.planner(seed=1), backend, gates8_spec,
                                  schedule=Schedule(mode)) for mode in MODES}
        one = LocalBackend(workers=1)
        try:
            one.start(gates8_spec)
            single = make_driver(gates8.planner(seed=1), one, gates8_spec,
                                 schedule=Schedule("shortening"))
        finally:
            one.close()
    assert isinstance(made["shortening"], ShorteningDriver)
    assert isinstance(made["tree"], TreeDriver) and not made["tree"].ordered
    assert isinstance(made["tree-ordered"], TreeDriver) and made["tree-ordered"].ordered
    assert {d.mode for d in made.values()} == set(MODES)
    assert isinstance(single, TreeDriver) and single.k == 1  # nothing to shorten on


@pytest.mark.parametrize("mode,kwargs,words", [
    ("pipeline", {}, "unknown schedule 'pipeline'"),
    ("shortening", {"in_flight": 2}, "the shortening schedule keeps one iteration in flight"),
    ("tree", {"in_flight": 0}, "--in-flight must be >= 1"),
    ("tree", {"speculate_given": True}, "--speculate-after belongs to the shortening schedule"),
])
def test_settings_a_schedule_does_not_take_are_refused(mode, kwargs, words) -> None:
    with pytest.raises(ValueError, match=words):
        check_mode(mode, **kwargs)


def test_both_drivers_keep_the_protocol(gates8, gates8_spec) -> None:
    wanted = {name for name, _ in inspect.getmembers(Driver) if not name.startswith("_")}
    wanted |= set(Driver.__annotations__)
    with LocalBackend(workers=2) as backend:
        backend.start(gates8_spec)
        for cls in (TreeDriver, ShorteningDriver):
            driver = cls(gates8.planner(seed=1), backend, gates8_spec)
            assert {n for n in wanted if not hasattr(driver, n)} == set(), cls.__name__
    counted = set(COUNTED)
    assert counted <= {f.name for f in fields(DriverResult)}


def test_a_spec_of_the_scene_is_what_the_workers_build(gates8, gates8_spec) -> None:
    assert SceneSpec.from_scene(gates8).key == gates8_spec.key
