"""Record the tree signature of every scene in ``scenes/`` under every strategy.

``tests/test_tree_signatures.py`` compares fresh runs against the file this
writes (``tests/data/tree_signatures.json``), so a refactor that changes any
tree — a node, an edge's status, an action path, a state bit, a failure
reason — fails. Re-record only for a change that is *meant* to change trees,
and say so in the commit::

    .venv/bin/python tests/record_signatures.py
"""

from __future__ import annotations

import hashlib
import json
import sys
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
OUT = REPO / "tests" / "data" / "tree_signatures.json"
SEED = 11
#: iterations per run: enough for failures, goals and (on gates) Repetition re-entries
BUDGETS = {"gates_3": 300, "gates_8": 300}
DEFAULT_BUDGET = 24
STRATEGIES = ("backtracking", "mcts", "normalized", "random")


def scene_files() -> list[Path]:
    return sorted((REPO / "scenes").glob("*.yaml"))


def signature_digest(tree) -> str:
    """sha256 of the tree's node-by-node signature."""
    return hashlib.sha256(repr(tree.signature()).encode()).hexdigest()


def grow(scene, strategy: str, budget: int):
    planner = scene.planner(strategy=strategy, seed=SEED)
    planner.run(budget=budget, until_solved=False)
    return planner.tree


def record() -> dict[str, dict[str, dict[str, object]]]:
    from hcsp.scene import load_scene

    out: dict[str, dict[str, dict[str, object]]] = {}
    for path in scene_files():
        scene = load_scene(path)
        budget = BUDGETS.get(path.stem, DEFAULT_BUDGET)
        out[path.stem] = {}
        for strategy in STRATEGIES:
            tree = grow(scene, strategy, budget)
            out[path.stem][strategy] = {
                "budget": budget, "nodes": len(tree), "solved": tree.solved,
                "failed": sum(n.status.value == "failed" for n in tree),
                "sha256": signature_digest(tree)}
            print(path.stem, strategy, len(tree), file=sys.stderr)
    return out


if __name__ == "__main__":
    sys.path.insert(0, str(REPO))
    OUT.parent.mkdir(parents=True, exist_ok=True)
    OUT.write_text(json.dumps({"seed": SEED, "scenes": record()}, indent=1, sort_keys=True)
                   + "\n")
