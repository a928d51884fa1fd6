"""Pooling ``hcsp bench parallel`` runs: the trials of several seed sets as one sample.

The wall time to a solution of a manipulation scene is bimodal (most trials
solve in a few seconds, the others take several times longer), so the median
of one set of 20 trials moves by seconds with which trials fall on either
side. Runs of the same scene, schedule, strategy and settings from different
``--seed`` values are independent trials of the same configuration; pooled,
their medians and the paired bootstrap interval of the speed-up are those of
one larger sample.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

from hcsp.bench.parallel import ConfigResult, Trial, add_speedups

#: settings that must agree for runs to be pooled
SAME = ("scene", "mode", "strategy", "budget", "time_limit_s", "in_flight",
        "speculate_after_s", "workers")


def _trials(summary: dict[str, Any]) -> list[Trial]:
    cols = summary["trials"]
    n = len(cols["wall_s"])
    out = []
    for i in range(n):
        extra = ((cols["speculated"][i], cols["speculation_held"][i])
                 if "speculated" in cols else ())
        out.append(Trial(i, cols["seed"][i], cols["solved"][i], cols["wall_s"][i],
                         cols["iterations"][i], cols["expansions"][i], 0, *extra))
    return out


def pool_parallel_runs(runs: Sequence[dict[str, Any]],
                       names: Sequence[str] | None = None) -> dict[str, Any]:
    """One result in ``run_parallel_bench``'s shape holding every trial of ``runs``.

    Raises:
        ValueError: fewer than two runs, runs of different settings, or a seed that
            occurs twice (the same trial counted twice); the message names the run.
    """
    names = list(names) if names is not None else [f"run {i}" for i in range(len(runs))]
    if len(runs) < 2:
        raise ValueError("pooling needs at least two runs")
    first = runs[0]
    for name, run in zip(names[1:], runs[1:], strict=True):
        for key in SAME:
            if run.get(key) != first.get(key):
                raise ValueError(f"{name}: {key} is {run.get(key)!r}, not {first.get(key)!r} "
                                 f"as in {names[0]}")
        if sorted(run["backends"]) != sorted(first["backends"]):
            raise ValueError(f"{name}: backends {', '.join(sorted(run['backends']))}, not "
                             f"{', '.join(sorted(first['backends']))} as in {names[0]}")
    backends: dict[str, dict[str, Any]] = {}
    for backend in first["backends"]:
        for workers in first["backends"][backend]:
            res = ConfigResult(backend, int(workers))
            lost = 0
            for run in runs:
                s = run["backends"][backend][workers]
                res.trials.extend(_trials(s))
                res.setup_s = max(res.setup_s, s["setup_s"])
                lost += s["lost"]
            seeds = [t.seed for t in res.trials]
            if len(set(seeds)) != len(seeds):
                raise ValueError(f"{backend}/{workers}: a seed occurs in two runs (pool runs "
                                 "of different --seed values)")
            summary = res.summary()
            summary["lost"] = lost
            backends.setdefault(backend, {})[workers] = summary
    base = None
    if all(run.get("inprocess") for run in runs):
        res = ConfigResult("inprocess", 0)
        for run in runs:
            res.trials.extend(_trials(run["inprocess"]))
        base = res.summary()
    add_speedups(backends, base)
    return {
        **{k: first.get(k) for k in ("benchmark", *SAME, "cpu_count")},
        "trials": sum(run["trials"] for run in runs),
        "seed": [run["seed"] for run in runs],
        "pooled": list(names),
        "load_before": first["load_before"],
        "load_after": runs[-1]["load_after"],
        "backends": backends,
        "inprocess": base,
        "wall_time_s": sum(run["wall_time_s"] for run in runs),
    }
