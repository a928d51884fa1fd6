"""``hcsp bench tamp2018``: the 2018 platform-independent TAMP benchmark, imported and planned.

The work is :mod:`hcsp.bench.tamp2018`; ``--ompl-log`` writes OMPL's benchmark
log format (:mod:`hcsp.bench.ompl_log`), which ``ompl_benchmark_statistics.py``
turns into a Planner Arena database.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

from hcsp.cli import UserError, one_line_errors
from hcsp.cli.bench_common import benchmark, check_output, fmt, make_console, make_progress

EPILOG = """\
what is measured:
  Every instance under --problems (a PDDL problem <family>_pb<suffix>.pddl with its
  XML scene <family><suffix>.xml or <family>.xml) is imported like `hcsp import
  tamp2018` does and planned --trials times, trial i from the planner seed of
  SeedSequence([seed, i]), until the first solution or --time-limit. Per instance:
  solved fraction, planning time (median, p90; the planner's clock), iterations and
  the symbolic plans (Fast Downward calls) the PDDL action requested.

example:
  hcsp bench tamp2018 --problems assets/benchmarks/tamp-2018 --trials 10 \\
      --time-limit 300 --json tamp2018.json --plot tamp2018.png --ompl-log tamp2018.log
  ompl_benchmark_statistics tamp2018.*.log -d benchmark.db   # for Planner Arena
"""


@benchmark
def _register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("tamp2018", help="the 2018 TAMP benchmark (Lagriffoul et al.): import "
                       "and plan every instance; solved, planning time, OMPL log",
                       description="Import and plan the instances of the 2018 "
                                   "platform-independent TAMP benchmark found in a folder.",
                       epilog=EPILOG, formatter_class=argparse.RawDescriptionHelpFormatter)
    one_line_errors(p)
    p.add_argument("--problems", type=Path, required=True, metavar="DIR",
                   help="a folder holding benchmark problems (searched recursively)")
    p.add_argument("--only", default=None, metavar="A,B,...",
                   help="only these instances (names like hanoi3, blocksworldC, clutter7)")
    p.add_argument("--trials", type=int, default=10, metavar="N", help="seeds per instance")
    p.add_argument("--time-limit", type=float, default=300.0, metavar="S",
                   help="planning seconds per trial; unsolved when reached (default 300)")
    p.add_argument("--seed", type=int, default=0, metavar="N")
    p.add_argument("--strategy", default="mcts", metavar="NAME")
    p.add_argument("--workers", type=int, default=1, metavar="N", help="worker processes")
    p.add_argument("--scenes", type=Path, default=Path(".hcsp-bench/tamp2018"), metavar="DIR",
                   help="where the imported scenes are written (default .hcsp-bench/tamp2018)")
    p.add_argument("--solutions", type=Path, default=None, metavar="DIR",
                   help="write each solved trial's solution record here (for checking)")
    p.add_argument("--json", default=None, metavar="FILE", help="write the figures as JSON")
    p.add_argument("--plot", default=None, metavar="FILE.png", help="write a PNG")
    p.add_argument("--ompl-log", type=Path, default=None, metavar="FILE",
                   help="also write OMPL benchmark logs (one per instance: FILE with the "
                        "instance name before its suffix when there are several)")
    p.add_argument("-q", "--quiet", action="store_true", help="no progress bar")
    p.set_defaults(func=_run)


def _run(args: argparse.Namespace) -> int:
    from hcsp.bench.tamp2018 import find_instances, plot_tamp2018, run_tamp2018, write_ompl_logs

    if args.trials < 1 or args.workers < 1 or not args.time_limit > 0:
        raise UserError("--trials and --workers must be >= 1, --time-limit > 0")
    if not args.problems.is_dir():
        raise UserError(f"--problems {args.problems}: not a folder")
    instances = find_instances(args.problems)
    if args.only:
        wanted = args.only.split(",")
        unknown = set(wanted) - {i.name for i in instances}
        if unknown:
            raise UserError(f"--only: no instance {sorted(unknown)[0]!r} (found: "
                            f"{', '.join(i.name for i in instances)})")
        instances = [i for i in instances if i.name in wanted]
    if not instances:
        raise UserError(f"--problems {args.problems}: no *_pb*.pddl problem with its XML scene")
    json_path = check_output(args.json)
    plot_path = check_output(args.plot, ".png")
    t0 = time.perf_counter()
    with make_progress(args.quiet) as bar:
        tasks = {i.name: bar.add_task(i.name, total=args.trials) for i in instances}
        data = run_tamp2018(instances, scenes_dir=args.scenes, trials=args.trials,
                            time_limit_s=args.time_limit, seed=args.seed,
                            strategy=args.strategy, workers=args.workers,
                            solutions_dir=args.solutions,
                            progress=lambda name, n: bar.advance(tasks[name], n))
    _print(data, time.perf_counter() - t0)
    if json_path is not None:
        import json

        json_path.write_text(json.dumps(data, indent=1) + "\n", encoding="utf-8")
    if plot_path is not None:
        plot_tamp2018(data, plot_path)
    if args.ompl_log is not None:
        for path in write_ompl_logs(data, args.ompl_log):
            print(f"wrote {path}")
    return 0


def _print(data: dict, elapsed: float) -> None:
    from rich.table import Table

    table = Table(title=f"tamp-2018: {data['trials']} trials per instance, {data['strategy']}, "
                        f"time limit {data['time_limit_s']:g} s, seed {data['seed']}")
    for col in ("instance", "solved", "time median / p90 (s)", "iterations median",
                "symbolic plans median"):
        table.add_column(col, justify="left" if col == "instance" else "right")
    for name, i in data["instances"].items():
        t = i["planning_time_s"]
        table.add_row(name, f"{i['solved']}/{i['n']}", f"{fmt(t['median'], 1)} / "
                      f"{fmt(t['p90'], 1)}", fmt(i["iterations"]["median"], 0),
                      fmt(i["symbolic_plans"]["median"], 0))
    out = make_console()
    out.print(table)
    out.print(f"{elapsed:.1f} s wall time on {data['workers']} worker(s)")
