"""``hcsp bench tamp2018``: plan every instance of the 2018 TAMP benchmark found in a folder.

Instances are found by file name: every PDDL problem ``<family>_pb<suffix>.pddl``
under the folder with the XML scene ``<family><suffix>.xml`` (or, when there
is none, ``<family>.xml``) in the same folder tree. Each is imported once
(:mod:`hcsp.importers.tamp2018`) into ``scenes_dir`` and planned ``trials``
times from the seeds of :func:`hcsp.bench.gates.planner_seed` until the first
solution or the time limit. Per trial: solved, planning time (the planner's
clock, s), iterations, nodes, failed edges and the symbolic plans the PDDL
action requested; solved trials' solutions are written as ``hcsp plan --json``
records to ``solutions_dir`` when given (for the independent checker).
"""

from __future__ import annotations

import json
from collections.abc import Callable
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

from hcsp.bench.common import distribution
from hcsp.bench.gates import planner_seed
from hcsp.bench.pool import run_jobs


@dataclass(frozen=True)
class Instance:
    """One benchmark instance: its name, XML scene and PDDL problem."""

    name: str
    xml: Path
    problem: Path


def find_instances(folder: Path) -> list[Instance]:
    """Every ``*_pb*.pddl`` problem under ``folder`` paired with its XML (module docstring)."""
    out = []
    for problem in sorted(folder.rglob("*_pb*.pddl")):
        family, _, suffix = problem.stem.partition("_pb")
        suffix = suffix.lstrip("_")
        root = problem.parent
        xmls = {p.stem: p for p in root.rglob("*.xml")}
        xml = xmls.get(f"{family}{suffix}") or xmls.get(family)
        if xml is not None:
            out.append(Instance(f"{family}{suffix}", xml, problem))
    return out


@dataclass(frozen=True)
class Trial:
    """One instance on one seed (times in seconds)."""

    instance: str
    index: int
    seed: int
    solved: bool
    planning_time_s: float
    iterations: int
    nodes: int
    failed_edges: int
    symbolic_plans: int
    solution: str


_LOADED: dict[str, Any] = {}


def run_trial(scene_path: str, instance: str, index: int, seed0: int, strategy: str,
              time_limit_s: float, solutions_dir: str) -> Trial:
    """Plan one imported instance from trial ``index``'s seed."""
    from hcsp.scene import load_scene

    scene = _LOADED.get(scene_path)
    if scene is None:
        scene = _LOADED[scene_path] = load_scene(scene_path)
    seed = planner_seed(seed0, index)
    root = scene.root
    forget = getattr(root, "forget_plans", None)
    if forget is not None:  # every trial asks for its own plans, whichever worker runs it
        forget()
    planner = scene.planner(strategy=strategy, seed=seed)
    result = planner.run(budget=10**9, time_limit=time_limit_s, until_solved=True)
    written = ""
    if result.solved and solutions_dir:
        path = Path(solutions_dir) / f"{instance}-{index}.json"
        path.write_text(json.dumps({
            "scene": scene_path, "seed": seed, "solved": True,
            "solution": scene.world.export_solution(planner.tree, result.solution)}) + "\n",
            encoding="utf-8")
        written = str(path)
    return Trial(instance, index, seed, result.solved, result.planning_time_s,
                 result.iterations, len(planner.tree), planner.tree.failed_count,
                 getattr(root, "planner_calls", 0), written)


def run_tamp2018(instances: list[Instance], *, scenes_dir: Path, trials: int,
                 time_limit_s: float, seed: int = 0, strategy: str = "mcts", workers: int = 1,
                 solutions_dir: Path | None = None,
                 progress: Callable[[str, int], None] | None = None) -> dict[str, Any]:
    """Import and plan every instance; the figures as plain data."""
    from hcsp.importers.tamp2018.importer import import_problem

    scenes_dir.mkdir(parents=True, exist_ok=True)
    if solutions_dir is not None:
        solutions_dir.mkdir(parents=True, exist_ok=True)
    robots = {}
    jobs = []
    for inst in instances:
        done = import_problem(inst.xml, inst.problem, out=scenes_dir / f"{inst.name}.yaml")
        robots[inst.name] = done.robot.reason
        jobs += [(str(done.scene), inst.name, i, seed, strategy, time_limit_s,
                  str(solutions_dir or "")) for i in range(trials)]
    results = run_jobs(run_trial, jobs, workers=workers,
                       done=(lambda job, r: progress(job[1], 1)) if progress else None)
    out: dict[str, Any] = {"trials": trials, "time_limit_s": time_limit_s, "seed": seed,
                           "strategy": strategy, "workers": workers, "instances": {}}
    for inst in instances:
        rows = [r for r in results if r.instance == inst.name]
        out["instances"][inst.name] = {
            "xml": str(inst.xml), "problem": str(inst.problem), "robot": robots[inst.name],
            "solved": sum(r.solved for r in rows), "n": len(rows),
            "planning_time_s": distribution([r.planning_time_s for r in rows]),
            "iterations": distribution([float(r.iterations) for r in rows]),
            "symbolic_plans": distribution([float(r.symbolic_plans) for r in rows]),
            "runs": [asdict(r) for r in rows],
        }
    return out


def write_ompl_logs(data: dict[str, Any], path: Path) -> list[Path]:
    """The results in OMPL's benchmark log format: one experiment (file) per instance,
    the strategy as the planner, trials as runs."""
    from hcsp.bench.ompl_log import PlannerRuns, RunProperty, log_path_for, write_ompl_log

    props = [RunProperty("time", "REAL"), RunProperty("solved", "BOOLEAN"),
             RunProperty("iterations", "INTEGER"), RunProperty("nodes", "INTEGER"),
             RunProperty("failed_edges", "INTEGER"), RunProperty("symbolic_plans", "INTEGER")]
    written = []
    for name, inst in data["instances"].items():
        runs = [{"time": r["planning_time_s"], "solved": r["solved"],
                 "iterations": r["iterations"], "nodes": r["nodes"],
                 "failed_edges": r["failed_edges"], "symbolic_plans": r["symbolic_plans"]}
                for r in inst["runs"]]
        written.append(write_ompl_log(
            log_path_for(path, name, len(data["instances"])), experiment=f"tamp2018-{name}",
            planners=[PlannerRuns(data["strategy"], runs)], properties=props,
            time_limit_s=data["time_limit_s"], seed=data["seed"],
            total_time_s=sum(r["planning_time_s"] for r in inst["runs"])))
    return written


def plot_tamp2018(data: dict[str, Any], path: Path) -> None:
    """A PNG: solved fraction and planning time (median, p90) per instance."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    inst = list(data["instances"].values())
    names = [f"{n}\n{i['solved']}/{i['n']}" for n, i in data["instances"].items()]
    fig, (a, b) = plt.subplots(1, 2, figsize=(10, 3.8))
    a.bar(names, [i["solved"] / max(1, i["n"]) for i in inst], color="tab:green")
    a.set_ylim(0, 1.05)
    a.set_ylabel("solved fraction")
    limits = sorted({i.get("time_limit_s", data["time_limit_s"]) for i in inst})
    a.set_title(f"solved within {' / '.join(f'{t:g}' for t in limits)} s")
    med = [i["planning_time_s"]["median"] for i in inst]
    p90 = [i["planning_time_s"]["p90"] for i in inst]
    b.bar(names, p90, color="tab:blue", alpha=0.35, label="p90")
    b.bar(names, med, color="tab:blue", label="median")
    b.set_ylabel("planning time (s)")
    b.legend()
    for ax in (a, b):
        ax.tick_params(axis="x", rotation=45)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
