"""``hcsp bench ...``: the thesis's experiments from the command line.

Each benchmark is a function decorated with :func:`benchmark`, which receives
the ``bench`` subparsers and adds its own parser; adding a benchmark
(``interleave``, ``parallel``, ``record``, ...) is one more such function, here or
in its own module imported by :func:`register` (``pick-place``: :mod:`hcsp.cli.bench_pick_place`).
Results go to stdout as rich tables; progress bars go to stderr.
"""

from __future__ import annotations

import argparse
import sys
import time

from hcsp.cli import UserError, add_plugin_subcommands, one_line_errors
from hcsp.cli.bench_common import (
    BENCHMARKS,
    add_strategies,
    benchmark,
    check_output,
    csv_list,
    fmt,
    int_list,
    make_console,
    make_progress,
    print_z_test,
    validated,
    write_json,
)


def register(sub: argparse._SubParsersAction) -> None:
    """Add ``bench`` and its subcommands to the top-level subparsers."""
    parser = sub.add_parser(
        "bench",
        help="benchmark search strategies (thesis ch. 5)",
        description="Reproduce the thesis's experiments and measure the planner.",
    )
    one_line_errors(parser)
    bench_sub = parser.add_subparsers(dest="benchmark", metavar="BENCHMARK")
    from hcsp.cli import (  # noqa: F401  (they register)
        bench_interleave,
        bench_parallel,
        bench_pick_place,
        bench_record,
        bench_table_clearing,
        bench_tamp2018,
    )

    for add in BENCHMARKS:
        add(bench_sub)
    add_plugin_subcommands(bench_sub, "hcsp.benchmarks")  # e.g. the workbench's (app/)
    parser.set_defaults(func=lambda args: _missing(parser))


def _missing(parser: argparse.ArgumentParser) -> int:
    parser.print_help(sys.stderr)
    return 2


# -- hcsp bench gates ----------------------------------------------------------
@benchmark
def _register_gates(sub: argparse._SubParsersAction) -> None:
    from hcsp.domains.gates import DEFAULT_C

    p = sub.add_parser(
        "gates",
        help="gate traversal: success rate and iterations per trial (Figs. 5.3, 5.4)",
        description=(
            "Run each strategy on the same randomly generated gate worlds (thesis §5.3). "
            "World i is generate_gate_world(walls, np.random.default_rng([seed, i]), c=c); "
            "its planner seed is the first 32-bit word of SeedSequence([seed, i, 1]), the "
            "same for every strategy. A trial's outcome is the iteration on which the goal "
            "was first reached, or budget + 1 when unsolved. Results do not depend on "
            "--workers."
        ),
    )
    one_line_errors(p)
    p.add_argument("--walls", type=int, default=3, metavar="N",
                   help="walls per world (default 3; the thesis uses 3 and 8)")
    p.add_argument("--worlds", type=int, default=None, metavar="N",
                   help="worlds to generate (default: 1000 for 3 walls, 200 otherwise)")
    add_strategies(p)
    p.add_argument("--seed", type=int, default=0, metavar="N",
                   help="seed of worlds and planners (default 0)")
    p.add_argument("--budget", type=int, default=10_000, metavar="N",
                   help="maximum planner iterations per trial (default 10000)")
    p.add_argument("--c", type=float, default=DEFAULT_C, metavar="FLOAT",
                   help=f"transition half-width in wall units, p' ~ U[p-c, p+c] "
                   f"(default {DEFAULT_C})")
    p.add_argument("--workers", type=int, default=None, metavar="N",
                   help="worker processes (default: all cores; 1 runs in-process)")
    p.add_argument("--json", default=None, metavar="FILE",
                   help="write the results (per-world iterations included) as JSON")
    p.add_argument("--plot", default=None, metavar="FILE.png",
                   help="write a PNG: success rate vs budget and mean ± std bars")
    p.add_argument("-q", "--quiet", action="store_true", help="no progress bar")
    p.set_defaults(func=_run_gates)


def _run_gates(args: argparse.Namespace) -> int:
    from hcsp.bench.gates import GatesConfig, default_workers, default_worlds, run_gates

    strategies = tuple(csv_list(args.strategies, what="--strategies"))
    worlds = default_worlds(args.walls) if args.worlds is None else args.worlds
    config = validated(GatesConfig(walls=args.walls, worlds=worlds, strategies=strategies,
                                    seed=args.seed, budget=args.budget, c=args.c))
    workers = default_workers() if args.workers is None else args.workers
    if workers < 1:
        raise UserError(f"--workers must be >= 1 (got {workers})")
    json_path = check_output(args.json)
    plot_path = check_output(args.plot, ".png")

    t0 = time.perf_counter()
    with make_progress(args.quiet) as bar:
        tasks = {name: bar.add_task(f"{name:<12}", total=worlds) for name in strategies}
        result = run_gates(config, workers=workers,
                           progress=lambda name, n: bar.advance(tasks[name], n))
    elapsed = time.perf_counter() - t0

    _print_gates(result, workers=workers, elapsed=elapsed)
    if json_path:
        write_json(json_path, result.to_json())
    if plot_path:
        from hcsp.bench.plot import plot_gates

        plot_gates(result, plot_path)
    for path in (json_path, plot_path):
        if path:
            make_console().print(f"wrote {path}")
    return 0


def _print_gates(result, *, workers: int, elapsed: float) -> None:
    from rich.table import Table

    cfg = result.config
    thesis = result.thesis.get("strategies", {})
    table = Table(
        title=f"Gate traversal: {cfg.walls} walls, {cfg.worlds} worlds, budget {cfg.budget:,}, "
        f"c = {cfg.c:g}, seed {cfg.seed}",
        caption="iterations per trial (unsolved = budget + 1); it/s per core",
    )
    for col in ("strategy", "mean", "std", "median", "solved", "it/s"):
        table.add_column(col, justify="left" if col == "strategy" else "right", no_wrap=True)
    if thesis:
        table.add_column("thesis μ", justify="right", no_wrap=True)
        table.add_column("thesis σ", justify="right", no_wrap=True)
    for name, r in result.strategies.items():
        s = r.summary
        row = [name, fmt(s.mean), fmt(s.std), fmt(s.median), f"{100 * s.solved:.1f} %",
               fmt(r.iterations_per_second, 0)]
        if thesis:
            t = thesis.get(name)
            row += [fmt(t["mean_iterations"]), fmt(t["std_iterations"])] if t else ["–", "–"]
        table.add_row(*row)
    out = make_console()
    out.print(table)
    if result.z is not None:
        print_z_test(out, list(result.strategies), result.z, result.p, result.ratio,
                      result.thesis, n_key="worlds")
    out.print(f"{elapsed:.1f} s wall time on {workers} worker(s)")


# -- hcsp bench mcts-scaling ---------------------------------------------------
@benchmark
def _register_scaling(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "mcts-scaling",
        help="MCTS policy cost per iteration (select + observe) vs tree size",
        description=(
            "Grow one tree with the real planner and MCTS policy on a gate world that is "
            "never solved, and at each size time only policy.select and policy.observe "
            "over the next --iterations steps (domain sampling and edge planning "
            "excluded). Target: cost at the largest size <= 3x cost at the smallest."
        ),
    )
    one_line_errors(p)
    p.add_argument("--sizes", default="1000,10000,100000", metavar="N,N,...",
                   help="tree sizes in nodes (default 1000,10000,100000)")
    p.add_argument("--iterations", type=int, default=500, metavar="N",
                   help="planner steps timed at each size (default 500)")
    p.add_argument("--seed", type=int, default=0, metavar="N",
                   help="seed of the world and planner (default 0)")
    p.add_argument("--walls", type=int, default=8, metavar="N",
                   help="walls of the gate world, the last one closed so it is never "
                   "solved; bounds the tree's depth (default 8)")
    p.add_argument("--profile", action="store_true",
                   help="after the largest size, cProfile --iterations more steps' "
                   "select/observe calls and print the top functions")
    p.add_argument("--json", default=None, metavar="FILE", help="write the results as JSON")
    p.add_argument("--plot", default=None, metavar="FILE.png",
                   help="write a PNG of µs per iteration vs tree size")
    p.add_argument("-q", "--quiet", action="store_true", help="no progress bar")
    p.set_defaults(func=_run_scaling)


def _run_scaling(args: argparse.Namespace) -> int:
    from rich.table import Table

    from hcsp.bench.scaling import check_scaling_args, measure_mcts_scaling

    sizes = int_list(args.sizes, what="--sizes")
    try:
        check_scaling_args(sizes, iterations=args.iterations, walls=args.walls, seed=args.seed)
    except ValueError as exc:
        raise UserError(str(exc)) from None
    json_path = check_output(args.json)
    plot_path = check_output(args.plot, ".png")

    t0 = time.perf_counter()
    with make_progress(args.quiet) as bar:
        task = bar.add_task("starting", total=None)

        def progress(done: int, total: int, what: str) -> None:
            bar.update(task, completed=done, total=total, description=f"{what:<26}")

        result = measure_mcts_scaling(sizes, iterations=args.iterations, seed=args.seed,
                                      walls=args.walls, profile=args.profile,
                                      progress=progress)
    elapsed = time.perf_counter() - t0

    table = Table(title=f"MCTS policy cost per iteration ({args.iterations} iterations "
                  f"per size, {args.walls}-wall gate world, seed {args.seed})")
    for col in ("nodes", "max depth", "select µs", "observe µs", "policy µs", "step µs"):
        table.add_column(col, justify="right")
    for pt in result.points:
        table.add_row(f"{pt.nodes:,}", str(pt.max_depth), fmt(pt.select_us),
                      fmt(pt.observe_us), fmt(pt.us_per_iteration), fmt(pt.step_us))
    out = make_console()
    out.print(table)
    verdict = "meets" if result.ratio <= 3.0 else "misses"
    out.print(f"ratio largest / smallest = {result.ratio:.2f} ({verdict} the ≤ 3 target)"
              f"   {elapsed:.1f} s wall time")
    if result.profile:
        out.print(result.profile, markup=False, highlight=False)
    if json_path:
        write_json(json_path, result.to_json())
    if plot_path:
        from hcsp.bench.plot import plot_scaling

        plot_scaling(result, plot_path)
    for path in (json_path, plot_path):
        if path:
            out.print(f"wrote {path}")
    return 0

