"""``hcsp bench table-clearing``: thesis §4.3 with 0, 1 and 2 glasses in the plate's way.

Registered with :func:`hcsp.cli.bench.benchmark` like the other benchmarks and
built from the shared helpers there; the work is :mod:`hcsp.bench.table_clearing`.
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
    int_list,
    make_console,
    make_progress,
    validated,
    write_results,
)

TABLE_CLEARING_EPILOG = """\
what is measured:
  The table-clearing task (scenes/table_clearing*.yaml: a fixed robot, a plate,
  4 glasses) in three layouts: 0 glasses in the plate's slide corridor
  (table_clearing_blocked_0.yaml), 1 (table_clearing_blocked_1.yaml) and 2
  (table_clearing.yaml). Trial i of every layout plans from the same planner
  seed, the first 32-bit word of SeedSequence([seed, i, 1]), until the first
  solution, the iteration budget or the time limit.

  Per layout: trials solved; planning time per trial (min, median, p90, max; the
  planner's own clock); iterations; and the repetitions of each solution, read
  from its action paths: glass moves (each start of a move_glass_i branch) and
  slides (starts of the slide branch); "in the way" counts the moves of a glass
  that stood in the plate's slide corridor when it was picked up.

  Each worker process loads the three scenes once; results are sorted by trial
  index and do not depend on --workers (times do).

example:
  hcsp bench table-clearing --trials 10 --seed 0 \\
      --json docs/figures/table_clearing.json --plot docs/figures/table_clearing.png
"""


@benchmark
def _register_table_clearing(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "table-clearing",
        help="table clearing with reconfiguration (§4.3): 0, 1 and 2 blocking glasses; "
        "solved, planning time, repetitions",
        description="Plan the thesis's table-clearing task (§4.3, Fig. 4.2) in layouts with\n"
        "0, 1 and 2 glasses in the plate's way, from the same seeds.",
        epilog=TABLE_CLEARING_EPILOG,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    one_line_errors(p)
    add_plugin_argument(p)
    p.add_argument("--trials", type=int, default=10, metavar="N",
                   help="trials per layout (default 10)")
    p.add_argument("--variants", default="0,1,2", metavar="A,B,...",
                   help="layouts by their number of blocking glasses (default 0,1,2)")
    p.add_argument("--strategy", default="mcts", metavar="NAME",
                   help="search strategy (default mcts)")
    p.add_argument("--budget", type=int, default=3000, metavar="N",
                   help="maximum planner iterations per trial (default 3000)")
    p.add_argument("--time-limit", type=float, default=120.0, metavar="S",
                   help="maximum planning seconds per trial; unsolved when reached "
                   "(default 120)")
    p.add_argument("--seed", type=int, default=0, metavar="N",
                   help="seed the planner seeds derive from (default 0)")
    p.add_argument("--workers", type=int, default=None, metavar="N",
                   help="worker processes (default: all cores; 1 runs in-process)")
    p.add_argument("--json", default=None, metavar="FILE",
                   help="write every figure and the per-trial columns as JSON")
    p.add_argument("--plot", default=None, metavar="FILE.png",
                   help="write a PNG: solved vs planning time, planning time and glass moves "
                   "per trial")
    p.add_argument("-q", "--quiet", action="store_true", help="no progress bar")
    p.set_defaults(func=_run_table_clearing)


def _run_table_clearing(args: argparse.Namespace) -> int:
    from hcsp.bench.table_clearing import TableClearingConfig

    config = validated(TableClearingConfig(
        trials=args.trials, variants=tuple(int_list(args.variants, what="--variants")),
        strategy=args.strategy, budget=args.budget, time_limit_s=args.time_limit,
        seed=args.seed, workers=args.workers,
    ))
    json_path = check_output(args.json)
    plot_path = check_output(args.plot, ".png")
    if json_path is not None and json_path.is_dir():
        raise UserError(f"--json {args.json}: is a directory")

    from hcsp.bench.table_clearing import run_table_clearing

    t0 = time.perf_counter()
    with make_progress(args.quiet) as bar:
        tasks = {str(v): bar.add_task(f"{v} blocking", total=config.trials)
                 for v in config.variants}
        data = run_table_clearing(config, progress=lambda key, n: bar.advance(tasks[key], n))
    elapsed = time.perf_counter() - t0

    _print_table_clearing(data, elapsed=elapsed)
    from hcsp.bench.table_clearing_plot import plot_table_clearing

    write_results(data, json_path, plot_path, plot_table_clearing)
    return 0


def _spread(counts: dict[str, int]) -> str:
    """``"0×4 1×5 2×1"``: how many solutions had each value."""
    return " ".join(f"{k}×{n}" for k, n in counts.items()) or "–"


def _print_table_clearing(data: dict, *, elapsed: float) -> None:
    from rich.table import Table

    table = Table(
        title=f"Table clearing (§4.3): {data['trials']} trials per layout, {data['strategy']}, "
        f"budget {data['budget']:,}, time limit {data['time_limit_s']:g} s, seed {data['seed']}",
        caption="planning time per trial (s, all trials); glass moves and slides in each "
        "solution (value×solutions); in the way = moves of a glass in the slide corridor",
    )
    cols = ("layout", "solved", "time min / med / p90 / max", "iterations med / p90",
            "glass moves", "in the way", "slides")
    for col in cols:
        table.add_column(col, justify="left" if col == "layout" else "right", no_wrap=True)
    for v in data["variants"].values():
        t, it = v["planning_time_s"], v["iterations"]
        table.add_row(
            f"{v['blocking']} blocking", f"{v['solved']}/{v['n']}",
            " / ".join(fmt(t[k], 1) for k in ("min", "median", "p90", "max")),
            f"{fmt(it['median'], 0)} / {fmt(it['p90'], 0)}",
            _spread(v.get("moves_count", {})), _spread(v.get("blocking_moves_count", {})),
            _spread(v.get("slides_count", {})),
        )
    out = make_console()
    out.print(table)
    out.print(f"{elapsed:.1f} s wall time on {data['workers']} worker(s)")

