"""The gate traversal benchmark of thesis §5.3 (Figs. 5.3 and 5.4).

Every strategy runs on the *same* worlds with the *same* planner seeds:

* world ``i`` is ``generate_gate_world(walls, np.random.default_rng([seed, i]), c=c)``;
* its planner seed is :func:`planner_seed` ``(seed, i)``: the first 32-bit word
  of ``np.random.SeedSequence([seed, i, 1])`` (the trailing 1 keeps it apart
  from the world's stream).

Trials run in chunks of worlds on a :class:`concurrent.futures.ProcessPoolExecutor`;
results are sorted by world index, so they do not depend on the number of
workers (only the measured wall times do).
"""

from __future__ import annotations

import os
import time
from collections.abc import Callable, Sequence
from concurrent.futures import FIRST_COMPLETED, Future, ProcessPoolExecutor, wait
from dataclasses import dataclass, field

import numpy as np

from hcsp.bench.stats import (
    Summary,
    budget_grid,
    compare,
    iterations_to_solve,
    success_by_budget,
    summarize,
)
from hcsp.core.search import Planner
from hcsp.domains.gates import DEFAULT_C, gate_hierarchy, generate_gate_world, start_state
from hcsp.policies import POLICIES, make_policy

THESIS_GATES: dict[int, dict] = {
    3: {
        "worlds": 1000,
        "p": "< 0.0001",
        "strategies": {
            "mcts": {"mean_iterations": 59.4, "std_iterations": 52.6},
            "normalized": {"mean_iterations": 289.9, "std_iterations": 479.3},
        },
    },
    8: {
        "worlds": 200,
        "p": "< 0.0001",
        "strategies": {
            "mcts": {"mean_iterations": 224.17, "std_iterations": 129.162343971},
            "normalized": {"mean_iterations": 1913.795, "std_iterations": 4009.85483315},
        },
    },
}
"""Thesis §5.3 figures by wall count (iterations per trial, unsolved as budget + 1)."""

ProgressFn = Callable[[str, int], None]
"""``progress(strategy, trials_just_finished)``, called in the calling process."""


def default_worlds(walls: int) -> int:
    """The thesis's number of worlds: 1000 for 3 walls, 200 otherwise."""
    return 1000 if walls == 3 else 200


def default_workers() -> int:
    """All cores this process may run on."""
    try:
        return max(len(os.sched_getaffinity(0)), 1)
    except AttributeError:  # pragma: no cover - not on Linux
        return max(os.cpu_count() or 1, 1)


def planner_seed(seed: int, index: int) -> int:
    """The planner seed of world ``index`` (same for every strategy)."""
    return int(np.random.SeedSequence([seed, index, 1]).generate_state(1, dtype=np.uint32)[0])


@dataclass(frozen=True)
class GatesConfig:
    """What to run. Iterations are planner iterations; ``c`` in wall units."""

    walls: int = 3
    worlds: int = 1000
    strategies: tuple[str, ...] = ("mcts", "normalized")
    seed: int = 0
    budget: int = 10_000
    c: float = DEFAULT_C

    def validate(self) -> None:
        """Raise ValueError with a one-line message on a bad setting."""
        if self.walls < 1:
            raise ValueError(f"--walls must be >= 1 (got {self.walls})")
        if self.worlds < 1:
            raise ValueError(f"--worlds must be >= 1 (got {self.worlds})")
        if self.budget < 1:
            raise ValueError(f"--budget must be >= 1 (got {self.budget})")
        if not self.c > 0.0:
            raise ValueError(f"--c must be > 0 (got {self.c})")
        if self.seed < 0:
            raise ValueError(f"--seed must be >= 0 (got {self.seed})")
        if not self.strategies:
            raise ValueError("--strategies needs at least one strategy")
        for name in self.strategies:
            if name not in POLICIES:
                raise ValueError(f"unknown strategy {name!r} (known: {', '.join(POLICIES)})")
        if len(set(self.strategies)) != len(self.strategies):
            raise ValueError("--strategies lists a strategy twice")


@dataclass(frozen=True)
class Trial:
    """One strategy on one world.

    Attributes:
        index: world index.
        iterations: iterations to solve (``budget + 1`` when unsolved).
        solved: a goal was reached within the budget.
        steps: planner iterations actually performed.
        wall_time_s: seconds to build the planner and run it.
    """

    index: int
    iterations: int
    solved: bool
    steps: int
    wall_time_s: float


def run_trial(strategy: str, index: int, config: GatesConfig) -> Trial:
    """Run ``strategy`` on world ``index`` of ``config``."""
    rng = np.random.default_rng([config.seed, index])
    world = generate_gate_world(config.walls, rng, c=config.c)
    t0 = time.perf_counter()
    planner = Planner(
        gate_hierarchy(world),
        start_state(),
        make_policy(strategy),
        seed=planner_seed(config.seed, index),
    )
    result = planner.run(budget=config.budget)
    elapsed = time.perf_counter() - t0
    return Trial(
        index=index,
        iterations=iterations_to_solve(result.solved, result.iterations, budget=config.budget),
        solved=result.solved,
        steps=result.iterations,
        wall_time_s=elapsed,
    )


def run_chunk(strategy: str, indices: Sequence[int], config: GatesConfig) -> list[Trial]:
    """Run ``strategy`` on each world of ``indices`` (a unit of parallel work)."""
    return [run_trial(strategy, i, config) for i in indices]


@dataclass(frozen=True)
class StrategyResult:
    """One strategy over every world.

    Attributes:
        summary: mean / std / median / solved fraction of iterations to solve.
        trials: per-world trials, sorted by world index.
        success_by_budget: ``[[budget, fraction solved within it], ...]``.
        iterations_per_second: planner iterations performed per second of
            trial wall time (one core).
    """

    name: str
    summary: Summary
    trials: tuple[Trial, ...]
    success_by_budget: list[list[float]]
    iterations_per_second: float

    @property
    def iterations(self) -> list[int]:
        return [t.iterations for t in self.trials]

    @property
    def wall_time_s(self) -> float:
        return sum(t.wall_time_s for t in self.trials)


@dataclass(frozen=True)
class GatesResult:
    """The benchmark's outcome; :meth:`to_json` gives the documented JSON shape."""

    config: GatesConfig
    strategies: dict[str, StrategyResult]
    z: float | None = None
    p: float | None = None
    thesis: dict = field(default_factory=dict)

    @property
    def ratio(self) -> float | None:
        """Mean of the 2nd strategy / mean of the 1st (None with one strategy)."""
        names = list(self.strategies)
        if len(names) < 2:
            return None
        return self.strategies[names[1]].summary.mean / self.strategies[names[0]].summary.mean

    def to_json(self) -> dict:
        cfg = self.config
        names = list(self.strategies)
        strategies = {
            name: {
                "mean_iterations": r.summary.mean,
                "std_iterations": r.summary.std,
                "median_iterations": r.summary.median,
                "solved": r.summary.solved,
                "iterations_per_second": r.iterations_per_second,
                "success_by_budget": r.success_by_budget,
                "iterations": r.iterations,
            }
            for name, r in self.strategies.items()
        }
        z_test = None
        if self.z is not None:
            z_test = {"z": _finite(self.z), "p": self.p, "a": names[0], "b": names[1]}
        return {
            "domain": "gates",
            "walls": cfg.walls,
            "worlds": cfg.worlds,
            "seed": cfg.seed,
            "budget": cfg.budget,
            "c": cfg.c,
            "strategies": strategies,
            "z_test": z_test,
            "ratio": self.ratio,
            "thesis": self.thesis,
        }


def _finite(x: float) -> float | None:
    """JSON has no infinity: an infinite z (both stds 0, means differ) becomes None."""
    return x if np.isfinite(x) else None


def _chunks(n: int, workers: int) -> list[list[int]]:
    """World indices in chunks: small enough to balance heavy-tailed trials."""
    size = max(1, min(25, -(-n // (8 * max(workers, 1)))))
    return [list(range(i, min(i + size, n))) for i in range(0, n, size)]


def _collect(
    config: GatesConfig, workers: int, progress: ProgressFn | None
) -> dict[str, list[Trial]]:
    trials: dict[str, list[Trial]] = {name: [] for name in config.strategies}
    chunks = _chunks(config.worlds, workers)
    jobs = [(name, chunk) for chunk in chunks for name in config.strategies]
    if workers <= 1:
        for name, chunk in jobs:
            done = run_chunk(name, chunk, config)
            trials[name].extend(done)
            if progress:
                progress(name, len(done))
        return trials
    with ProcessPoolExecutor(max_workers=workers) as pool:
        pending: dict[Future, str] = {
            pool.submit(run_chunk, name, chunk, config): name for name, chunk in jobs
        }
        try:
            while pending:
                finished, _ = wait(pending, return_when=FIRST_COMPLETED)
                for fut in finished:
                    name = pending.pop(fut)
                    done = fut.result()
                    trials[name].extend(done)
                    if progress:
                        progress(name, len(done))
        except BaseException:
            for fut in pending:
                fut.cancel()
            raise
    return trials


def run_gates(
    config: GatesConfig,
    *,
    workers: int | None = None,
    progress: ProgressFn | None = None,
    grid_points: int = 40,
) -> GatesResult:
    """Run every strategy of ``config`` on every world and summarise.

    Keyword Args:
        workers: processes to use (default: all cores; 1 runs in-process).
        progress: called as trials finish (see :data:`ProgressFn`).
        grid_points: how many log-spaced budgets ``success_by_budget`` reports.
    """
    config.validate()
    workers = default_workers() if workers is None else int(workers)
    if workers < 1:
        raise ValueError(f"--workers must be >= 1 (got {workers})")
    raw = _collect(config, workers, progress)
    grid = budget_grid(config.budget, points=grid_points)
    results: dict[str, StrategyResult] = {}
    for name in config.strategies:
        trials = tuple(sorted(raw[name], key=lambda t: t.index))
        its = [t.iterations for t in trials]
        seconds = sum(t.wall_time_s for t in trials)
        steps = sum(t.steps for t in trials)
        results[name] = StrategyResult(
            name=name,
            summary=summarize(its, budget=config.budget),
            trials=trials,
            success_by_budget=success_by_budget(its, grid),
            iterations_per_second=steps / seconds if seconds > 0 else float("nan"),
        )
    z = p = None
    names = list(config.strategies)
    if len(names) >= 2:
        z, p = compare(results[names[0]].summary, results[names[1]].summary)
    return GatesResult(
        config=config,
        strategies=results,
        z=z,
        p=p,
        thesis=THESIS_GATES.get(config.walls, {}),
    )
