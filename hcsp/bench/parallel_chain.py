"""How sequential is a search? The dependency chain behind parallel speed-up (§7.1.1).

Tree-parallel search (:mod:`hcsp.parallel`) keeps k expansions in flight, so
each choice is made without the outcomes still out. That costs nothing when
the sequential planner's next choice does not depend on the last outcome,
and everything when it does. This analysis runs the plain sequential planner
(the in-process tree, node for node) and measures, per trial:

* ``dive_after_success``: of the iterations whose edge succeeded, the
  fraction after which the policy chose the new child next — the search
  dives, and the next expansion could not have been sent before this one
  came back;
* ``retry_after_failure``: of the failed ones, the fraction after which the
  policy chose the same source again;
* ``sample_share``: the share of expansion time spent generating the
  intermediate state (sampling, IK) rather than planning the edge to it;
* ``pipelined_2_speedup``: the sequential expansion time over a simulated
  two-worker schedule that starts iteration i + 1 as soon as iteration i's
  *sample* is known when i succeeds and i + 1 dives into its child (the
  child's state is the sample), else when i is done (:func:`pipelined_wall`,
  rule ``"dive"``). It reproduces the sequential tree, so it bounds what
  overlapping the dive could gain with 2 workers if every choice after a
  failure were also guessed right (no transfer costs, no wasted
  speculation, ``overhead_s`` per dispatch);
* ``exact_2_speedup``: the same with a choice after a failure waiting for
  every earlier iteration (rule ``"exact"``): the bound of a pipelined
  schedule that does not guess;
* ``oracle_2_speedup``: each iteration started as soon as the state it grows
  exists (rule ``"oracle"``): the bound of any schedule of these expansions;
* ``shortening_share``: the share of expansion time spent by OMPL shortening found
  paths (manipulation scenes; :attr:`BackendStats.simplify_seconds
  <hcsp.domains.manipulation.domain.BackendStats>`), work that decides neither an
  edge's success nor its end state;
* ``background_2_speedup``: the sequential expansion time over a simulated
  two-worker schedule that runs the sequential iterations one after another
  without their shortening and the shortenings as jobs of their own on
  whichever worker is idle (:func:`deferred_shortening_wall`): the sequential tree
  and trajectories, so the bound of deferring path shortening;
  ``background_exact_2_speedup``: the same with the iterations started as
  ``"exact"`` allows (deferred shortening together with a pipelined dive);
  ``speculative_2_speedup``: ``background_2_speedup`` with iterations that run
  longer than :data:`~hcsp.parallel.speculation.DEFAULT_SPECULATE_AFTER_S`
  speculated to fail (what the ``shortening`` schedule does by default).

All times are wall seconds on this machine.
"""

from __future__ import annotations

import math
import time
from collections import deque
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from itertools import pairwise
from typing import Any

import numpy as np

from hcsp.bench.gates import planner_seed
from hcsp.core.search import ExpansionContext, plan_sample, sample_option
from hcsp.core.tree import EdgeStatus
from hcsp.parallel.speculation import DEFAULT_SPECULATE_AFTER_S


@dataclass(frozen=True)
class StepTiming:
    """One sequential iteration.

    Attributes:
        source: the node expanded.
        node: the node it created.
        sample_s, plan_s: time to generate the intermediate state and to plan
            the edge (s).
        ok: the edge succeeded.
        reached_is_sample: the child's state is the sample's target (so a
            child expansion could start from the sample alone).
        shorten_s: the part of ``plan_s`` spent shortening the found path (s).
    """

    source: int
    node: int
    sample_s: float
    plan_s: float
    ok: bool
    reached_is_sample: bool
    shorten_s: float = 0.0


SCHEDULE_RULES: tuple[str, ...] = ("dive", "exact", "oracle")
"""When a traced iteration may start in :func:`pipelined_wall` (see there)."""


def _may_start(step: StepTiming, prev: StepTiming | None, prev_start: float,
               prev_end: float, end_all: float, *, rule: str, overhead_s: float) -> float:
    """When ``step`` may start after ``prev`` (started ``prev_start``, ended ``prev_end``;
    every earlier iteration ended by ``end_all``) under ``rule`` ``"serial"``,
    ``"dive"`` or ``"exact"`` (see :func:`pipelined_wall`; serial: never early)."""
    if prev is None:
        return 0.0
    if (rule != "serial" and prev.ok and prev.reached_is_sample
            and step.source == prev.node):  # a dive: from the parent's sample on
        return prev_start + prev.sample_s + overhead_s
    return (end_all if rule == "exact" else prev_end) + overhead_s


def pipelined_wall(steps: Sequence[StepTiming], *, workers: int = 2,
                   overhead_s: float = 0.002, rule: str = "dive") -> float:
    """Wall time (s) of the sequential iterations ``steps`` on ``workers`` workers, each
    started no earlier than a worker is free and ``overhead_s`` after it may start:

    * ``"dive"``: iteration i + 1 may start once iteration i's sample is known if i
      succeeded, its child is i + 1's source and its state is the sample; else once
      i is done (a choice after a failure guessed right without waiting for older
      iterations still being planned);
    * ``"exact"``: as ``"dive"``, but a choice that is not a dive waits for *every*
      earlier iteration (the policy needs the whole tree: what a pipelined
      schedule that keeps the sequential tree must do);
    * ``"oracle"``: each iteration may start once the state it grows exists (the
      sample of the iteration that made its source, when that is the child's
      state, else that iteration's end): the same expansions in the best order
      any schedule could give them.
    """
    if rule not in SCHEDULE_RULES:
        raise ValueError(f"rule must be one of {', '.join(SCHEDULE_RULES)}, got {rule!r}")
    free = [0.0] * workers
    end_all = 0.0
    prev: StepTiming | None = None
    prev_start = prev_end = 0.0
    made: dict[int, float] = {}  # node -> when its state is known
    for step in steps:
        if rule == "oracle":
            ready = made.get(step.source, 0.0) + (overhead_s if prev is not None else 0.0)
        else:
            ready = _may_start(step, prev, prev_start, prev_end, end_all, rule=rule,
                               overhead_s=overhead_s)
        w = int(np.argmin(free))
        start = max(ready, free[w])
        end = start + step.sample_s + step.plan_s
        free[w] = end
        if step.ok:
            made[step.node] = start + step.sample_s if step.reached_is_sample else end
        prev, prev_start, prev_end = step, start, end
        end_all = max(end_all, end)
    return end_all


def deferred_shortening_wall(steps: Sequence[StepTiming], *, rule: str = "serial",
                         workers: int = 2, overhead_s: float = 0.002,
                         speculate_after_s: float | None = None,
                         dropped_s: float = 0.03) -> float:
    """Wall time (s) of the sequential iterations ``steps`` on ``workers`` workers when
    path shortening is deferred: each iteration runs without its shortening
    (``sample_s + plan_s - shorten_s``) — the next choice needs only the edge's
    success and end state, which shortening does not change — and its shortening
    becomes a job of its own, ready ``overhead_s`` after the iteration ends. A free
    worker starts the next iteration once it may start, else the oldest
    shortening ready, unless that would leave no worker free when the next
    iteration may start (shortening never holds up the search). The
    wall time is when everything is done: every edge shortened as the sequential
    planner leaves it, so the same tree and trajectories.

    ``rule``: when an iteration may start — ``"serial"``: ``overhead_s`` after the
    previous one ends; ``"exact"``, ``"dive"``: as in :func:`pipelined_wall`
    (a diving iteration from its parent's sample on).

    With ``speculate_after_s`` (rule ``"serial"`` only), an iteration that runs
    longer than that is speculated to fail (:mod:`hcsp.parallel.speculation`): the
    next one may start on another worker ``speculate_after_s`` (plus
    ``overhead_s``) after it started, or when that worker frees before it ends.
    If it did fail the next iteration keeps that start; if it succeeded, the
    speculating worker stays busy until ``dropped_s`` after it ended (the
    speculative expansion it was running is thrown away) and the next
    iteration starts as usual.

    (Assumes the unshortened path passes the re-check whenever the shortened one
    does, and counts the re-check of the shortened path in the iteration:
    checking the longer unshortened path instead would cost somewhat more.)
    """
    if rule not in ("serial", "exact", "dive"):
        raise ValueError(f"rule must be serial, exact or dive, got {rule!r}")
    if speculate_after_s is not None and rule != "serial":
        raise ValueError("speculation is simulated with rule 'serial' only")
    free = [0.0] * workers
    shortenings: deque[tuple[float, float]] = deque()  # (ready, duration), oldest first
    prev: StepTiming | None = None
    prev_start = prev_end = end_all = 0.0
    prev_worker = 0
    for step in steps:
        ready = _may_start(step, prev, prev_start, prev_end, end_all, rule=rule,
                           overhead_s=overhead_s)
        others = [j for j in range(workers) if j != prev_worker]
        if (speculate_after_s is not None and prev is not None and others
                and prev_end - prev_start > speculate_after_s):
            spare = min(others, key=lambda j: free[j])
            spec_start = max(prev_start + speculate_after_s, free[spare]) + overhead_s
            if spec_start < ready and not prev.ok:
                ready = spec_start  # speculated past, and rightly
            elif spec_start < ready:
                free[spare] = max(free[spare], prev_end + dropped_s)
        while shortenings:  # idle workers shorten until this iteration may start
            w = int(np.argmin(free))
            start = max(free[w], shortenings[0][0])
            end = start + shortenings[0][1]
            others = min((f for j, f in enumerate(free) if j != w), default=math.inf)
            if start >= ready or (end > ready and others > ready):
                break  # it would hold up an iteration that may start
            free[w] = end
            shortenings.popleft()
        w = int(np.argmin(free))
        start = max(ready, free[w])
        end = free[w] = start + step.sample_s + step.plan_s - step.shorten_s
        if step.shorten_s > 0.0:
            shortenings.append((end + overhead_s, step.shorten_s))
        prev, prev_start, prev_end, prev_worker = step, start, end, w
        end_all = max(end_all, end)
    for ready, duration in shortenings:
        w = int(np.argmin(free))
        free[w] = max(free[w], ready) + duration
    return max(free)


def _simplify_seconds(scene: Any) -> float:
    """The scene world's running total of path-shortening time (s); 0 without one."""
    return float(getattr(getattr(scene.world, "stats", None), "simplify_seconds", 0.0))


def trace_sequential(scene: Any, *, seed: int, strategy: str = "mcts", budget: int = 3000,
                     time_limit_s: float = 120.0) -> tuple[list[StepTiming], Any]:
    """Run the sequential planner (propose, sample, plan, commit: the in-process tree)
    until solved, the budget or the time limit; returns the steps and the planner."""
    planner = scene.planner(strategy=strategy, seed=seed)
    planner.start()
    steps: list[StepTiming] = []
    t0 = time.perf_counter()
    while (not planner.tree.solved and planner.iteration < budget
           and time.perf_counter() - t0 < time_limit_s):
        exp = planner.propose()
        if exp is None:
            break
        parent = planner.tree[exp.selection.node_id]
        ctx = ExpansionContext(node_id=len(planner.tree), iteration=exp.iteration)
        ta = time.perf_counter()
        sample = sample_option(exp.option, parent.state, exp.rng, ctx)
        tb = time.perf_counter()
        shortened = _simplify_seconds(scene)
        result = plan_sample(exp.option, parent.state, sample, exp.rng, ctx)
        tc = time.perf_counter()
        shorten = _simplify_seconds(scene) - shortened
        node = planner.commit(exp, sample, result, tc - ta)
        same = result.reached is None or (sample.target is not None
                                          and result.reached == sample.target)
        steps.append(StepTiming(parent.id, node.id, tb - ta, tc - tb,
                                node.status == EdgeStatus.SUCCEEDED, bool(same),
                                min(max(shorten, 0.0), tc - tb)))
    return steps, planner


def chain_stats(steps: Sequence[StepTiming], *, overhead_s: float = 0.002) -> dict[str, Any]:
    """The per-trial figures of the module docstring for one sequential run."""
    pairs = list(pairwise(steps))
    after_ok = [b.source == a.node for a, b in pairs if a.ok]
    after_fail = [b.source == a.source for a, b in pairs if not a.ok]
    seq = float(sum(s.sample_s + s.plan_s for s in steps))
    wall2 = pipelined_wall(steps, workers=2, overhead_s=overhead_s)
    exact2 = pipelined_wall(steps, workers=2, overhead_s=overhead_s, rule="exact")
    oracle2 = pipelined_wall(steps, workers=2, overhead_s=overhead_s, rule="oracle")
    background2 = deferred_shortening_wall(steps, overhead_s=overhead_s)
    background_exact2 = deferred_shortening_wall(steps, rule="exact", overhead_s=overhead_s)
    speculative2 = deferred_shortening_wall(steps, overhead_s=overhead_s,
                                        speculate_after_s=DEFAULT_SPECULATE_AFTER_S)
    return {
        "iterations": len(steps),
        "successes": int(sum(s.ok for s in steps)),
        "dive_after_success": float(np.mean(after_ok)) if after_ok else None,
        "retry_after_failure": float(np.mean(after_fail)) if after_fail else None,
        "sample_share": float(sum(s.sample_s for s in steps) / seq) if seq > 0 else None,
        "expansion_s": seq,
        "pipelined_2_s": wall2,
        "pipelined_2_speedup": seq / wall2 if wall2 > 0 else None,
        "exact_2_speedup": seq / exact2 if exact2 > 0 else None,
        "oracle_2_speedup": seq / oracle2 if oracle2 > 0 else None,
        "shortening_share": float(sum(s.shorten_s for s in steps) / seq) if seq > 0 else None,
        "background_2_speedup": seq / background2 if background2 > 0 else None,
        "background_exact_2_speedup": (seq / background_exact2 if background_exact2 > 0
                                       else None),
        "speculative_2_speedup": seq / speculative2 if speculative2 > 0 else None,
    }


def run_chain_analysis(scene_path: str, *, trials: int, seed: int, strategy: str = "mcts",
                       budget: int = 3000, time_limit_s: float = 120.0,
                       progress: Callable[[int], None] | None = None) -> dict[str, Any]:
    """:func:`chain_stats` for ``trials`` sequential runs from the seeds
    :func:`~hcsp.bench.gates.planner_seed` ``(seed, i)`` (those of ``hcsp bench
    parallel``), with their medians."""
    from hcsp.scene import load_scene

    scene = load_scene(scene_path)
    rows = []
    for i in range(trials):
        s = planner_seed(seed, i)
        steps, planner = trace_sequential(scene, seed=s, strategy=strategy, budget=budget,
                                          time_limit_s=time_limit_s)
        rows.append({"seed": s, "solved": bool(planner.tree.solved), **chain_stats(steps)})
        if progress is not None:
            progress(1)
    keys = ("iterations", "dive_after_success", "retry_after_failure", "sample_share",
            "expansion_s", "pipelined_2_s", "pipelined_2_speedup", "exact_2_speedup",
            "oracle_2_speedup", "shortening_share", "background_2_speedup",
            "background_exact_2_speedup", "speculative_2_speedup")
    median = {k: float(np.median([r[k] for r in rows if r[k] is not None]))
              for k in keys if any(r[k] is not None for r in rows)}
    return {"benchmark": "parallel-chain", "scene": scene_path, "trials": trials,
            "seed": seed, "strategy": strategy, "median": median, "rows": rows}
