"""Same scene + same seed => the same tree, node for node, for every strategy."""

from __future__ import annotations

import hashlib
import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from hcsp.policies import POLICIES
from hcsp.scene import load_scene

REPO = Path(__file__).resolve().parents[2]
GATES_8 = REPO / "scenes" / "gates_8.yaml"
BUDGET = 300
STRATEGIES = sorted(POLICIES)


def grow(strategy: str, seed: int, *, scene=None):
    scene = scene if scene is not None else load_scene(GATES_8)
    planner = scene.planner(strategy=strategy, seed=seed)
    planner.run(budget=BUDGET, until_solved=False)
    return planner.tree


def test_every_strategy_is_covered() -> None:
    assert set(STRATEGIES) == {"mcts", "normalized", "random", "backtracking"}


@pytest.mark.parametrize("strategy", STRATEGIES)
def test_same_seed_same_tree(strategy: str) -> None:
    a = grow(strategy, 7)
    b = grow(strategy, 7)
    assert len(a) > 50  # a tree worth comparing (it keeps growing after a solution)
    assert a.signature() == b.signature()
    assert [n.children for n in a] == [n.children for n in b]
    assert a.solution() == b.solution()


@pytest.mark.parametrize("strategy", STRATEGIES)
def test_one_scene_object_gives_fresh_planners(strategy: str) -> None:
    scene = load_scene(GATES_8)
    first = grow(strategy, 3, scene=scene)
    second = grow(strategy, 3, scene=scene)
    assert first.signature() == second.signature()
    assert first.signature() == grow(strategy, 3).signature()


@pytest.mark.parametrize("strategy", STRATEGIES)
def test_different_seed_different_tree(strategy: str) -> None:
    a = grow(strategy, 7)
    b = grow(strategy, 8)
    assert a.signature() != b.signature()
    # not just ids: the sampled states themselves differ
    assert {n.state.digest() for n in a} != {n.state.digest() for n in b}


def test_world_seed_changes_the_world_not_the_planner_seed() -> None:
    scene = load_scene(GATES_8)
    data = json.loads(json.dumps(scene.data))
    data["domain"]["params"]["world_seed"] = 1
    from hcsp.scene import scene_from_dict

    other = scene_from_dict(data)
    assert other.world.to_dict() != scene.world.to_dict()
    assert scene_from_dict(scene.data).world.to_dict() == scene.world.to_dict()


CHILD = """
import hashlib, sys
from hcsp.scene import load_scene
scene = load_scene(sys.argv[1])
for strategy in sys.argv[2:]:
    planner = scene.planner(strategy=strategy, seed=5)
    planner.run(budget=200, until_solved=False)
    print(strategy, hashlib.sha256(repr(planner.tree.signature()).encode()).hexdigest())
"""


def test_same_tree_across_processes_and_hash_seeds() -> None:
    """No dependence on dict/set order of strings (PYTHONHASHSEED) or process state."""
    outputs = []
    for hash_seed in ("0", "12345"):
        env = {**os.environ, "PYTHONHASHSEED": hash_seed}
        proc = subprocess.run(
            [sys.executable, "-c", CHILD, str(GATES_8), *STRATEGIES],
            capture_output=True, text=True, env=env, cwd=REPO, timeout=300,
        )
        assert proc.returncode == 0, proc.stderr
        outputs.append(proc.stdout)
    assert outputs[0] == outputs[1]
    here = []
    for strategy in STRATEGIES:
        planner = load_scene(GATES_8).planner(strategy=strategy, seed=5)
        planner.run(budget=200, until_solved=False)
        digest = hashlib.sha256(repr(planner.tree.signature()).encode()).hexdigest()
        here.append(f"{strategy} {digest}")
    assert outputs[0].split("\n")[:-1] == here
