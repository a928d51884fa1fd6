"""``hcsp bench interleave``: thesis §6.2 (Fig. 6.3), traversal policies compared.

Registered with :func:`hcsp.cli.bench.benchmark` like the other benchmarks and
built from the shared helpers there; the work is :mod:`hcsp.bench.interleave`.
"""

from __future__ import annotations

import argparse
import time

from hcsp.cli import UserError, one_line_errors
from hcsp.cli.arguments import add_plugin_argument
from hcsp.cli.bench_common import (
    benchmark,
    check_output,
    fmt,
    make_console,
    make_progress,
    validated,
    write_results,
)

INTERLEAVE_EPILOG = """\
what is measured:
  Trial i plans the scene once from the planner seed SeedSequence([seed, i, 1])'s
  first 32-bit word, keeping the tree and every iteration's duration. The planner
  is never told where the robot is, so each traversal policy is replayed over that
  same planning run: the robot moves along succeeded edges on a clock shared with
  planning (edges take their trajectory's duration; virtual steps none), knowing at
  iteration i the nodes created before i. The clock advances by each iteration's
  measured duration, or by --iteration-time S to model a slower planner.
  A trial's outcome per policy is the execution time after planning (s): from the
  end of planning until the robot reaches the goal -- back towards the root if it
  is on a wrong branch, then down the solution. Conservative (b = inf) executes
  the whole solution after planning. Unsolved trials are left out.

  --b: 1 = greedy (§6.1.2), inf = conservative (§6.1.1), dynamic = minimum
  expected edge traversals (§6.1.3) with b the tree's current average branching
  factor, or a number > 1 for a fixed b.

output:
  A table per policy (mean, std, median, min, max of the execution time after
  planning; dynamic b's observed min / max / mode), paired comparisons on the same
  trials; --json FILE (per trial detail included), --plot FILE.png.

example:
  hcsp bench interleave --trials 30 --b 1,inf,dynamic --seed 0 \\
      --json docs/figures/interleave.json --plot docs/figures/interleave.png
"""


@benchmark
def _register_interleave(sub: argparse._SubParsersAction) -> None:
    from hcsp.policies import POLICIES

    p = sub.add_parser(
        "interleave",
        help="interleaved planning and execution: execution time after planning per "
        "traversal policy (Fig. 6.3)",
        description="Plan the thesis's three glasses into a bin task (§6.2) and compare\n"
        "the traversal policies of §6.1 on the same planning runs.",
        epilog=INTERLEAVE_EPILOG,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    one_line_errors(p)
    p.add_argument("--trials", type=int, default=30, metavar="N",
                   help="planning runs (default 30)")
    p.add_argument("--b", default="1,inf,dynamic", metavar="B,B,...",
                   help="traversal policies by b: 1 (greedy), inf (conservative), dynamic, "
                   "or a number > 1 (default 1,inf,dynamic)")
    p.add_argument("--seed", type=int, default=0, metavar="N",
                   help="seed the planner seeds derive from (default 0)")
    p.add_argument("--strategy", default="mcts", metavar="NAME",
                   help=f"search strategy, one of {', '.join(POLICIES)} (default mcts)")
    p.add_argument("--budget", type=int, default=2000, metavar="N",
                   help="maximum planner iterations per trial (default 2000)")
    p.add_argument("--time-limit", type=float, default=60.0, metavar="S",
                   help="maximum planning seconds per trial; unsolved when reached (default 60)")
    p.add_argument("--iteration-time", type=float, default=None, metavar="S",
                   help="model every planning iteration as S seconds (default: the measured "
                   "durations)")
    add_plugin_argument(p)
    p.add_argument("--scene", default=None, metavar="FILE",
                   help="the scene file (default: the repository's scenes/glasses_to_bin.yaml)")
    p.add_argument("--workers", type=int, default=None, metavar="N",
                   help="worker processes (default: all cores; 1 runs in-process)")
    p.add_argument("--json", default=None, metavar="FILE", help="write the results as JSON")
    p.add_argument("--plot", default=None, metavar="FILE.png",
                   help="write a PNG of the distributions")
    p.add_argument("-q", "--quiet", action="store_true", help="no progress bar")
    p.set_defaults(func=_run_interleave)


def _run_interleave(args: argparse.Namespace) -> int:
    from hcsp.bench.interleave import DEFAULT_SCENE, InterleaveConfig, parse_b, run_interleave

    try:
        bs = parse_b(args.b)
    except ValueError as exc:
        raise UserError(str(exc)) from None
    config = validated(InterleaveConfig(
        trials=args.trials, bs=bs, seed=args.seed, strategy=args.strategy, budget=args.budget,
        time_limit_s=args.time_limit, iteration_time_s=args.iteration_time,
        scene=str(DEFAULT_SCENE) if args.scene is None else args.scene, workers=args.workers,
    ))
    json_path = check_output(args.json)
    plot_path = check_output(args.plot, ".png")

    t0 = time.perf_counter()
    with make_progress(args.quiet) as bar:
        task = bar.add_task("trials", total=config.trials)
        data = run_interleave(config, progress=lambda n: bar.advance(task, n))
    elapsed = time.perf_counter() - t0

    _print_interleave(data, elapsed=elapsed)
    from hcsp.bench.interleave_plot import plot_interleave

    write_results(data, json_path, plot_path, plot_interleave)
    return 0


def _print_interleave(data: dict, *, elapsed: float) -> None:
    from rich.table import Table

    solved = data["trials"] - data["unsolved"]
    table = Table(
        title=f"Interleaved planning and execution: {data['scene']}, {data['trials']} trials "
        f"({solved} solved), {data['strategy']}, seed {data['seed']}",
        caption=f"execution time after planning (s) over the solved trials; iteration time "
        f"{data['iteration_time']}; 'on path' = trials in which the robot's last node when "
        f"planning ended lies on the solution",
    )
    for col in ("policy", "b", "mean", "std", "median", "min", "max", "on path", "b observed"):
        table.add_column(col, justify="left" if col in ("policy", "b observed") else "right",
                         no_wrap=True)
    for name, s in data["strategies"].items():
        obs = s.get("b_observed")
        b_text = (f"{obs['min']:.2f}-{obs['max']:.2f}, mode {obs['mode']:.1f}"
                  if obs and obs["decisions"] else "")
        table.add_row(name, str(s["b"]), fmt(s["mean"]), fmt(s["std"]), fmt(s["median"]),
                      fmt(s["min"]), fmt(s["max"]),
                      f"{s['on_solution_at_planning_end']}/{s['n']}", b_text)
    out = make_console()
    out.print(table)
    for pair, d in data["paired"].items():
        if d["n"]:
            t = "–" if d["t"] is None else f"{d['t']:.2f}"
            out.print(f"{pair}: mean difference {d['mean_difference_s']:+.2f} s "
                      f"(± {d['se_s']:.2f} s, t = {t}); faster in {d['faster']}, equal in "
                      f"{d['equal']}, slower in {d['slower']} of {d['n']} trials")
    p = data["planning"]
    if p["planning_s"]["n"]:
        out.print(f"planning: {p['iterations']['mean']:.1f} iterations, "
                  f"{p['planning_s']['mean']:.2f} s measured (median "
                  f"{p['planning_s']['median']:.2f} s) per trial; solution "
                  f"{p['solution_s']['mean']:.1f} s of execution on average")
    out.print(f"thesis (Fig. 6.3): {' < '.join(data['thesis']['ordering'])} in execution "
              f"time after planning; dynamic b 1-1.3, mode 1.1")
    out.print(f"{elapsed:.1f} s wall time on {data['workers']} worker(s)")
