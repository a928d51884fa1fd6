"""The interleaved planning and execution benchmark of thesis §6.2 (Fig. 6.3).

Each trial plans ``scenes/glasses_to_bin.yaml`` once, from the planner seed
:func:`~hcsp.bench.gates.planner_seed` ``(seed, i)``, and keeps its
:class:`~hcsp.execution.trace.PlanningTrace`. Planning does not depend on where
the robot is, so every traversal policy is then evaluated on that same trace
(:func:`~hcsp.execution.trace.replay`): the robot moves on the shared clock
while the tree grows, knowing at each iteration the nodes created before it;
the clock advances by each iteration's *measured* duration, or by
``iteration_time_s`` to model a slower (or faster) planner. A trial's outcome
per policy is the **execution time after planning** (s): the time from the
end of planning until the robot stands at the goal — back towards the root if
it is on a wrong branch, then down the solution. For the conservative policy
it is the whole solution's duration. Unsolved trials have none and are left
out of the distributions (counted in ``unsolved``).

Policies are named by their ``b`` (§6.1.3): ``1`` greedy, ``inf``
conservative, ``dynamic`` the tree's current average branching factor, or a
fixed number ``> 1`` (``b=1.1``). Results are sorted by trial index and do not
depend on the number of workers; with measured iteration times they vary a
little from run to run (the trees do not), with ``iteration_time_s`` they
are exactly reproducible.
"""

from __future__ import annotations

import math
import os
import time
from collections import Counter
from collections.abc import Callable
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

import numpy as np

from hcsp.bench.common import cached_scene, display_path
from hcsp.bench.gates import default_workers, planner_seed
from hcsp.bench.pool import run_jobs
from hcsp.execution import Conservative, Greedy, MinExpectedTraversals, TraversalPolicy
from hcsp.execution.trace import record_trace, replay
from hcsp.policies import make_policy

DEFAULT_SCENE = Path(__file__).resolve().parents[2] / "scenes" / "glasses_to_bin.yaml"
"""The repository's three-glasses-into-a-bin scene (thesis §6.2, Fig. 6.2)."""

THESIS_INTERLEAVE: dict[str, Any] = {
    "ordering": ["dynamic", "greedy", "conservative"],
    "b_observed": {"min": 1.0, "max": 1.3, "mode": 1.1},
    "note": "§6.2 reports no numbers for Fig. 6.3, only that dynamic b generally finished "
    "fastest, then greedy, then conservative, and that dynamic b ranged 1-1.3 within and "
    "between trials, 1.1 the most common value",
}
"""What thesis §6.2 says about Fig. 6.3."""

ProgressFn = Callable[[int], None]
"""``progress(trials_just_finished)`` in the calling process."""


def policy_name(b: str) -> str:
    """The strategy name of a ``--b`` value: greedy, conservative, dynamic or ``b=X``."""
    return {"1": "greedy", "inf": "conservative", "dynamic": "dynamic"}.get(b, f"b={b}")


def parse_b(text: str) -> tuple[str, ...]:
    """``--b`` values (``1``, ``inf``, ``dynamic`` or a number > 1), normalised.

    Raises:
        ValueError: a value is none of these, or one is given twice (one line).
    """
    out: list[str] = []
    for raw in text.split(","):
        item = raw.strip().lower()
        if item in ("inf", "infinity", "∞"):
            item = "inf"
        elif item != "dynamic":
            try:
                b = float(item)
            except ValueError:
                raise ValueError(f"--b: expected 1, inf, dynamic or a number >= 1, "
                                 f"got {raw.strip()!r}") from None
            if not b >= 1.0 or math.isnan(b):
                raise ValueError(f"--b: a branching factor must be >= 1, got {raw.strip()!r}")
            item = "inf" if math.isinf(b) else f"{b:g}"
        if item in out:
            raise ValueError(f"--b lists {item} twice")
        out.append(item)
    return tuple(out)


def make_traversal(b: str) -> TraversalPolicy:
    """A fresh traversal policy for a normalised ``--b`` value."""
    if b == "1":
        return Greedy()
    if b == "inf":
        return Conservative()
    return MinExpectedTraversals(None if b == "dynamic" else float(b))


@dataclass(frozen=True)
class InterleaveConfig:
    """What to run.

    Attributes:
        trials: planner runs (trial ``i`` uses planner seed ``planner_seed(seed, i)``).
        bs: normalised ``--b`` values (:func:`parse_b`), one traversal policy each.
        seed: the benchmark seed planner seeds derive from.
        strategy: the search strategy.
        budget: maximum planner iterations per trial.
        time_limit_s: maximum planning seconds per trial (unsolved when reached).
        iteration_time_s: modelled duration of every planning iteration (s);
            None: the measured ones.
        scene: the scene file.
        workers: worker processes (None: all cores; 1 runs in-process).
    """

    trials: int = 30
    bs: tuple[str, ...] = ("1", "inf", "dynamic")
    seed: int = 0
    strategy: str = "mcts"
    budget: int = 2000
    time_limit_s: float = 60.0
    iteration_time_s: float | None = None
    scene: str = str(DEFAULT_SCENE)
    workers: int | None = None

    def validate(self) -> None:
        """Raise ValueError with a one-line message on a bad setting."""
        for flag, value in (("--trials", self.trials), ("--budget", self.budget)):
            if value < 1:
                raise ValueError(f"{flag} must be >= 1 (got {value})")
        if not self.time_limit_s > 0.0:
            raise ValueError(f"--time-limit must be > 0 (got {self.time_limit_s})")
        if self.iteration_time_s is not None and not (
                self.iteration_time_s > 0.0 and math.isfinite(self.iteration_time_s)):
            raise ValueError(f"--iteration-time must be a finite number > 0 "
                             f"(got {self.iteration_time_s})")
        if self.seed < 0:
            raise ValueError(f"--seed must be >= 0 (got {self.seed})")
        if self.workers is not None and self.workers < 1:
            raise ValueError(f"--workers must be >= 1 (got {self.workers})")
        if not self.bs:
            raise ValueError("--b needs at least one value")
        if tuple(parse_b(",".join(self.bs))) != tuple(self.bs):
            raise ValueError(f"--b values must be normalised (parse_b), got {self.bs}")
        make_policy(self.strategy)  # ValueError naming the known strategies
        if not Path(self.scene).is_file():
            raise ValueError(f"--scene: no such file {self.scene}")


def run_trial(index: int, config: InterleaveConfig) -> dict[str, Any]:
    """Plan trial ``index`` once and replay every traversal policy over it (plain data)."""
    scene = cached_scene(config.scene)
    seed = planner_seed(config.seed, index)
    trace = record_trace(scene, seed=seed, strategy=config.strategy, budget=config.budget,
                         time_limit=config.time_limit_s)
    tree = trace.tree
    solution = tree.solution()
    on_solution = set(solution)
    out: dict[str, Any] = {
        "index": index, "seed": seed, "solved": trace.solved, "stopped_by": trace.stopped_by,
        "iterations": trace.iterations, "planning_s": trace.planning_s, "nodes": len(tree),
        "failed_edges": tree.failed_count, "solution_edges": max(len(solution) - 1, 0),
        "solution_s": sum(tree[i].trajectory.duration_s for i in solution[1:]
                          if tree[i].trajectory is not None),
        "policies": {},
    }
    for b in config.bs:
        policy = make_traversal(b)
        run = replay(trace, policy, iteration_time_s=config.iteration_time_s)
        before = [m for m in run.moves if m.t <= run.planning_s]
        at_end = before[-1].b if before else 0
        out["policies"][policy_name(b)] = {
            "execution_after_s": run.execution_after_s,
            "traversals_after": run.traversals_after,
            "clock_at_planning_end_s": run.planning_s,
            "moves_during_planning": len(before),
            "on_solution_at_planning_end": at_end in on_solution if trace.solved else None,
            "b_used": [round(v, 4) for v in getattr(policy, "b_used", [])],
        }
    return out


def _stats(values: list[float]) -> dict[str, Any]:
    v = np.asarray(values, dtype=np.float64)
    if not len(v):
        return {"n": 0, "mean": None, "std": None, "median": None, "min": None, "max": None}
    return {"n": len(v), "mean": float(v.mean()),
            "std": float(v.std(ddof=1)) if len(v) > 1 else 0.0,
            "median": float(np.median(v)), "min": float(v.min()), "max": float(v.max())}


def b_observed(values: list[float]) -> dict[str, Any]:
    """min, max and mode (values rounded to 0.1, as the thesis reports) of the b used."""
    if not values:
        return {"min": None, "max": None, "mode": None, "counts": {}, "decisions": 0}
    counts = Counter(round(v, 1) for v in values)
    mode = min(counts, key=lambda k: (-counts[k], k))
    return {"min": round(min(values), 3), "max": round(max(values), 3), "mode": mode,
            "counts": {f"{k:.1f}": counts[k] for k in sorted(counts)},
            "decisions": len(values)}


def _paired(trials: list[dict], a: str, b: str) -> dict[str, Any]:
    """``a`` against ``b`` on the same solved trials: mean difference (s), wins/ties/losses."""
    d = np.array([t["policies"][a]["execution_after_s"] - t["policies"][b]["execution_after_s"]
                  for t in trials if t["solved"]], dtype=np.float64)
    if not len(d):
        return {"n": 0}
    se = float(d.std(ddof=1) / math.sqrt(len(d))) if len(d) > 1 else 0.0
    return {"n": len(d), "mean_difference_s": float(d.mean()), "se_s": se,
            "t": float(d.mean() / se) if se > 0 else None,
            "faster": int((d < -1e-9).sum()), "equal": int((abs(d) <= 1e-9).sum()),
            "slower": int((d > 1e-9).sum())}


def summarize(config: InterleaveConfig, trials: list[dict]) -> dict[str, Any]:
    """Per policy the distribution of execution time after planning (and b for dynamic)."""
    solved = [t for t in trials if t["solved"]]
    strategies: dict[str, Any] = {}
    for b in config.bs:
        name = policy_name(b)
        samples = [t["policies"][name]["execution_after_s"] for t in solved]
        entry: dict[str, Any] = {"b": 1 if b == "1" else (b if b in ("inf", "dynamic")
                                                          else float(b))}
        entry.update(_stats(samples))
        entry["samples"] = samples
        entry["traversals_after"] = [t["policies"][name]["traversals_after"] for t in solved]
        entry["on_solution_at_planning_end"] = sum(
            bool(t["policies"][name]["on_solution_at_planning_end"]) for t in solved)
        if b == "dynamic":
            entry["b_observed"] = b_observed(
                [v for t in trials for v in t["policies"][name]["b_used"]])
        strategies[name] = entry
    names = list(strategies)
    paired = {f"{a} vs {c}": _paired(trials, a, c) for k, a in enumerate(names)
              for c in names[k + 1:]}
    return {"strategies": strategies, "paired": paired, "unsolved": len(trials) - len(solved)}


def run_interleave(config: InterleaveConfig, *,
                   progress: ProgressFn | None = None) -> dict[str, Any]:
    """Run every trial and summarise (plain JSON-able data; times in seconds)."""
    config.validate()
    workers = default_workers() if config.workers is None else int(config.workers)
    workers = min(workers, config.trials)
    t0 = time.perf_counter()
    trials = run_jobs(run_trial, [(i, config) for i in range(config.trials)], workers=workers,
                      initializer=cached_scene, initargs=(config.scene,),
                      done=(lambda job, r: progress(1)) if progress else None)
    wall = time.perf_counter() - t0
    settings = asdict(config)
    settings.update(scene=display_path(config.scene), workers=workers, bs=list(config.bs))
    solved = [t for t in trials if t["solved"]]
    return {
        "domain": "glasses_to_bin",
        **settings,
        "iteration_time": ("measured: each planning iteration's own duration"
                           if config.iteration_time_s is None
                           else f"modelled: {config.iteration_time_s:g} s per iteration"),
        **summarize(config, trials),
        "planning": {"iterations": _stats([t["iterations"] for t in solved]),
                     "planning_s": _stats([t["planning_s"] for t in solved]),
                     "solution_s": _stats([t["solution_s"] for t in solved])},
        "trials_detail": trials,
        "thesis": THESIS_INTERLEAVE,
        "cpu_count": os.cpu_count(),
        "wall_time_s": wall,
    }
