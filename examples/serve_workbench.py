"""Build a planner in Python, plan a little, then serve the web workbench on it.

    python examples/serve_workbench.py [--scene scenes/gates_3.yaml] [--steps 5] [--port 8080]

The workbench opens on this planner's tree so far (and keeps the observer
attached here); Run, Step and the inspector work as with ``hcsp app``. It
listens on 127.0.0.1 only; ``--port 0`` picks a free port. Ctrl-C stops it.
"""

from __future__ import annotations

import argparse
from collections import Counter
from pathlib import Path

import hcsp_app
from hcsp import api

SCENES = Path(__file__).resolve().parents[1] / "scenes"


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--scene", type=Path, default=SCENES / "gates_3.yaml")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--steps", type=int, default=5)
    parser.add_argument("--port", type=int, default=8080)
    args = parser.parse_args(argv)

    planner = api.plan(args.scene, seed=args.seed)
    seen: Counter[str] = Counter()
    planner.subscribe(lambda event: seen.update([type(event).__name__]))
    for _ in range(args.steps):
        planner.step()
    print(f"planned {planner.iteration} iterations in Python: {len(planner.tree)} nodes",
          flush=True)
    bench = hcsp_app.serve(planner, host="127.0.0.1", port=args.port)
    print(f"hcsp workbench: {bench.url}", flush=True)
    bench.serve_forever()  # until Ctrl-C
    print(f"events seen: {sum(seen.values())} ({planner.iteration} iterations)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
