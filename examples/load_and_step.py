"""Load a scene, step the planner a few iterations by hand, then run it to a solution.

    python examples/load_and_step.py [--scene scenes/gates_3.yaml] [--seed 0] [--steps 5]

The output depends only on the scene and the seed (no timings): the same seed
prints the same lines.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from hcsp import api

SCENES = Path(__file__).resolve().parents[1] / "scenes"


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--scene", type=Path, default=SCENES / "gates_3.yaml")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--steps", type=int, default=5)
    args = parser.parse_args(argv)

    scene = api.load_scene(args.scene)
    planner = api.plan(scene, seed=args.seed)
    print(f"scene {scene.name}: {planner.strategy}, seed {planner.seed}")
    for _ in range(args.steps):
        step = planner.step()  # one iteration of Alg. 1
        node = planner.tree[step.node_id] if step.node_id is not None else None
        print(f"iteration {step.iteration}: node {step.node_id} "
              f"{step.status.value if step.status else '-'}"
              + (f" ({node.reason})" if node is not None and node.reason else ""))
    result = planner.run()  # the rest, with the scene's budget and time limit
    print(f"solved {result.solved} after {result.iterations} iterations "
          f"({result.stopped_by}); tree {len(planner.tree)} nodes, "
          f"{planner.tree.failed_count} failed")
    print("solution " + " -> ".join(str(n.id) for n in planner.solution()))
    return 0 if result.solved else 1


if __name__ == "__main__":
    raise SystemExit(main())
