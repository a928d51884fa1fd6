"""Table clearing end to end: ``hcsp plan`` per layout, the independent replay, determinism.

One planner seed per layout, chosen among the seeds of ``hcsp bench
table-clearing --seed 0`` (blocked layouts) and ``hcsp bench parallel --seed 1``
(the default scene) that solve quickly (8, 31 and 22 iterations). The
search returns the first solution it finds, and MCTS does not know which
glasses are in the way: a first solution may move glasses that block
nothing (the benchmark counts how often, ``hcsp bench table-clearing``). The
seeds below are ones whose solution moves exactly the blocking glasses, so
the tests can check that the repetition ran once per glass in the way, plus
the slide. Every solution is replayed by ``replay_solution.py`` in a fresh
process that knows nothing of hcsp.
"""

from __future__ import annotations

import itertools
import json
import subprocess
import sys
from pathlib import Path

import pytest
import yaml

from hcsp.bench.table_clearing import solution_repetitions
from hcsp.scene import load_scene
from tests.cli_runner import run_hcsp

REPO = Path(__file__).resolve().parents[3]
REPLAY = Path(__file__).with_name("replay_solution.py")
GLASSES = ("glass_1", "glass_2", "glass_3", "glass_4")
#: blocking glasses -> (scene, planner seed, the glasses its solution moves, in order)
LAYOUTS = {
    0: ("table_clearing_blocked_0.yaml", 3171933138, []),
    1: ("table_clearing_blocked_1.yaml", 1951628595, ["glass_1"]),
    2: ("table_clearing.yaml", 3192859538, ["glass_1", "glass_2"]),
}


@pytest.fixture(scope="module", params=sorted(LAYOUTS), ids=lambda b: f"{b} blocking")
def planned(request, tmp_path_factory) -> tuple[int, dict, dict]:
    """``hcsp plan`` of one layout with ``--json``, then the independent replay of it."""
    blocking = request.param
    scene, seed, _ = LAYOUTS[blocking]
    out = tmp_path_factory.mktemp("tc") / "result.json"
    proc = run_hcsp("plan", REPO / "scenes" / scene, "--seed", str(seed), "--json", out)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    replay = subprocess.run(
        [sys.executable, str(REPLAY), str(out)], capture_output=True, text=True, timeout=300
    )
    assert replay.returncode == 0, replay.stderr
    return blocking, json.loads(out.read_text()), json.loads(replay.stdout.strip().splitlines()[-1])


def test_the_replay_finds_no_collision(planned) -> None:
    _, _, replay = planned
    assert replay["collisions"] == []
    assert replay["limit_violations"] == []
    assert replay["max_step"] <= 0.05 + 1e-9


def test_the_plate_ends_held_past_the_edge_and_the_glasses_upright_on_the_table(planned) -> None:
    _, result, replay = planned
    top = replay["tops"]["table_1"]
    plate = replay["final"]["plate"]
    x, _, z = plate["pose"][:3]
    assert plate["attached"] == "hcsp_tool" and plate["tilt_rad"] < 0.01
    assert x + 0.11 > top["x"][1] + 0.04  # its rim overhangs the +x edge by > 4 cm
    assert x < top["x"][1]  # held by the overhanging rim, its centre still over the top
    assert z - top["top"] > 0.03  # lifted off the table
    first = result["solution"]["waypoints"][0]["objects"]["plate"]
    assert first[:3] == pytest.approx([0.28, -0.15, 0.626])
    for glass in GLASSES:
        g = replay["final"][glass]
        gx, gy, gz = g["pose"][:3]
        assert g["attached"] is None and g["tilt_rad"] < 0.05
        assert top["x"][0] < gx < top["x"][1] and top["y"][0] < gy < top["y"][1]
        assert 0.0 <= gz - (top["top"] - 0.001) <= 0.01


def test_the_repetition_moves_the_glasses_in_the_way_then_slides(planned) -> None:
    blocking, result, _ = planned
    _, _, moved = LAYOUTS[blocking]
    segments = result["solution"]["segments"]
    starts = [s["action"] for s in segments
              if s["action"].startswith("reach_glass_") or s["action"] == "reach_plate_top"]
    assert starts == [f"reach_{g}" for g in moved] + ["reach_plate_top"]
    actions = [s["action"] for s in segments]
    assert actions[-len(_TAIL):] == _TAIL
    # held objects move with the hand: the plate is attached during the slide and after
    # the rim grasp, and a moved glass while it is carried
    wps = result["solution"]["waypoints"]
    slide = next(s for s in segments if s["action"] == "slide_to_edge")
    assert all(wps[k]["attached"]["plate"] == "hcsp_tool"
               for k in range(slide["start"], slide["end"] + 1))
    xs = [wps[k]["objects"]["plate"][0] for k in range(slide["start"], slide["end"] + 1)]
    assert xs[-1] - xs[0] > 0.3 and all(b >= a - 1e-4 for a, b in itertools.pairwise(xs))
    for glass in moved:
        place = next(s for s in segments if s["action"] == f"place_{glass}")
        a, b = wps[place["start"]]["objects"][glass], wps[place["end"]]["objects"][glass]
        assert wps[place["end"]]["attached"][glass] == "hcsp_tool"
        assert abs(a[0] - b[0]) + abs(a[1] - b[1]) > 0.05


_TAIL = ["reach_plate_top", "attach_plate", "slide_to_edge", "detach_plate",
         "reach_plate_rim", "close_on_plate", "grasp_plate_rim", "lift_plate"]


def test_the_variants_differ_only_in_the_glass_poses() -> None:
    def data(name: str) -> dict:
        d = yaml.safe_load((REPO / "scenes" / name).read_text())
        bodies = d["domain"]["params"]["bodies"]
        poses = {b["name"]: b.pop("pose") for b in bodies}
        for key in ("name", "description"):
            d.pop(key, None)
        return d, poses

    (base, base_poses), *others = (data(LAYOUTS[b][0]) for b in (2, 1, 0))
    for d, poses in others:
        assert d == base
        assert {k: v for k, v in poses.items() if not k.startswith("glass")} == {
            k: v for k, v in base_poses.items() if not k.startswith("glass")}


def test_same_seed_same_tree_different_seed_different_tree() -> None:
    scene = load_scene(REPO / "scenes" / "table_clearing.yaml")

    def run(seed: int):
        planner = scene.planner(seed=seed)
        result = planner.run(budget=40, until_solved=True)
        return planner.tree.signature(), result

    (a, _), (b, _), (c, _) = run(4), run(4), run(5)
    assert a == b
    assert a != c


def test_solution_repetitions_counts_moves_and_blocking(tmp_path) -> None:
    scene = load_scene(REPO / "scenes" / LAYOUTS[1][0])
    planner = scene.planner(seed=LAYOUTS[1][1])
    result = planner.run(budget=3000, until_solved=True)
    assert result.solved
    reps = solution_repetitions(scene, planner.tree, list(result.solution))
    assert [(r.kind, r.obj, r.blocking) for r in reps] == [
        ("move", "glass_1", True), ("slide", "plate", False)]
