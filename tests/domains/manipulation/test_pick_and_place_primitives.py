"""scenes/pick_and_place_primitives.yaml: a world of primitives and meshes only, planned,
exported and replayed independently (the replay rebuilds the bodies from the JSON)."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from hcsp.scene import load_scene
from tests.cli_runner import run_hcsp

REPO = Path(__file__).resolve().parents[3]
SCENE = REPO / "scenes" / "pick_and_place_primitives.yaml"
REPLAY = Path(__file__).with_name("replay_solution.py")


@pytest.fixture(scope="module")
def planned(tmp_path_factory) -> tuple[dict, dict]:
    """``hcsp plan`` on the scene (seed 0), then the independent replay of its JSON."""
    out = tmp_path_factory.mktemp("ppp") / "result.json"
    proc = run_hcsp("plan", SCENE, "--seed", "0", "--json", out)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    replay = subprocess.run(
        [sys.executable, str(REPLAY), str(out)], capture_output=True, text=True, timeout=300
    )
    assert replay.returncode == 0, replay.stderr
    return json.loads(out.read_text()), json.loads(replay.stdout.strip().splitlines()[-1])


def test_the_scene_names_no_urdf() -> None:
    text = SCENE.read_text()
    assert "urdf:" not in text.replace("# ", "")


@pytest.mark.slow
def test_it_plans_and_the_replay_finds_no_collision(planned) -> None:
    result, replay = planned
    assert result["solved"]
    assert replay["waypoints"] > 50
    assert replay["collisions"] == []
    assert replay["limit_violations"] == []
    assert replay["shape_mismatches"] == []
    assert replay["max_step"] <= 0.05 + 1e-9


@pytest.mark.slow
def test_the_glass_ends_upright_on_the_second_table_and_the_plate_stays(planned) -> None:
    _, replay = planned
    glass, top = replay["final"]["glass"], replay["tops"]["table_2"]
    x, y, z = glass["pose"][:3]
    assert glass["attached"] is None and glass["tilt_rad"] < 0.05
    assert top["x"][0] < x < top["x"][1] and top["y"][0] < y < top["y"][1]
    assert 0.0 <= z - 0.625 <= 0.01  # the box's top is at 0.625 m
    np.testing.assert_allclose(replay["final"]["plate"]["pose"][:3], [-0.35, -0.15, 0.626])


@pytest.mark.slow
def test_the_solution_describes_every_body(planned) -> None:
    result, _ = planned
    world = {b["name"]: b for b in result["solution"]["world"]}
    assert list(world) == ["table_1", "table_2", "glass", "plate", "bin"]
    assert all("urdf" not in b for b in world.values())
    assert world["table_1"]["shape"] == {
        "kind": "box", "size": [1.5, 1.0, 0.625], "origin": "bottom",
        "color": [0.62, 0.45, 0.30, 1.0], "mass": 0.0, "collision": "primitive"}
    glass = world["glass"]["shape"]
    assert (glass["kind"], glass["radius"], glass["length"]) == ("cylinder", 0.03, 0.12)
    assert glass["mass"] == pytest.approx(1000 * np.pi * 0.03**2 * 0.12)
    assert world["glass"]["movable"]
    plate, bin_ = world["plate"]["shape"], world["bin"]["shape"]
    assert plate["mesh"] == "assets/objects/plate/plate.obj" and plate["collision"] == "hull"
    assert plate["mass"] == 0.35 and plate["scale"] == [1.0, 1.0, 1.0]
    assert bin_["mesh"] == "assets/objects/bin/bin.obj" and bin_["collision"] == "mesh"
    assert bin_["scale"] == [0.8, 0.8, 0.6] and not world["bin"]["movable"]
    for shape in (plate, bin_):
        assert Path(shape["collision_file"]).is_file()


@pytest.mark.slow
def test_the_world_reads_object_sizes_and_surfaces_from_the_shapes(cache) -> None:
    scene = load_scene(SCENE)
    try:
        world = scene.world
        glass = world.object_info("glass")
        assert glass.height == pytest.approx(0.12, abs=3e-3)
        assert glass.radius == pytest.approx(0.03, abs=3e-3)
        top = world.surface("table_2")
        np.testing.assert_allclose(top.T_world_top[:3, 3], [2.6, 2.2, 0.625], atol=2e-3)
        assert (top.half_x, top.half_y) == pytest.approx((0.75, 0.5), abs=3e-3)
        bin_top = world.surface("bin")
        assert bin_top.T_world_top[2, 3] == pytest.approx(0.626 + 0.6 * 0.25, abs=3e-3)
    finally:
        scene.world.close()
