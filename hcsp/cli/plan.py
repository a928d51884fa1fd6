"""``hcsp plan SCENE``: load a scene file, plan it, print (and save) what was found."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path
from typing import Any

import numpy as np

from hcsp.cli import UserError, one_line_errors
from hcsp.cli.arguments import add_plugin_argument, positive_int, positive_seconds, seed_int
from hcsp.cli.parallel_flags import (
    add_schedule_arguments,
    add_worker_arguments,
    parallel_summary_lines,
    refuse_schedule_without_workers,
    run_parallel,
)
from hcsp.core.failure_summary import FailureSummary, failure_summary
from hcsp.core.search import RunResult
from hcsp.core.state import State
from hcsp.core.tree import EdgeStatus, TrajectoryTree
from hcsp.policies import POLICIES

DESCRIPTION = """\
Plan a scene file: build its world and action hierarchy, then grow the
trajectory tree with a search strategy until a solution is found, the
iteration budget is spent or the time limit passes. Flags override the
scene's `defaults:` section.
"""

EPILOG = """\
examples:
  hcsp plan scenes/gates_3.yaml
  hcsp plan scenes/gates_8.yaml --strategy normalized --seed 7 --budget 5000
  hcsp plan scenes/gates_3.yaml --time-limit 2.5 --json result.json
  hcsp plan scenes/pick_and_place.yaml --seed 3 --json pick.json
  hcsp plan scenes/gates_8.yaml --record run.rrd     # then: hcsp replay run.rrd --check
  hcsp plan scenes/table_clearing.yaml --workers 2   # 2 local processes, the scene's schedule
  hcsp plan scenes/gates_8.yaml --workers 2 --parallel tree-ordered   # reproducible tree
  hcsp plan scenes/table_clearing.yaml --ray         # on Ray actors (a local Ray instance)
  hcsp plan scenes/table_clearing.yaml --ray HOST:6379 --workers 16   # on a Ray cluster
  hcsp plan examples/plugin/scenes/lift_glass.yaml --plugin hcsp_example_plugin

parallel search (thesis §7.1.1): with --workers N or --ray, expansions (sample
a state, plan its edge) run as plain-data jobs on workers that built the scene
once; the tree, the policy and the observers stay here. --parallel picks the
schedule; by default a scene whose edges are planned motions (manipulation)
runs `shortening`: the sequential search one iteration at a time, each arm
path's shortening (it changes neither an edge's outcome nor where it ends) on
a worker the search leaves idle, and an iteration running past
--speculate-after taken to fail so the search goes on meanwhile (taken back if
it succeeds) -- the sequential tree and trajectories, node for node. A scene
with cheap edges (gates) runs `tree`: one shared tree with K = --in-flight
expansions (default N) in flight, MCTS counting each pending one as a virtual
visit of its source, outcomes folded as they arrive; `tree-ordered` folds them
in dispatch order, so the same seed and K give the same tree on any backend
(K = 1: the in-process tree). A worker that crashes, or exceeds
--expansion-timeout, costs one failed edge.

exit status: 0 solved, 1 not solved within the budget/time limit,
2 bad input (the scene file or a flag; one line on stderr).

--json FILE writes {scene, strategy, seed, solved, iterations, planning_time_s,
nodes, edges, failed, succeeded, solution: [{node, action_path, state}, ...],
failure_summary: [{action_path, attempts, node_ids, failures, planning_time_s,
estimate, reasons: [{pattern, count, example, node_ids}]}, ...]} (the solution runs from
the root, node 0, to the goal node; the failure summary has one entry per
action tried, most failures first, each failure grouped by its reason with the
numbers as #; estimate: the policy's mean success μ of the attempts, null
without values). The text output ends with the actions that failed.

For manipulation scenes `solution` is instead a record an outside program can
replay: {robot_urdf, world: [{name, urdf, pose, scale, movable} for URDF bodies,
{name, shape, pose, movable} for primitive and mesh bodies], waypoints:
[{t, joints: {urdf joint: value}, objects: {name: pose}, attached: {name:
link or null}}], segments: [{action, action_path, node, start, end}]} (poses
[x, y, z, qx, qy, qz, qw] in the world frame; paths repo-relative, or absolute
for generated files; a shape is {kind: box|cylinder|sphere|mesh, size | radius,
length | mesh, scale, origin, color, mass, collision, collision_file}), and the node
list moves to `solution_nodes`.
"""


def register(sub: argparse._SubParsersAction) -> None:
    """Add the ``plan`` subcommand to the top-level subparsers."""
    parser = sub.add_parser(
        "plan",
        help="plan a scene file and print the solution",
        description=DESCRIPTION,
        epilog=EPILOG,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    parser.add_argument("scene", metavar="SCENE", help="a scene file, e.g. scenes/gates_3.yaml")
    parser.add_argument(
        "--strategy",
        choices=list(POLICIES),
        help="search strategy (default: the scene's, else mcts)",
    )
    parser.add_argument(
        "--seed", type=seed_int, metavar="N", help="planner seed, >= 0 (default: the scene's)"
    )
    parser.add_argument(
        "--budget",
        type=positive_int,
        metavar="N",
        help="maximum iterations, >= 1 (default: the scene's, else 10000)",
    )
    parser.add_argument(
        "--time-limit",
        type=positive_seconds,
        metavar="SECONDS",
        help="stop after this much planning time (default: the scene's, else none)",
    )
    parser.add_argument(
        "--json", metavar="FILE", type=Path, help="also write the result as JSON to FILE"
    )
    parser.add_argument(
        "--keep-going",
        action="store_true",
        help="keep planning after the first solution, until the budget or time limit",
    )
    par = parser.add_argument_group("parallel search (thesis §7.1.1)")
    add_worker_arguments(par, ray_workers_help="default with --ray: the cluster's CPUs")
    add_schedule_arguments(par)
    add_plugin_argument(parser)
    parser.add_argument(
        "--record",
        metavar="FILE.rrd",
        type=Path,
        help="record the run to a Rerun file (replay: hcsp replay FILE.rrd; view: rerun FILE.rrd)",
    )

    one_line_errors(parser)
    parser.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Plan ``args.scene``; 0 when solved, 1 when not (UserError for bad input)."""
    from hcsp.scene import SceneError, load_scene

    try:
        scene = load_scene(args.scene)
    except SceneError as exc:
        raise UserError(str(exc)) from None
    strategy = args.strategy or scene.defaults.strategy
    seed = scene.defaults.seed if args.seed is None else args.seed
    budget = scene.defaults.budget if args.budget is None else args.budget
    time_limit = scene.defaults.time_limit if args.time_limit is None else args.time_limit

    if args.workers is not None or args.ray is not None:
        if args.record is not None:
            raise UserError("--record cannot be combined with --workers or --ray "
                            "(hcsp replay --check re-plans one expansion at a time)")
        result, planner, par_info = run_parallel(args, scene, strategy, seed, budget,
                                                 time_limit)
    else:
        refuse_schedule_without_workers(args)
        result, planner, par_info = _run_serial(args, scene, strategy, seed, budget,
                                                time_limit)
    values = planner.policy.value_arrays()
    report = plan_report(planner.tree, result, mu=None if values is None else values[0])
    report = {
        "scene": scene.name,
        "source": scene.source,
        "strategy": strategy,
        "seed": seed,
        "budget": budget,
        "time_limit": time_limit,
        **({"parallel": par_info} if par_info else {}),
        **report,
    }
    if args.json is not None:
        saved = dict(report)
        export = getattr(scene.world, "export_solution", None)
        if export is not None:
            saved["solution_nodes"] = report["solution"]
            saved["solution"] = export(planner.tree, result.solution) if result.solved else None
        try:
            args.json.write_text(json.dumps(saved, indent=2) + "\n", encoding="utf-8")
        except OSError as exc:
            raise UserError(f"{args.json}: cannot write: {exc.strerror or exc}") from None
    print(format_summary(report))
    if args.json is not None:
        print(f"wrote {args.json}")
    if args.record is not None:
        print(f"recorded {args.record} (replay: hcsp replay {args.record})")
    return 0 if result.solved else 1


def _run_serial(args: argparse.Namespace, scene, strategy: str, seed: int, budget: int,
                time_limit: float | None):
    planner = scene.planner(strategy=strategy, seed=seed)
    recorder = None
    if args.record is not None:
        recorder = _recorder(args.record, scene, strategy, seed, budget, time_limit,
                             until_solved=not args.keep_going)
        recorder.attach(planner)
    try:
        result = planner.run(budget=budget, time_limit=time_limit,
                             until_solved=not args.keep_going)
    finally:
        if recorder is not None:
            recorder.close(locals().get("result"))
    return result, planner, None


def _recorder(path: Path, scene, strategy: str, seed: int, budget: int,
              time_limit: float | None, *, until_solved: bool):
    """A :class:`~hcsp.record.RunRecorder` writing ``path`` (UserError if it cannot)."""
    from hcsp.record.recorder import RunInfo, RunRecorder

    if path.is_dir() or not path.parent.exists():
        raise UserError(f"{path}: cannot write a recording there (no such folder, or a folder)")
    info = RunInfo(strategy=strategy, seed=seed, budget=budget, time_limit=time_limit,
                   until_solved=until_solved, command=("hcsp", *sys.argv[1:]))
    try:
        return RunRecorder(path, scene, info)
    except (OSError, RuntimeError) as exc:
        raise UserError(f"{path}: cannot record: {exc}") from None


def plan_report(tree: TrajectoryTree, result: RunResult, *,
                mu: np.ndarray | None = None) -> dict[str, Any]:
    """The outcome of a run as plain data (the JSON of ``--json`` minus the scene part);
    ``mu``: the policy's posterior success by node id, for the failure summary's
    estimates."""
    counts = tree.edges_by_status()
    solution = [
        {
            "node": node_id,
            "action_path": list(tree[node_id].action_path),
            "state": tree[node_id].state.to_dict(),
            "is_goal": tree[node_id].is_goal,
        }
        for node_id in result.solution
    ]
    return {
        "solved": result.solved,
        "stopped_by": result.stopped_by,
        "iterations": result.iterations,
        "planning_time_s": result.planning_time_s,
        "nodes": len(tree),
        "edges": len(tree) - 1,
        "failed": counts[EdgeStatus.FAILED],
        "succeeded": counts[EdgeStatus.SUCCEEDED],
        "solution": solution,
        "failure_summary": failure_summary(tree, mu).to_json(),
    }


def _state_text(data: dict[str, Any]) -> str:
    state = State.from_dict(data)
    parts = []
    for name, value in state.parts.items():
        flat = value.reshape(-1)
        numbers = ", ".join(f"{x:.4g}" for x in flat)
        shown = numbers if flat.size == 1 else f"[{numbers}]"
        parts.append(f"{name}={shown}")
    parts.extend(sorted(state.facts))
    parts.extend(f"holding {obj}" for obj in sorted(state.attachments))
    return " ".join(parts)


def format_summary(report: dict[str, Any]) -> str:
    """A few lines for a human: outcome, counts, the solution step by step."""
    limit = report["time_limit"]
    lines = [
        f"scene       {report['scene']} ({report['source']})",
        f"strategy    {report['strategy']}, seed {report['seed']}, budget {report['budget']}"
        + (f", time limit {limit:g} s" if limit is not None else ""),
        f"solved      {'yes' if report['solved'] else 'no'} (stopped: {report['stopped_by']})",
        f"iterations  {report['iterations']}",
        f"planning    {report['planning_time_s']:.4f} s",
        *parallel_summary_lines(report.get("parallel")),
        f"nodes       {report['nodes']} ({report['edges']} edges: "
        f"{report['succeeded']} succeeded, {report['failed']} failed)",
    ]
    steps = report["solution"][1:]
    if report["solved"]:
        lines.append(f"solution    {len(steps)} steps")
        width = max((len(str(s["node"])) for s in steps), default=1)
        for i, step in enumerate(steps, 1):
            path = "/".join(step["action_path"])
            lines.append(
                f"  {i:>2}. node {step['node']:>{width}}  {path}  -> {_state_text(step['state'])}"
            )
    else:
        lines.append("solution    none")
    lines += summary_lines(report["failure_summary"])
    return "\n".join(lines)


def summary_lines(actions: list[dict[str, Any]]) -> list[str]:
    """The failure summary (its ``to_json`` form) as text lines."""
    return FailureSummary.from_json(actions).lines()


if __name__ == "__main__":  # pragma: no cover
    from hcsp.cli import main

    sys.exit(main(["plan", *sys.argv[1:]]))
