"""Objects the benchmark's XML puts in one another at the start are moved apart, and the
importer says so; stacks the XML declares are left alone."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np

from hcsp.importers.tamp2018.overlaps import (
    CLEAR_GAP_M,
    OVERLAP_FRACTION,
    _box,
    _overlap,
    separate_overlaps,
)
from hcsp.importers.tamp2018.xml_scene import read_scene

BENCH = Path(__file__).resolve().parents[2] / "assets" / "benchmarks" / "tamp-2018"


def _overlapping(scene) -> list[tuple[str, str]]:
    names = [n for n, o in scene.objects.items() if o.movable]
    boxes = {n: _box(scene.objects[n]) for n in names}
    return [(a, b) for i, a in enumerate(names) for b in names[i + 1:]
            if _overlap(boxes[a], boxes[b]) > OVERLAP_FRACTION
            and a not in scene.objects[b].attachments and b not in scene.objects[a].attachments]


def test_clutter_sticks_given_the_same_place_are_moved_apart_the_goal_ones_stay() -> None:
    xml = BENCH / "problem3" / "clutter.xml"
    scene = read_scene(xml)
    before = {n: o.T_world_obj.copy() for n, o in scene.objects.items()}
    assert set(_overlapping(scene)) == {("stick_blue7", "stick_red11"),
                                        ("stick_red9", "stick_red10")}
    goal = {n for n in scene.objects if n.startswith(("stick_blue", "stick_green"))}
    changes = separate_overlaps(scene, goal, xml)
    assert len(changes) == 2
    assert all(str(xml) in c and "/pose: overlapped" in c for c in changes)
    moved = {n for n, o in scene.objects.items()
             if not np.allclose(o.T_world_obj, before[n])}
    assert moved == {"stick_red11", "stick_red10"}  # not the blue one the goal names
    assert _overlapping(scene) == []
    for name in moved:  # on the ground plane only, a finger's room from everything
        shift = scene.objects[name].T_world_obj - before[name]
        assert np.allclose(shift[2:, :], 0) and np.allclose(shift[:, :3], 0)
        box = _box(scene.objects[name])
        for other, obj in scene.objects.items():
            if other != name and obj.movable:
                b = _box(obj)
                gap = np.maximum(b[0, :2] - box[1, :2], box[0, :2] - b[1, :2]).max()
                assert gap >= CLEAR_GAP_M - 1e-9, (name, other)


def test_declared_stacks_are_no_overlap_and_an_undeclared_one_is() -> None:
    xml = BENCH / "problem1" / "hanoi_xml" / "hanoi4.xml"
    scene = read_scene(xml)
    assert separate_overlaps(scene, set(), xml) == []  # the discs nest, as declared
    top = scene.objects["disc1"]
    scene.objects["disc1"] = dataclasses.replace(top, attachments=())
    disc2 = scene.objects["disc2"]
    scene.objects["disc2"] = dataclasses.replace(disc2, attachments=())
    changes = separate_overlaps(scene, set(), xml)
    assert changes and "obj[disc2]" in changes[0]  # the later one of the pair
