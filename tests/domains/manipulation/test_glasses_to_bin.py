"""scenes/glasses_to_bin.yaml end to end: plan, export, independent replay, interleaved runs.

The replay checker (``replay_solution.py``) knows nothing of hcsp: here it
checks the exported solution for collisions and joint limits, and this test
checks, from the bin's model dimensions alone (0.40 × 0.30 × 0.25 m outside,
0.01 m walls, scale 0.7), that every glass ends upright on the bin's floor,
inside its walls, apart from the others.
"""

from __future__ import annotations

import itertools
import json
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from hcsp.core.tree import EdgeStatus
from hcsp.execution import Conservative, Greedy, MinExpectedTraversals
from hcsp.execution.trace import PlanningTrace, record_trace, replay
from hcsp.scene import Scene, load_scene
from tests.cli_runner import run_hcsp

pytestmark = pytest.mark.slow

REPO = Path(__file__).resolve().parents[3]
SCENE = REPO / "scenes" / "glasses_to_bin.yaml"
REPLAY = Path(__file__).with_name("replay_solution.py")
GLASSES = ("glass_1", "glass_2", "glass_3")
STEPS = ("reach", "close", "grasp", "lift", "over_bin", "open", "drop")


@pytest.fixture(scope="module")
def planned(tmp_path_factory) -> tuple[dict, dict]:
    out = tmp_path_factory.mktemp("gtb") / "result.json"
    proc = run_hcsp("plan", SCENE, "--seed", "3", "--json", out)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    replay_proc = subprocess.run([sys.executable, str(REPLAY), str(out)], capture_output=True,
                                 text=True, timeout=300)
    assert replay_proc.returncode == 0, replay_proc.stderr
    return json.loads(out.read_text()), json.loads(replay_proc.stdout.strip().splitlines()[-1])


def test_the_independent_replay_finds_no_collision(planned) -> None:
    _, replayed = planned
    assert replayed["waypoints"] > 100
    assert replayed["collisions"] == [] and replayed["limit_violations"] == []
    assert replayed["max_step"] <= 0.05 + 1e-9


def test_every_glass_ends_upright_on_the_bin_floor_apart_from_the_others(planned) -> None:
    result, replayed = planned
    (bin_spec,) = [b for b in result["solution"]["world"] if b["name"] == "bin"]
    s, (bx, by, bz) = bin_spec["scale"], bin_spec["pose"][:3]
    floor = bz + 0.01 * s
    inner_x, inner_y = (0.20 - 0.01) * s, (0.15 - 0.01) * s
    xy = []
    for name in GLASSES:
        glass = replayed["final"][name]
        x, y, z = glass["pose"][:3]
        assert glass["attached"] is None and glass["tilt_rad"] < 1e-6
        assert 0.0 <= z - floor <= 0.002
        assert abs(x - bx) <= inner_x - 0.03 and abs(y - by) <= inner_y - 0.03
        xy.append((x, y))
    for a, b in itertools.combinations(xy, 2):
        assert math.dist(a, b) >= 0.06
    # they started on the table
    first = result["solution"]["waypoints"][0]["objects"]
    assert all(first[name][2] == pytest.approx(0.626) for name in GLASSES)


def test_the_solution_is_three_pick_and_drops(planned) -> None:
    result, _ = planned
    actions = [s["action"] for s in result["solution"]["segments"]]
    assert actions == [f"{step}_{k}" for k in (1, 2, 3) for step in STEPS]
    sol = result["solution"]
    for k, name in enumerate(GLASSES):
        seg = {s["action"]: s for s in sol["segments"]}
        held = [wp["attached"][name] for wp in sol["waypoints"]]
        grasp, drop = seg[f"grasp_{k + 1}"], seg[f"drop_{k + 1}"]
        assert held[grasp["start"]] is None and held[grasp["end"]] == "hcsp_tool"
        assert held[drop["start"]] == "hcsp_tool" and held[drop["end"]] is None
        # the drop moves the glass straight down onto the floor
        before = sol["waypoints"][drop["start"]]["objects"][name]
        after = sol["waypoints"][drop["end"]]["objects"][name]
        assert after[:2] == pytest.approx(before[:2]) and after[2] < before[2] - 0.1


@pytest.fixture(scope="module")
def scene() -> Scene:
    return load_scene(SCENE)


@pytest.fixture(scope="module")
def trace(scene: Scene) -> PlanningTrace:
    """Seed 0 solves after 50 iterations with competing branches (succeeded nodes off
    the solution) and failed reaches."""
    return record_trace(scene, seed=0)


def test_same_seed_same_tree(scene: Scene, trace: PlanningTrace) -> None:
    again = record_trace(scene, seed=0)
    assert again.tree.signature() == trace.tree.signature()
    assert trace.solved and trace.iterations == len(trace.iteration_s)
    off_path = [n for n in trace.tree if not n.failed and n.id not in trace.tree.solution()]
    assert off_path and trace.tree.failed_count > 0  # branches the policies must choose among


POLICIES = (Conservative, Greedy, lambda: MinExpectedTraversals(None),
            lambda: MinExpectedTraversals(1.1))


@pytest.mark.parametrize("make", POLICIES, ids=["conservative", "greedy", "dynamic", "b1.1"])
@pytest.mark.parametrize("iteration_time", [None, 0.5, 3.0])
def test_the_executed_path_is_a_walk_on_known_succeeded_edges(trace: PlanningTrace, make,
                                                              iteration_time) -> None:
    """On the real tree: every move joins neighbours over a succeeded edge, starts only
    once its far end was known (created by an iteration that had ended), and the walk
    ends at the solution's goal."""
    tree = trace.tree
    dts = trace.iteration_s if iteration_time is None else [iteration_time] * trace.iterations
    known_at = np.concatenate([[0.0], np.cumsum(dts)])  # node n is known from known_at[it]
    run = replay(trace, make(), iteration_time_s=iteration_time)
    assert run.solved and run.execution_after_s is not None
    position = 0
    for m in run.moves:
        assert m.a == position
        child = m.b if tree[m.b].parent == m.a else m.a
        assert tree[child].parent in (m.a, m.b) and child != 0  # neighbours
        assert tree[child].status is EdgeStatus.SUCCEEDED and tree[child].trajectory is not None
        start = m.t - tree[child].trajectory.duration_s
        assert start >= known_at[tree[m.b].iteration] - 1e-9
        position = m.b
    assert position == tree.goal_ids[0]
    assert [m.t for m in run.moves] == sorted(m.t for m in run.moves)


def test_conservative_executes_the_whole_solution_after_planning(trace: PlanningTrace) -> None:
    tree = trace.tree
    total = sum(tree[i].trajectory.duration_s for i in tree.solution()[1:])
    for dt in (None, 2.0):
        run = replay(trace, Conservative(), iteration_time_s=dt)
        assert run.execution_after_s == pytest.approx(total)
        assert all(m.t >= run.planning_s for m in run.moves)
        assert run.traversals_after == len(tree.solution()) - 1


def test_greedy_walks_back_off_a_wrong_branch(trace: PlanningTrace) -> None:
    """With 0.5 s planning iterations greedy runs ahead down a branch the solution
    does not take, and must climb back (seed 0)."""
    tree = trace.tree
    run = replay(trace, Greedy(), iteration_time_s=0.5)
    back = [m for m in run.moves if tree[m.a].parent == m.b]
    assert back and run.moves[-1].b == tree.goal_ids[0]
    # every step back is a detour: it and its way down again come on top of the solution
    assert len(run.moves) >= len(tree.solution()) - 1 + 2 * len(back)
    conservative = replay(trace, Conservative(), iteration_time_s=0.5)
    assert len(conservative.moves) == len(tree.solution()) - 1 < len(run.moves)


@pytest.mark.parametrize("make", [Greedy, lambda: MinExpectedTraversals(None)],
                         ids=["greedy", "dynamic"])
def test_replaying_the_trace_is_the_live_interleaved_run(scene: Scene, trace: PlanningTrace,
                                                         make) -> None:
    """Plan once and replay == plan with the robot riding along (same seed, modelled time)."""
    from hcsp.execution.interleave import run_interleaved

    live = run_interleaved(scene, make(), seed=0, iteration_time_s=0.5)
    assert live == replay(trace, make(), iteration_time_s=0.5)
    assert live.moves and live.execution_after_s is not None
