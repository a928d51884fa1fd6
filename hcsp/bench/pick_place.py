"""The pick and place benchmark of thesis §5.4 (Figs. 5.6 and 5.7).

Every strategy plans the same scene (``scenes/pick_and_place.yaml``, thesis
§4.1) from the same planner seeds: trial ``i`` of every strategy uses
:func:`~hcsp.bench.gates.planner_seed` ``(seed, i)``, the first 32-bit word of
``np.random.SeedSequence([seed, i, 1])``. A trial's outcome is its iterations
to solve (``budget + 1`` when unsolved, :func:`~hcsp.bench.stats.iterations_to_solve`).

Trials run on a :class:`~concurrent.futures.ProcessPoolExecutor` (``spawn``
processes: pybullet and OMPL state is never forked). Each worker loads the
scene once (~1 s) and plans many trials on it; planners are independent and
the world keeps no state between calls apart from its counters, which are
reset before each trial. Results are sorted by trial index, so they do not
depend on the number of workers (only measured times do).

After the trials, in the calling process, :func:`measure_collision_rates`
compares our collision checker with a bare pybullet loop on the same random
arm configurations.
"""

from __future__ import annotations

import math
import os
import time
from collections.abc import Callable
from dataclasses import asdict, dataclass, fields
from pathlib import Path
from typing import Any

import numpy as np

from hcsp.bench.common import cached_scene, display_path, distribution
from hcsp.bench.gates import default_workers, planner_seed
from hcsp.bench.pool import run_jobs
from hcsp.bench.stats import (
    budget_grid,
    compare,
    iterations_to_solve,
    success_by_budget,
    summarize,
)
from hcsp.policies import make_policy

DEFAULT_SCENE = Path(__file__).resolve().parents[2] / "scenes" / "pick_and_place.yaml"
"""The repository's pick and place scene (thesis §4.1)."""

THESIS_PICK_PLACE: dict[str, Any] = {
    "trials": 30,
    "p": "= .0431",
    "strategies": {
        "mcts": {"mean_iterations": 260.5, "std_iterations": 178.5},
        "normalized": {"mean_iterations": 245.6, "std_iterations": 178.5},
    },
    "note": "as printed in §5.4; a two-sample z-test of these means and stds with N = 30 "
    "each gives z = 0.32, p = 0.75, not .0431",
}
"""Thesis §5.4 figures (iterations per trial, unsolved as budget + 1)."""

COLLISION_TASK = "collision rates"
"""The name :data:`ProgressFn` is called with during the collision-rate measurement."""

ProgressFn = Callable[[str, int], None]
"""``progress(strategy, trials_just_finished)`` in the calling process; during the
collision-rate measurement ``progress(COLLISION_TASK, repeats_just_finished)``."""


@dataclass(frozen=True)
class PickPlaceConfig:
    """What to run.

    Attributes:
        trials: trials per strategy (trial ``i`` has the same seed for all).
        strategies: policy names; the z-test compares the first two.
        budget: maximum planner iterations per trial.
        time_limit_s: maximum planning seconds per trial (unsolved when reached).
        seed: the benchmark seed planner seeds derive from.
        scene: the scene file.
        workers: worker processes (None: all cores; 1 runs in-process).
        collision_configs: random arm configurations of the collision-rate
            comparison (0 skips it).
        collision_repeats: times each collision rate is measured (the best is kept).
        batch_trials: seeds planned with the sphere broad phase on and off, in this
            process (:func:`~hcsp.bench.batch_checks.compare_batch_checks`; 0 skips it).
        batch_size: configurations per broad-phase call in the rate comparison
            (about one planned edge's worth).
    """

    trials: int = 30
    strategies: tuple[str, ...] = ("mcts", "normalized")
    budget: int = 2000
    time_limit_s: float = 60.0
    seed: int = 0
    scene: str = str(DEFAULT_SCENE)
    workers: int | None = None
    collision_configs: int = 3000
    collision_repeats: int = 5
    batch_trials: int = 0
    batch_size: int = 25

    def validate(self) -> None:
        """Raise ValueError with a one-line message on a bad setting."""
        for flag, value in (("--trials", self.trials), ("--budget", self.budget)):
            if value < 1:
                raise ValueError(f"{flag} must be >= 1 (got {value})")
        if not self.time_limit_s > 0.0:
            raise ValueError(f"--time-limit must be > 0 (got {self.time_limit_s})")
        if self.seed < 0:
            raise ValueError(f"--seed must be >= 0 (got {self.seed})")
        if self.workers is not None and self.workers < 1:
            raise ValueError(f"--workers must be >= 1 (got {self.workers})")
        if self.collision_configs < 0:
            raise ValueError(f"--rate-configs must be >= 0 (got {self.collision_configs})")
        if self.collision_repeats < 1:
            raise ValueError(f"--rate-repeats must be >= 1 (got {self.collision_repeats})")
        if self.batch_trials < 0:
            raise ValueError(f"--batch-trials must be >= 0 (got {self.batch_trials})")
        if self.batch_size < 1:
            raise ValueError(f"--batch-size must be >= 1 (got {self.batch_size})")
        if not self.strategies:
            raise ValueError("--strategies needs at least one strategy")
        for name in self.strategies:
            make_policy(name)  # ValueError naming the known strategies
        if len(set(self.strategies)) != len(self.strategies):
            raise ValueError("--strategies lists a strategy twice")
        if not Path(self.scene).is_file():
            raise ValueError(f"--scene: no such file {self.scene}")


@dataclass(frozen=True)
class PickPlaceTrial:
    """One strategy on one seed. Times in seconds (wall clock, one core).

    Attributes:
        index: trial index; ``seed`` its planner seed.
        iterations: iterations to solve (``budget + 1`` when unsolved).
        steps: planner iterations actually performed.
        stopped_by: ``"solved"``, ``"budget"``, ``"time_limit"`` or ``"exhausted"``.
        planning_time_s: the planner's own time (``RunResult.planning_time_s``).
        nodes: tree nodes at the end (root and failed samples included).
        failed_edges: edges that could not be planned (red nodes).
        checks, check_seconds: collision queries and the time inside them.
        motion_calls, motion_seconds: OMPL planning calls and the time inside
            them (their collision checks included).
        ik_calls, ik_seconds: IK queries and the time inside them.
    """

    index: int
    seed: int
    solved: bool
    iterations: int
    steps: int
    stopped_by: str
    planning_time_s: float
    nodes: int
    failed_edges: int
    checks: int
    check_seconds: float
    motion_calls: int
    motion_seconds: float
    ik_calls: int
    ik_seconds: float


def run_trial(strategy: str, index: int, config: PickPlaceConfig) -> PickPlaceTrial:
    """Plan the scene with ``strategy`` from trial ``index``'s seed."""
    scene = cached_scene(config.scene)
    world = scene.world
    seed = planner_seed(config.seed, index)
    planner = scene.planner(strategy=strategy, seed=seed)
    world.collision.reset_counters()
    world.stats.reset()
    result = planner.run(budget=config.budget, time_limit=config.time_limit_s, until_solved=True)
    stats, col = world.stats, world.collision
    return PickPlaceTrial(
        index=index,
        seed=seed,
        solved=result.solved,
        iterations=iterations_to_solve(result.solved, result.iterations, budget=config.budget),
        steps=result.iterations,
        stopped_by=result.stopped_by,
        planning_time_s=result.planning_time_s,
        nodes=len(planner.tree),
        failed_edges=planner.tree.failed_count,
        checks=col.checks,
        check_seconds=col.check_seconds,
        motion_calls=stats.motion_calls,
        motion_seconds=stats.motion_seconds,
        ik_calls=stats.ik_calls,
        ik_seconds=stats.ik_seconds,
    )


def _collect(
    config: PickPlaceConfig, workers: int, progress: ProgressFn | None
) -> dict[str, list[PickPlaceTrial]]:
    """Every (strategy, trial) job, in-process or on ``workers`` spawned processes."""
    jobs = [(name, i, config) for i in range(config.trials) for name in config.strategies]
    out: dict[str, list[PickPlaceTrial]] = {name: [] for name in config.strategies}

    def done(job: tuple, trial: PickPlaceTrial) -> None:
        out[job[0]].append(trial)
        if progress:
            progress(job[0], 1)

    run_jobs(run_trial, jobs, workers=workers, initializer=cached_scene, initargs=(config.scene,),
             done=done)
    return out


def _ratio(num: float, den: float) -> float | None:
    return num / den if den > 0 else None


def _strategy_json(trials: list[PickPlaceTrial], budget: int, grid: list[int]) -> dict[str, Any]:
    its = [t.iterations for t in trials]
    s = summarize(its, budget=budget)
    planning = sum(t.planning_time_s for t in trials)
    return {
        "solved": sum(t.solved for t in trials),
        "n": s.n,
        "solved_fraction": s.solved,
        "mean_iterations": s.mean,
        "std_iterations": s.std,
        "median_iterations": s.median,
        "success_by_budget": success_by_budget(its, grid),
        "planning_time_s": distribution([t.planning_time_s for t in trials]),
        "checks_per_second": _ratio(sum(t.checks for t in trials),
                                    sum(t.check_seconds for t in trials)),
        "check_share": _ratio(sum(t.check_seconds for t in trials), planning),
        "ompl_share": _ratio(sum(t.motion_seconds for t in trials), planning),
        "ik_share": _ratio(sum(t.ik_seconds for t in trials), planning),
        "iterations": its,
        "trials": {f.name: [getattr(t, f.name) for t in trials] for f in fields(PickPlaceTrial)},
    }


def measure_collision_rates(
    scene: Any, *, configs: int = 3000, repeats: int = 5, seed: int = 0,
    progress: ProgressFn | None = None, batch_size: int = 25,
) -> dict[str, Any]:
    """Collision queries per second: a bare pybullet loop vs our checker.

    ``configs`` arm configurations are drawn uniformly within the arm's joint
    limits (``np.random.default_rng([seed, 2])``); the rest of the robot and
    the bodies are as in the scene's start state. On the same configurations:

    * ``raw``: :func:`~hcsp.bench.collision_rates.raw_query_rate` (joints set one
      by one, ``performCollisionDetection`` + ``getContactPoints``, no
      filtering); ``raw_batched``: the same with one batched joint reset;
    * ``checked``: :func:`~hcsp.bench.collision_rates.checked_query_rate` on
      states (limits, placement, allowed-collision filtering);
    * ``group_checker``: ``PybulletWorld.group_checker(start, "arm")``, what
      the motion planner calls without the broad phase;
    * ``batched``: the broad phase first, ``batch_size`` configurations per call
      (:meth:`~hcsp.domains.manipulation.domain.ManipulationWorld.free_filter`),
      the group checker for the configurations it does not clear: what the
      motion planner calls with ``batch_checks`` on; ``broad_phase`` the broad
      phase alone (``broad_phase_free`` the fraction it clears).

    Each rate is measured ``repeats`` times, interleaved, and the best (largest)
    is reported, because the machine is noisy; every repeat is kept too.
    """
    from hcsp.bench.collision_rates import checked_query_rate, raw_query_rate

    world = scene.world
    col = world.collision
    space = world.space("arm")
    rng = np.random.default_rng([seed, 2])
    Q = rng.uniform(space.lower, space.upper, size=(configs, space.lower.size))
    start = scene.start_state
    states = [start.with_parts(arm=q) for q in Q]
    rows = list(Q)

    def group_rate() -> float:
        check = col.group_checker(start, "arm")
        t0 = time.perf_counter()
        for q in rows:
            check(q)
        return len(rows) / (time.perf_counter() - t0)

    free_filter = world.free_filter(start, "arm", force=True) or (
        lambda q: np.zeros(len(q), dtype=bool))
    cleared = [0]

    def batched_rate(alone: bool = False) -> float:
        check = col.group_checker(start, "arm")
        t0 = time.perf_counter()
        for i in range(0, len(Q), batch_size):
            chunk = Q[i:i + batch_size]
            free = free_filter(chunk)
            cleared[0] = cleared[0] + int(free.sum()) if alone else cleared[0]
            if not alone:
                for q in chunk[~free]:
                    check(q)
        return len(Q) / (time.perf_counter() - t0)

    measures: dict[str, Callable[[], float]] = {
        "raw": lambda: raw_query_rate(col, Q),
        "raw_batched": lambda: raw_query_rate(col, Q, batched=True),
        "checked": lambda: checked_query_rate(col, states),
        "group_checker": group_rate,
        "batched": batched_rate,
        "broad_phase": lambda: batched_rate(alone=True),
    }
    runs: dict[str, list[float]] = {k: [] for k in measures}
    colliding = sum(col.collision(s) is not None for s in states)  # also warms up
    for _ in range(repeats):
        for key, fn in measures.items():
            runs[key].append(fn())
        if progress:
            progress(COLLISION_TASK, 1)
    col.reset_counters()
    best = {k: max(v) for k, v in runs.items()}
    return {
        "configs": configs,
        "arm_joints": int(space.lower.size),
        "seed": [seed, 2],
        "colliding_fraction": colliding / configs,
        "repeats": repeats,
        "statistic": f"best (largest) of {repeats} interleaved repeats per rate, because "
        "the machine is noisy; all repeats in 'runs'",
        "raw_per_s": best["raw"],
        "raw_batched_per_s": best["raw_batched"],
        "checked_per_s": best["checked"],
        "group_checker_per_s": best["group_checker"],
        "batched_per_s": best["batched"],
        "broad_phase_per_s": best["broad_phase"],
        "broad_phase_free": cleared[0] / (repeats * configs),
        "batch_size": batch_size,
        "batched_vs_group_checker": best["batched"] / best["group_checker"],
        "checked_vs_raw": best["checked"] / best["raw"],
        "group_checker_vs_raw": best["group_checker"] / best["raw"],
        "checked_vs_raw_batched": best["checked"] / best["raw_batched"],
        "group_checker_vs_raw_batched": best["group_checker"] / best["raw_batched"],
        "target_ratio": 0.8,
        "runs": runs,
    }


def run_pick_place(
    config: PickPlaceConfig, *, progress: ProgressFn | None = None, grid_points: int = 40
) -> dict[str, Any]:
    """Run every strategy for every trial, then the collision-rate comparison.

    Keyword Args:
        progress: called as trials (and collision repeats) finish (:data:`ProgressFn`).
        grid_points: how many log-spaced budgets ``success_by_budget`` reports.

    Returns:
        Plain JSON-able data: the configuration, per strategy the statistics
        and per-trial columns, the z-test of the first two strategies, the
        thesis's figures, the collision rates and wall times (s).
    """
    config.validate()
    workers = default_workers() if config.workers is None else int(config.workers)
    workers = min(workers, config.trials * len(config.strategies))
    t0 = time.perf_counter()
    raw = _collect(config, workers, progress)
    trials_wall = time.perf_counter() - t0
    grid = budget_grid(config.budget, points=grid_points)
    strategies = {
        name: _strategy_json(sorted(raw[name], key=lambda t: t.index), config.budget, grid)
        for name in config.strategies
    }
    names = list(config.strategies)
    z_test = ratio = None
    if len(names) >= 2:
        a, b = (summarize(strategies[n]["iterations"], budget=config.budget) for n in names[:2])
        z, p = compare(a, b)
        z_test = {"z": z if math.isfinite(z) else None, "p": p, "a": names[0], "b": names[1]}
        ratio = _ratio(b.mean, a.mean)
    rates = None
    t1 = time.perf_counter()
    if config.collision_configs:
        rates = measure_collision_rates(
            cached_scene(config.scene), configs=config.collision_configs,
            repeats=config.collision_repeats, seed=config.seed, progress=progress,
            batch_size=config.batch_size,
        )
    batch = None
    t2 = time.perf_counter()
    if config.batch_trials:
        from hcsp.bench.batch_checks import compare_batch_checks

        batch = compare_batch_checks(
            cached_scene(config.scene), trials=config.batch_trials, strategy=names[0],
            seed=config.seed, budget=config.budget, time_limit_s=config.time_limit_s)
    settings = asdict(config)
    del settings["strategies"]  # their names are the keys of "strategies" below
    settings.update(scene=display_path(config.scene), workers=workers)
    return {
        "domain": "pick_and_place",
        **settings,
        "cpu_count": os.cpu_count(),
        "strategies": strategies,
        "z_test": z_test,
        "ratio": ratio,
        "thesis": THESIS_PICK_PLACE,
        "collision_rate": rates,
        "batch_checks": batch,
        "wall_time_s": {"trials": trials_wall, "collision_rate": t2 - t1,
                        "batch_checks": time.perf_counter() - t2},
    }
