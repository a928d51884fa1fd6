"""Benchmarks: the thesis's experiments as functions returning plain data.

* :mod:`hcsp.bench.stats` — iterations-to-solve statistics (Figs. 5.3, 5.4).
* :mod:`hcsp.bench.gates` — the gate traversal benchmark (§5.3).
* :mod:`hcsp.bench.scaling` — the MCTS policy's cost per iteration vs tree size.
* :mod:`hcsp.bench.plot` — PNG figures (imports matplotlib; import it explicitly).
* :mod:`hcsp.bench.pick_place` — the pick and place benchmark (§5.4, Figs. 5.6,
  5.7), with :mod:`hcsp.bench.pick_place_plot` and
  :mod:`hcsp.bench.collision_rates` (they import pybullet and OMPL: import them
  explicitly).

Nothing here prints: the ``hcsp bench`` CLI renders the results.
"""

from hcsp.bench.gates import (
    THESIS_GATES,
    GatesConfig,
    GatesResult,
    StrategyResult,
    Trial,
    default_workers,
    default_worlds,
    planner_seed,
    run_gates,
)
from hcsp.bench.scaling import ScalingPoint, ScalingResult, measure_mcts_scaling
from hcsp.bench.stats import Summary, budget_grid, success_by_budget, summarize

__all__ = [
    "THESIS_GATES",
    "GatesConfig",
    "GatesResult",
    "ScalingPoint",
    "ScalingResult",
    "StrategyResult",
    "Summary",
    "Trial",
    "budget_grid",
    "default_workers",
    "default_worlds",
    "measure_mcts_scaling",
    "planner_seed",
    "run_gates",
    "success_by_budget",
    "summarize",
]
