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


def scene_signatures(path: Path) -> dict[str, dict[str, object]]:
    """Strategy -> the signature record of ``path``'s tree under it."""
    from hcsp.scene import load_scene

    scene = load_scene(path)
    budget = BUDGETS.get(path.stem, DEFAULT_BUDGET)
    out: dict[str, dict[str, object]] = {}
    try:
        for strategy in STRATEGIES:
            tree = grow(scene, strategy, budget)
            out[strategy] = {
                "budget": budget, "nodes": len(tree), "solved": tree.solved,
                "failed": sum(n.status.value == "failed" for n in tree),
                "sha256": signature_digest(tree)}
            print(path.stem, strategy, len(tree), file=sys.stderr)
    finally:
        close = getattr(scene.world, "close", None)
        if close is not None:
            close()
    return out


def record(*, workers: int = 2) -> dict[str, dict[str, dict[str, object]]]:
    """Every scene's signatures, one scene per task on ``workers`` spawned processes
    (the trees do not depend on the process: each scene is loaded afresh)."""
    import multiprocessing
    from concurrent.futures import ProcessPoolExecutor

    paths = scene_files()
    if workers <= 1:
        return {p.stem: scene_signatures(p) for p in paths}
    with ProcessPoolExecutor(workers, mp_context=multiprocessing.get_context("spawn")) as pool:
        return dict(zip((p.stem for p in paths), pool.map(scene_signatures, paths),
                        strict=True))


if __name__ == "__main__":
    sys.path.insert(0, str(REPO))
    OUT.parent.mkdir(parents=True, exist_ok=True)
    OUT.write_text(json.dumps({"seed": SEED, "scenes": record()}, indent=1, sort_keys=True)
                   + "\n")
