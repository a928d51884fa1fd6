"""Attach an observer to the planner: count every event by type, log failed edges.

    python examples/observer.py [--scene scenes/gates_8.yaml] [--seed 0] [--budget 300]

Observers are plain callables receiving each event the planner emits
(:mod:`hcsp.core.events`); the workbench, the Rerun recorder and the benchmarks
watch the same events. The output depends only on the scene and the seed.
"""

from __future__ import annotations

import argparse
import logging
from collections import Counter
from dataclasses import dataclass, field
from pathlib import Path

from hcsp import api
from hcsp.core.tree import EdgeStatus

SCENES = Path(__file__).resolve().parents[1] / "scenes"
log = logging.getLogger("observer")


@dataclass
class EventCounter:
    """Counts events by type, and failed edges by reason (measured numbers such as
    ``p=0.85`` left out, so equal causes group together)."""

    counts: Counter[str] = field(default_factory=Counter)
    failures: Counter[str] = field(default_factory=Counter)

    def __call__(self, event: api.Event) -> None:
        self.counts[type(event).__name__] += 1
        if isinstance(event, api.NodeAdded) and event.node.status is EdgeStatus.FAILED:
            words = event.node.reason.split()
            reason = " ".join(w for w in words if w.isdigit() or not any(
                c.isdigit() for c in w)) or "?"
            self.failures[reason] += 1
            log.debug("iteration %d: edge to node %d failed: %s", event.iteration,
                      event.node.id, event.node.reason)
        elif isinstance(event, api.SolutionFound):
            log.info("iteration %d: solution, goal node %d", event.iteration, event.goal_id)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--scene", type=Path, default=SCENES / "gates_8.yaml")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--budget", type=int, default=300)
    parser.add_argument("-v", "--verbose", action="store_true", help="log every failed edge")
    args = parser.parse_args(argv)
    logging.basicConfig(level=logging.DEBUG if args.verbose else logging.INFO,
                        format="%(name)s: %(message)s")

    planner = api.plan(args.scene, seed=args.seed)
    counter = planner.subscribe(EventCounter())
    result = planner.run(budget=args.budget)
    print(f"solved {result.solved} after {result.iterations} iterations")
    for name, n in sorted(counter.counts.items()):
        print(f"{name:<16} {n}")
    for reason, n in counter.failures.most_common(3):
        print(f"failed: {reason}  x{n}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
