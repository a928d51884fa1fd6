"""The parallel-search benchmark (thesis §7.1.1): speed-up with workers, per backend.

For each backend (``local``: spawned processes; ``ray``: Ray actors) and each
worker count N, the scene is planned ``trials`` times from the seeds
:func:`~hcsp.bench.gates.planner_seed` ``(seed, i)`` by the driver
:func:`~hcsp.parallel.factory.make_driver` makes for the schedule (``mode``;
None: the scene's default), until the first solution, the iteration budget or
the time limit; the same seeds run once more with the plain in-process planner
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

The backends run one after the other, each with only its own processes alive
(an idle Ray instance takes ~7 % of a core here); within a backend, trials are
interleaved — trial i runs with every worker count before trial i + 1 — so a
change in the machine's load falls on every configuration alike. For Ray a
local instance is started with as many logical CPUs as its actors need. The
machine's load averages before and after are part of the result.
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
from hcsp.parallel.factory import check_mode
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
        mode: the schedule (:data:`~hcsp.parallel.factory.MODES`; None: the
            scene's default, :func:`~hcsp.parallel.factory.default_mode`). With
            one worker ``shortening`` shortens inline (the same tree).
        in_flight: the tree schedules' expansions in flight (None: the workers).
        inprocess: also run the plain in-process planner.
        expansion_timeout_s: the backends' per-expansion timeout.
        speculate_after_s: the shortening schedule's speculation delay (s; None:
            never, :mod:`hcsp.parallel.speculation`).
    """

    scene: str = DEFAULT_SCENE
    workers: tuple[int, ...] = (1, 2)
    backends: tuple[str, ...] = BACKENDS
    trials: int = 10
    seed: int = 0
    strategy: str = "mcts"
    budget: int = 3000
    time_limit_s: float = 120.0
    mode: str | None = None
    in_flight: int | None = None
    inprocess: bool = True
    expansion_timeout_s: float = 300.0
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
        check_speculate_after(self.speculate_after_s, what="--speculate-after")
        check_mode(self.mode, in_flight=self.in_flight)
        if not Path(self.scene).is_file():
            raise ValueError(f"--scene {self.scene}: no such file")
        make_policy(self.strategy)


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
    speculated: int | None = None  # shortening schedule: iterations speculated to fail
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
        if any(t.speculated is not None for t in self.trials):  # shortening schedule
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

        return LocalBackend(workers=workers, timeout_s=config.expansion_timeout_s)
    from hcsp.parallel.ray_backend import RayBackend

    return RayBackend(workers=workers, timeout_s=config.expansion_timeout_s)


def _inprocess_trial(scene: Any, index: int, config: ParallelConfig) -> Trial:
    seed = planner_seed(config.seed, index)
    planner = scene.planner(strategy=config.strategy, seed=seed)
    t0 = time.perf_counter()
    result = planner.run(budget=config.budget, time_limit=config.time_limit_s)
    wall = time.perf_counter() - t0
    return Trial(index, seed, result.solved, wall, result.iterations, result.iterations)


def _parallel_trial(scene: Any, spec: Any, backend: Any, index: int,
                    config: ParallelConfig, mode: str) -> Trial:
    from hcsp.parallel import Schedule, make_driver

    seed = planner_seed(config.seed, index)
    schedule = Schedule(mode, config.in_flight, config.speculate_after_s)
    driver = make_driver(scene.planner(strategy=config.strategy, seed=seed), backend, spec,
                         schedule=schedule)
    result = driver.run(budget=config.budget, time_limit=config.time_limit_s)
    backend.drain()  # abandoned expansions finish before the next trial starts
    return Trial(index, seed, result.solved, result.wall_s, result.iterations,
                 result.expansions, result.lost,
                 *((result.speculated, result.speculation_held)
                   if result.mode == "shortening" else ()))


def add_speedups(backends: dict[str, dict[str, Any]], base: dict[str, Any] | None) -> None:
    """Add each configuration's speed-ups over its backend's 1 worker (with the paired
    bootstrap interval) and over the in-process planner ``base`` (if measured)."""
    for per in backends.values():
        one = per.get("1")
        for s in per.values():
            if one is not None:
                s["speedup_wall"] = one["median_wall_s"] / s["median_wall_s"]
                s["speedup_wall_ci95"] = list(median_ratio_ci(
                    one["trials"]["wall_s"], s["trials"]["wall_s"]))
                s["speedup_expansions_per_s"] = s["expansions_per_s"] / one["expansions_per_s"]
                s["speedup_wall_median_per_trial"] = float(np.median(
                    np.asarray(one["trials"]["wall_s"]) / np.asarray(s["trials"]["wall_s"])))
            if base is not None:
                s["speedup_wall_vs_inprocess"] = base["median_wall_s"] / s["median_wall_s"]


def run_parallel_bench(config: ParallelConfig, *, progress: ProgressFn | None = None
                       ) -> dict[str, Any]:
    """Run every configuration for every trial; plain JSON-able data.

    Keyword Args:
        progress: ``progress(key, 1)`` after each trial; keys ``"inprocess"``
            and ``"BACKEND/N"``.

    Raises:
        BackendError: a backend cannot start.
    """
    from hcsp.parallel import SceneSpec, default_mode
    from hcsp.scene import load_scene

    config.validate()
    if "ray" in config.backends:  # fail before any trial, not after the local ones
        from hcsp.parallel.ray_backend import import_ray

        import_ray()
    load_before = os.getloadavg()
    t_start = time.perf_counter()
    scene = load_scene(config.scene)
    spec = SceneSpec.from_scene(scene)
    mode = config.mode or default_mode(scene.planner(strategy=config.strategy), spec)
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
                    res.trials.append(_parallel_trial(scene, spec, backend, i, config, mode))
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
    add_speedups(backends, base)
    settings = asdict(config)
    settings.update(workers=list(config.workers), backends=list(config.backends), mode=mode)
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
