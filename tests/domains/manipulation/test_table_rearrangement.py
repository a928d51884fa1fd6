"""scenes/table_rearrangement.yaml (§4.2) end to end: plan, export, check independently."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from hcsp.scene import load_scene
from tests.cli_runner import run_hcsp

REPO = Path(__file__).resolve().parents[3]
SCENE = REPO / "scenes" / "table_rearrangement.yaml"
CHECK = Path(__file__).with_name("check_goal_atoms.py")
GOAL = ["On(A,T)", "On(C,T)", "NextTo(C,A)", "On(B,C)"]
START = ["On(A,T)", "On(B,T)", "NextTo(A,B)", "On(C,A)"]
THESIS_PLAN = ["GraspBlock(C)", "PlaceBlockNextToBlock(C,A,T)", "GraspBlock(B)",
               "PlaceBlockOnBlock(B,C)"]


def _check(result: Path, atoms: list[str], *, at: int = -1) -> dict:
    """The independent checker (no hcsp import) in a fresh process."""
    proc = subprocess.run([sys.executable, str(CHECK), "--at", str(at), str(result), *atoms],
                          capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr
    return json.loads(proc.stdout.strip().splitlines()[-1])


@pytest.fixture(scope="module", params=[1, 4], ids=["seed1", "seed4"])
def planned(request, tmp_path_factory) -> tuple[dict, Path]:
    out = tmp_path_factory.mktemp("rearrange") / f"out_{request.param}.json"
    proc = run_hcsp("plan", SCENE, "--seed", str(request.param), "--json", out)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    return json.loads(out.read_text()), out


def test_every_goal_atom_holds_at_the_end_without_collision(planned) -> None:
    _, out = planned
    report = _check(out, [*GOAL, "On(C,A)", "NextTo(A,B)"])
    assert report["collisions"] == [] and report["limit_violations"] == []
    assert report["max_step"] <= 0.05 + 1e-9
    assert report["atoms"] == {**dict.fromkeys(GOAL, True), "On(C,A)": False,
                               "NextTo(A,B)": False}


def test_the_start_is_the_thesis_start(planned) -> None:
    _, out = planned
    report = _check(out, [*START, *GOAL[1:]], at=0)
    assert report["atoms"] == {**dict.fromkeys(START, True), **dict.fromkeys(GOAL[1:], False)}


def test_the_solution_follows_the_thesis_plan(planned) -> None:
    result, _ = planned
    assert result["solved"] and result["solution"] is not None
    paths = [s["action_path"] for s in result["solution"]["segments"]]
    assert all(p[0] == "rearrange" for p in paths)
    operators = [p[1] for i, p in enumerate(paths) if i == 0 or paths[i - 1][1] != p[1]]
    assert operators == THESIS_PLAN
    assert paths[:3] == [["rearrange", "GraspBlock(C)", "reach"],
                         ["rearrange", "GraspBlock(C)", "close"],
                         ["rearrange", "GraspBlock(C)", "grasp"]]


def test_same_seed_same_tree_different_seed_different_tree() -> None:
    def run(seed: int):
        scene = load_scene(SCENE)  # fresh: its own plan cache and planner
        planner = scene.planner(seed=seed)
        planner.run(budget=40, until_solved=True)
        return planner.tree.signature()

    a, b, c = run(7), run(7), run(8)
    assert a == b
    assert a != c


def test_another_process_with_other_hash_seeds_plans_the_same_solution(planned,
                                                                       tmp_path) -> None:
    result, _ = planned
    out = tmp_path / "again.json"
    env = {**os.environ, "PYTHONHASHSEED": "12345"}  # set iteration order differs
    proc = subprocess.run(
        [sys.executable, "-m", "hcsp", "plan", str(SCENE), "--seed", str(result["seed"]),
         "--json", str(out)], capture_output=True, text=True, cwd=REPO, env=env, timeout=300)
    assert proc.returncode == 0, proc.stderr
    again = json.loads(out.read_text())
    assert again["solution"] == result["solution"]
    assert again["solution_nodes"] == result["solution_nodes"]
    assert (again["nodes"], again["failed"]) == (result["nodes"], result["failed"])
