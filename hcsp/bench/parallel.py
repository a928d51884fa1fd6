"""The parallel-search benchmark (thesis §7.1.1): speed-up with workers, per backend.

For each backend (``local``: spawned processes; ``ray``: Ray actors) and each
worker count N, the scene is planned ``trials`` times from the seeds
:func:`~hcsp.bench.gates.planner_seed` ``(seed, i)`` with N expansions in
flight (``k = N``), until the first solution, the iteration budget or the
time limit; the same seeds run once more with the plain in-process planner
(:meth:`Planner.run`, no worker processes) as the baseline. Measured per
configuration:

* ``median_wall_s``: median over trials of the wall time to the solution
  (unsolved trials count with the time they ran), in seconds, workers
  already started (their start-up, ``setup_s``, is reported apart);
* ``expansions_per_s``: expansions folded into trees over all trials divided
  by the trials' total wall time;
* speed-ups over the same backend's 1-worker configuration — compare like
  with like: one worker process with the driver waiting on it — and over the
  in-process planner; ``speedup_wall_ci95`` is a 95 % paired (by seed)
  percentile-bootstrap interval of the wall-time speed-up
  (:func:`~hcsp.bench.stats.median_ratio_ci`), wide when times are heavy-tailed.

Trials are interleaved — trial i runs in every configuration before trial
i + 1 — so a change in the machine's load during the benchmark falls on
every configuration alike. Every backend's workers stay up (idle) all along;
for Ray a local instance is started with as many logical CPUs as its actors
need. The machine's load averages before and after are part of the result.
"""

from __future__ import annotations

import os
import time
from collections.abc import Callable
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from hcsp.bench.gates import planner_seed
from hcsp.bench.stats import median_ratio_ci
from hcsp.parallel.idle import DEFAULT_IDLE_SPIN_S, check_idle_spin
from hcsp.parallel.speculation import DEFAULT_SPECULATE_AFTER_S, check_speculate_after
from hcsp.policies import make_policy

BACKENDS: tuple[str, ...] = ("local", "ray")
DEFAULT_SCENE = str(Path(__file__).resolve().parents[2] / "scenes" / "table_clearing.yaml")
ProgressFn = Callable[[str, int], None]


@dataclass(frozen=True)
class ParallelConfig:
    """What to run.

    Attributes:
        scene: the scene file.
        workers: worker counts to compare (1 should be among them).
        backends: any of :data:`BACKENDS`.
        trials: trials per configuration (trial i has the same seed in each).
        seed: the seed planner seeds derive from.
        strategy: the search strategy.
        budget: maximum iterations per trial.
        time_limit_s: maximum wall seconds per trial (unsolved when reached).
        deterministic: fold outcomes in dispatch order (else as they arrive).
        inprocess: also run the plain in-process planner.
        expansion_timeout_s: the backends' per-expansion timeout.
        pending: MCTS's pending scheme (``"visit"``, ``"loss"``; None: default).
        pipeline: with N >= 2 workers, the pipelined driver
            (:class:`~hcsp.parallel.pipeline.PipelinedPlanner`: the sequential
            tree, the dive overlapped) instead of N expansions in flight; with 1
            worker the usual driver (also the sequential tree).
        trees: with N >= 2 workers, N independent trees, one expansion in flight
            each, the first to solve ending the trial
            (:class:`~hcsp.parallel.roots.IndependentTrees`, root parallelization;
            tree 0 has the trial's seed); a trial's ``iterations`` are then the
            winner's (tree 0's when none solved), its ``expansions`` all trees' and
            its ``winner`` the winning tree's index (-1: none solved).
        defer_shortening: with N >= 2 workers, the sequential search on one
            worker and path shortening on the others
            (:class:`~hcsp.parallel.refine.RefiningPlanner`: the sequential tree
            and trajectories; a trial ends when every edge is shortened).
        idle_spin_s: how long (s) an idle worker polls for its next job before
            it blocks (:mod:`hcsp.parallel.idle`; 0, the default: at once).
        speculate_after_s: with ``defer_shortening``, how long (s) an iteration
            runs before it is speculated to fail (:mod:`hcsp.parallel.speculation`;
            None: never).
    """

    scene: str = DEFAULT_SCENE
    workers: tuple[int, ...] = (1, 2)
    backends: tuple[str, ...] = BACKENDS
    trials: int = 10
    seed: int = 0
    strategy: str = "mcts"
    budget: int = 3000
    time_limit_s: float = 120.0
    deterministic: bool = False
    inprocess: bool = True
    expansion_timeout_s: float = 300.0
    pending: str | None = None
    pipeline: bool = False
    trees: bool = False
    defer_shortening: bool = False
    idle_spin_s: float = DEFAULT_IDLE_SPIN_S
    speculate_after_s: float | None = DEFAULT_SPECULATE_AFTER_S

    def validate(self) -> None:
        """Raise ValueError with a one-line message on a bad setting."""
        for flag, value in (("--trials", self.trials), ("--budget", self.budget)):
            if value < 1:
                raise ValueError(f"{flag} must be >= 1 (got {value})")
        if not self.workers or any(w < 1 for w in self.workers):
            raise ValueError(f"--workers must be integers >= 1 (got {list(self.workers)})")
        if len(set(self.workers)) != len(self.workers):
            raise ValueError("--workers needs distinct counts")
        if not self.backends or any(b not in BACKENDS for b in self.backends):
            raise ValueError(f"--backends: any of {', '.join(BACKENDS)} "
                             f"(got {', '.join(self.backends)})")
        if not self.time_limit_s > 0.0:
            raise ValueError(f"--time-limit must be > 0 (got {self.time_limit_s})")
        if self.seed < 0:
            raise ValueError(f"--seed must be >= 0 (got {self.seed})")
        check_idle_spin(self.idle_spin_s, what="--idle-spin")
        check_speculate_after(self.speculate_after_s, what="--speculate-after")
        if not Path(self.scene).is_file():
            raise ValueError(f"--scene {self.scene}: no such file")
        policy = make_policy(self.strategy)
        if self.pending is not None and not hasattr(policy, "pending"):
            raise ValueError(f"--pending: strategy {self.strategy!r} has none (only mcts)")
        if self.pipeline and (self.deterministic or self.pending is not None):
            raise ValueError("--pipeline folds in order by itself and has nothing pending: "
                             "drop --deterministic / --pending")
        if self.trees and (self.pipeline or self.pending is not None):
            raise ValueError("--trees runs one expansion per tree, nothing pending, no "
                             "pipeline: drop --pipeline / --pending")
        if self.defer_shortening and (self.trees or self.deterministic
                                      or self.pending is not None):
            raise ValueError("--defer-shortening runs the sequential search (alone or with "
                             "--pipeline): drop --trees / --deterministic / --pending")


@dataclass
class Trial:
    """One run. Times in seconds (wall clock)."""

    index: int
    seed: int
    solved: bool
    wall_s: float
    iterations: int
    expansions: int
    lost: int = 0
    winner: int | None = None  # independent trees: the tree that solved first (-1: none)
    speculated: int | None = None  # deferred shortening: iterations speculated to fail
    speculation_held: int | None = None  # ... and of those, the ones that did


@dataclass
class ConfigResult:
    """Every trial of one configuration, and its start-up time (s)."""

    backend: str
    workers: int
    setup_s: float = 0.0
    trials: list[Trial] = field(default_factory=list)

    def summary(self) -> dict[str, Any]:
        walls = [t.wall_s for t in self.trials]
        keys = ["seed", "solved", "wall_s", "iterations", "expansions"]
        if any(t.winner is not None for t in self.trials):  # independent trees
            keys.append("winner")
        if any(t.speculated is not None for t in self.trials):  # deferred shortening
            keys += ["speculated", "speculation_held"]
        total = sum(walls)
        return {
            "workers": self.workers,
            "median_wall_s": float(np.median(walls)),
            "mean_wall_s": float(np.mean(walls)),
            "expansions_per_s": sum(t.expansions for t in self.trials) / total if total else 0.0,
            "solved": sum(t.solved for t in self.trials),
            "n": len(self.trials),
            "median_iterations": float(np.median([t.iterations for t in self.trials])),
            "lost": sum(t.lost for t in self.trials),
            "setup_s": self.setup_s,
            "trials": {k: [getattr(t, k) for t in self.trials] for k in keys},
        }


def _make_backend(name: str, workers: int, config: ParallelConfig):
    if name == "local":
        from hcsp.parallel import LocalBackend

        return LocalBackend(workers=workers, timeout_s=config.expansion_timeout_s,
                            idle_spin_s=config.idle_spin_s)
    from hcsp.parallel.ray_backend import RayBackend

    return RayBackend(workers=workers, timeout_s=config.expansion_timeout_s,
                      idle_spin_s=config.idle_spin_s)


def _inprocess_trial(scene: Any, index: int, config: ParallelConfig) -> Trial:
    seed = planner_seed(config.seed, index)
    planner = scene.planner(strategy=config.strategy, seed=seed)
    t0 = time.perf_counter()
    result = planner.run(budget=config.budget, time_limit=config.time_limit_s)
    wall = time.perf_counter() - t0
    return Trial(index, seed, result.solved, wall, result.iterations, result.iterations)


def _parallel_trial(scene: Any, backend: Any, workers: int, index: int,
                    config: ParallelConfig) -> Trial:
    from hcsp.parallel import parallel_planner
    from hcsp.parallel.refine import RefiningPlanner

    seed = planner_seed(config.seed, index)
    if config.trees and workers > 1:
        from hcsp.parallel.roots import independent_trees

        driver: Any = independent_trees(scene, backend, trees=workers, strategy=config.strategy,
                                        seed=seed, deterministic=config.deterministic)
    elif config.defer_shortening and not config.pipeline and workers > 1:
        from hcsp.parallel import SceneSpec

        driver = RefiningPlanner(scene.planner(strategy=config.strategy, seed=seed),
                                 backend, SceneSpec.from_scene(scene),
                                 speculate_after_s=config.speculate_after_s)
    elif config.pipeline and workers > 1:
        from hcsp.parallel import SceneSpec
        from hcsp.parallel.pipeline import PipelinedPlanner

        driver = PipelinedPlanner(scene.planner(strategy=config.strategy, seed=seed),
                                  backend, SceneSpec.from_scene(scene),
                                  defer_shortening=config.defer_shortening)
    else:
        driver = parallel_planner(scene, backend, strategy=config.strategy, seed=seed,
                                  in_flight=workers, deterministic=config.deterministic,
                                  pending=config.pending)
    result = driver.run(budget=config.budget, time_limit=config.time_limit_s)
    backend.drain()  # abandoned expansions finish before the next trial starts
    return Trial(index, seed, result.solved, result.wall_s, result.iterations,
                 result.expansions, result.lost, getattr(result, "winner", None),
                 *((result.speculated, result.speculation_held)
                   if isinstance(driver, RefiningPlanner) else ()))


def run_parallel_bench(config: ParallelConfig, *, progress: ProgressFn | None = None
                       ) -> dict[str, Any]:
    """Run every configuration for every trial; plain JSON-able data.

    Keyword Args:
        progress: ``progress(key, 1)`` after each trial; keys ``"inprocess"``
            and ``"BACKEND/N"``.

    Raises:
        BackendError: a backend cannot start.
    """
    from hcsp.parallel import SceneSpec
    from hcsp.scene import load_scene

    config.validate()
    if "ray" in config.backends:  # fail before any trial, not after the local ones
        from hcsp.parallel.ray_backend import import_ray

        import_ray()
    load_before = os.getloadavg()
    t_start = time.perf_counter()
    scene = load_scene(config.scene)
    spec = SceneSpec.from_scene(scene)
    baseline = ConfigResult("inprocess", 0)
    results: list[ConfigResult] = []
    # one backend after another, each with only its own processes alive (an idle
    # Ray instance takes ~7 % of a core here); its worker counts interleave by trial
    for phase, name in enumerate(config.backends):
        owns_ray = False
        if name == "ray":
            from hcsp.parallel.ray_backend import connect

            owns_ray = connect(None, num_cpus=sum(config.workers))
        configs: list[tuple[ConfigResult, Any]] = []
        try:
            for n in config.workers:
                backend = _make_backend(name, n, config)
                configs.append((ConfigResult(name, n), backend))
                t0 = time.perf_counter()
                backend.start(spec)
                configs[-1][0].setup_s = time.perf_counter() - t0
            for i in range(config.trials):
                for res, backend in configs:
                    res.trials.append(_parallel_trial(scene, backend, res.workers, i, config))
                    if progress:
                        progress(f"{res.backend}/{res.workers}", 1)
                if config.inprocess and phase == 0:
                    baseline.trials.append(_inprocess_trial(scene, i, config))
                    if progress:
                        progress("inprocess", 1)
        finally:
            for _, backend in configs:
                backend.close()
            if owns_ray:
                import ray

                ray.shutdown()
        results.extend(res for res, _ in configs)
    backends: dict[str, dict[str, Any]] = {}
    for res in results:
        backends.setdefault(res.backend, {})[str(res.workers)] = res.summary()
    base = baseline.summary() if config.inprocess else None
    for per in backends.values():
        one = per.get("1")
        for s in per.values():
            if one is not None:
                s["speedup_wall"] = one["median_wall_s"] / s["median_wall_s"]
                s["speedup_wall_ci95"] = list(median_ratio_ci(
                    one["trials"]["wall_s"], s["trials"]["wall_s"]))
                s["speedup_expansions_per_s"] = s["expansions_per_s"] / one["expansions_per_s"]
            if base is not None:
                s["speedup_wall_vs_inprocess"] = base["median_wall_s"] / s["median_wall_s"]
    settings = asdict(config)
    settings.update(workers=list(config.workers), backends=list(config.backends))
    return {
        "benchmark": "parallel",
        **settings,
        "cpu_count": os.cpu_count(),
        "load_before": list(load_before),
        "load_after": list(os.getloadavg()),
        "backends": backends,
        "inprocess": base,
        "wall_time_s": time.perf_counter() - t_start,
    }
