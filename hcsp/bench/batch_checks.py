"""Batched collision checking on and off, seed for seed, in one process (for ``hcsp bench``).

:func:`compare_batch_checks` plans a scene from the same planner seeds twice
per seed, with the broad phase on and off
(:attr:`~hcsp.domains.manipulation.domain.ManipulationWorld.batch_checks`),
the two arms interleaved (on, off, off, on, ...) so that machine noise hits both
alike, and reports per arm the planning time per trial and the configurations
checked per second inside planning: every configuration the motion planner
had decided (by pybullet, or by the broad phase alone), over the time inside
pybullet checks and the broad phase (its construction per edge included).
It also says whether each seed grew the same tree (signature digest) both ways.
"""

from __future__ import annotations

import hashlib
import statistics
import time
from typing import Any

from hcsp.bench.gates import planner_seed


def _arm(scene: Any, strategy: str, seed: int, budget: int, time_limit_s: float,
         batched: bool) -> dict[str, Any]:
    world = scene.world
    world.batch_checks = batched
    world.collision.reset_counters()
    world.stats.reset()
    planner = scene.planner(strategy=strategy, seed=seed)
    result = planner.run(budget=budget, time_limit=time_limit_s, until_solved=True)
    col, st = world.collision, world.stats
    decided = col.checks + st.filter_free
    seconds = col.check_seconds + st.filter_seconds
    return {
        "solved": result.solved,
        "iterations": result.iterations,
        "planning_time_s": result.planning_time_s,
        "pybullet_checks": col.checks,
        "pybullet_seconds": col.check_seconds,
        "filter_configs": st.filter_configs,
        "filter_free": st.filter_free,
        "filter_seconds": st.filter_seconds,
        "configs_per_s": decided / seconds if seconds > 0 else None,
        "tree": hashlib.sha256(repr(planner.tree.signature()).encode()).hexdigest(),
    }


def compare_batch_checks(scene: Any, *, trials: int = 30, strategy: str = "mcts",
                         seed: int = 0, budget: int = 2000,
                         time_limit_s: float = 60.0) -> dict[str, Any]:
    """Plan ``trials`` seeds (:func:`~hcsp.bench.gates.planner_seed` ``(seed, i)``) with the
    broad phase on and off; plain JSON-able data (times in s)."""
    world = scene.world
    before = world.batch_checks
    runs: dict[str, list[dict[str, Any]]] = {"on": [], "off": []}
    t0 = time.perf_counter()
    try:
        for i in range(trials):
            s = planner_seed(seed, i)
            order = ("on", "off") if i % 2 == 0 else ("off", "on")
            for arm in order:
                runs[arm].append(_arm(scene, strategy, s, budget, time_limit_s, arm == "on"))
    finally:
        world.batch_checks = before
    arms = {}
    for arm, rows in runs.items():
        times = [r["planning_time_s"] for r in rows]
        decided = sum(r["pybullet_checks"] + r["filter_free"] for r in rows)
        seconds = sum(r["pybullet_seconds"] + r["filter_seconds"] for r in rows)
        arms[arm] = {
            "solved": sum(r["solved"] for r in rows),
            "median_planning_time_s": statistics.median(times) if times else None,
            "configs_per_s": decided / seconds if seconds > 0 else None,
            "pybullet_checks": sum(r["pybullet_checks"] for r in rows),
            "filter_configs": sum(r["filter_configs"] for r in rows),
            "filter_free": sum(r["filter_free"] for r in rows),
            "trials": {k: [r[k] for r in rows] for k in rows[0]} if rows else {},
        }
    on, off = arms["on"], arms["off"]
    same = sum(a == b for a, b in zip(on["trials"].get("tree", []),
                                      off["trials"].get("tree", []), strict=True))
    return {
        "trials": trials, "strategy": strategy, "seed": seed, "budget": budget,
        "time_limit_s": time_limit_s,
        "order": "interleaved per seed: on, off for even trials, off, on for odd ones",
        "arms": arms,
        "same_tree": same,
        "planning_time_ratio_off_on": (off["median_planning_time_s"] / on["median_planning_time_s"]
                                       if on["median_planning_time_s"] else None),
        "configs_per_s_ratio_on_off": (on["configs_per_s"] / off["configs_per_s"]
                                       if on["configs_per_s"] and off["configs_per_s"]
                                       else None),
        "wall_time_s": time.perf_counter() - t0,
    }
