"""One factory for every driver: the schedule ``--workers N`` picks per scene, the
settings each schedule takes, and the one protocol both drivers keep."""

from __future__ import annotations

import inspect

import pytest

from hcsp.parallel import (
    MODES,
    Driver,
    LocalBackend,
    SceneSpec,
    Schedule,
    ShorteningDriver,
    TreeDriver,
    default_mode,
    make_driver,
)
from hcsp.parallel.factory import check_mode, defers_shortening
from hcsp.scene import load_scene
from tests.parallel.conftest import SCENES


@pytest.mark.parametrize("path", sorted(SCENES.glob("*.yaml")), ids=lambda p: p.stem)
def test_planned_motions_get_the_shortening_schedule_cheap_edges_the_tree(path) -> None:
    scene = load_scene(path)
    planner = scene.planner()
    want = "tree" if scene.data["domain"]["type"] == "gates" else "shortening"
    assert default_mode(planner) == want
    assert defers_shortening(planner) == (want == "shortening")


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


def test_both_drivers_keep_the_protocol() -> None:
    wanted = {name for name, _ in inspect.getmembers(Driver) if not name.startswith("_")}
    wanted |= set(Driver.__annotations__)
    for cls in (TreeDriver, ShorteningDriver):
        have = {name for name, _ in inspect.getmembers(cls) if not name.startswith("_")}
        init = inspect.getsource(cls.__init__)
        missing = {n for n in wanted - have
                   if f"self.{n} " not in init and f"self.{n}," not in init}
        assert missing == set(), (cls.__name__, missing)


def test_a_spec_of_the_scene_is_what_the_workers_build(gates8, gates8_spec) -> None:
    assert SceneSpec.from_scene(gates8).key == gates8_spec.key
