"""``hcsp bench parallel``: speed-up of parallel search with workers (thesis §7.1.1).

Registered with :func:`hcsp.cli.bench.benchmark`; the work is
:mod:`hcsp.bench.parallel`.
"""

from __future__ import annotations

import argparse
import time

from hcsp.cli import UserError, one_line_errors
from hcsp.cli.arguments import add_plugin_argument
from hcsp.cli.bench_common import (
    benchmark,
    check_output,
    csv_list,
    fmt,
    int_list,
    make_console,
    make_progress,
    validated,
    write_json,
    write_results,
)
from hcsp.cli.parallel_flags import add_schedule_arguments, schedule_of

PARALLEL_EPILOG = """\
what is measured:
  For each backend (local: spawned processes; ray: Ray actors on a local Ray
  instance) and each worker count N, trial i plans the scene from planner seed
  SeedSequence([seed, i, 1]) with the schedule --parallel names (default: the
  scene's, as hcsp plan --workers N picks it: its defaults.parallel, else
  shortening where edges are planned motions, tree where they are cheap)
  until the first solution, the budget or the time limit; with 1 worker the
  shortening schedule shortens inline. The in-process planner (no worker
  processes) runs the same seeds as the baseline. The backends run one after
  the other (Ray is up only for its own trials); within a backend, trials are
  interleaved over the worker counts; workers are started before timing
  (setup reported apart).

  median wall s     median over trials of the wall time to a solution (s)
  expansions/s      expansions folded into trees / total wall time
  speed-up          over the same backend with 1 worker (one worker process,
                    the driver waiting on it), and over the in-process planner

  Measure on an idle machine: other processes on the cores slow the workers.
  The load averages before and after are printed and saved.

example:
  hcsp bench parallel --scene scenes/table_clearing.yaml --workers 1,2 --trials 20 \\
      --seed 0 --time-limit 60 --no-inprocess \\
      --json docs/figures/parallel_table_clearing.json \\
      --plot docs/figures/parallel_table_clearing.png
"""


def _add_search_arguments(p: argparse.ArgumentParser) -> None:
    """The flags ``bench parallel`` and ``bench parallel-chain`` share (same seeds)."""
    p.add_argument("--scene", default=None, metavar="FILE",
                   help="the scene (default: hcsp's scenes/table_clearing.yaml)")
    add_plugin_argument(p)
    p.add_argument("--trials", type=int, default=10, metavar="N",
                   help="trials per configuration (default 10)")
    p.add_argument("--seed", type=int, default=0, metavar="N",
                   help="seed the planner seeds derive from (default 0)")
    p.add_argument("--strategy", default="mcts", metavar="NAME",
                   help="search strategy (default mcts)")
    p.add_argument("--budget", type=int, default=3000, metavar="N",
                   help="maximum iterations per trial (default 3000)")
    p.add_argument("--time-limit", type=float, default=120.0, metavar="S",
                   help="maximum wall seconds per trial (default 120)")


@benchmark
def _register_parallel(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "parallel",
        help="parallel search (§7.1.1): wall time to a solution and expansions/s with "
        "1, 2, ... workers, local processes and Ray",
        description="Measure the speed-up of parallel search with workers (thesis §7.1.1).",
        epilog=PARALLEL_EPILOG,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    one_line_errors(p)
    _add_search_arguments(p)
    p.add_argument("--workers", default="1,2", metavar="N,N,...",
                   help="worker counts (default 1,2)")
    p.add_argument("--backends", default="local,ray", metavar="A,B",
                   help="local, ray or both (default local,ray)")
    add_schedule_arguments(p)
    p.add_argument("--no-inprocess", action="store_true",
                   help="skip the in-process baseline")
    p.add_argument("--json", default=None, metavar="FILE", help="write the results as JSON")
    p.add_argument("--plot", default=None, metavar="FILE.png",
                   help="write a PNG: wall times per trial and the speed-ups")
    p.add_argument("-q", "--quiet", action="store_true", help="no progress bar")
    p.set_defaults(func=_run_parallel)


def _run_parallel(args: argparse.Namespace) -> int:
    from hcsp.bench.parallel import DEFAULT_SCENE, ParallelConfig, run_parallel_bench
    from hcsp.parallel import BackendError

    schedule = schedule_of(args)
    config = validated(ParallelConfig(
        scene=args.scene or DEFAULT_SCENE, workers=tuple(int_list(args.workers, what="--workers")),
        backends=tuple(csv_list(args.backends, what="--backends")), trials=args.trials,
        seed=args.seed, strategy=args.strategy, budget=args.budget,
        time_limit_s=args.time_limit, mode=schedule.mode, in_flight=schedule.in_flight,
        speculate_after_s=schedule.speculate_after_s, inprocess=not args.no_inprocess,
    ))
    json_path = check_output(args.json)
    plot_path = check_output(args.plot, ".png")

    t0 = time.perf_counter()
    try:
        with make_progress(args.quiet) as bar:
            keys = [f"{b}/{n}" for b in config.backends for n in config.workers]
            if config.inprocess:
                keys.append("inprocess")
            tasks = {k: bar.add_task(f"{k:<12}", total=config.trials) for k in keys}
            data = run_parallel_bench(config, progress=lambda k, n: bar.advance(tasks[k], n))
    except BackendError as exc:
        raise UserError(str(exc)) from None
    elapsed = time.perf_counter() - t0

    _print_parallel(data, elapsed=elapsed)
    from hcsp.bench.parallel_plot import plot_parallel

    write_results(data, json_path, plot_path, plot_parallel)
    return 0


def _print_parallel(data: dict, *, elapsed: float) -> None:
    from rich.table import Table

    table = Table(
        title=f"Parallel search (§7.1.1): {data['scene']}, {data['trials']} trials, "
        f"{data['strategy']}, schedule {data['mode']}, seed {data['seed']}",
        caption="wall s med: median wall time to a solution (s; workers started beforehand); "
        "× wall, × exp./s: speed-ups of it and of expansions/s over the same backend's 1 "
        "worker (95 % CI: bootstrap over seeds); × trial: median of the per-trial speed-ups; "
        "× in-proc.: of the wall time over the in-process planner",
    )
    cols = ("backend", "workers", "solved", "wall s med", "iter. med", "exp./s",
            "× wall", "95 % CI", "× trial", "× exp./s", "× in-proc.", "setup s")
    for col in cols:
        table.add_column(col, justify="left" if col == "backend" else "right", no_wrap=True)
    base = data.get("inprocess")
    if base:
        table.add_row("in-process", "–", f"{base['solved']}/{base['n']}",
                      fmt(base["median_wall_s"], 2), fmt(base["median_iterations"], 0),
                      fmt(base["expansions_per_s"], 1), "–", "–", "–", "–", "1.00", "–")
    for name, per in data["backends"].items():
        for n, s in per.items():
            table.add_row(name, n, f"{s['solved']}/{s['n']}", fmt(s["median_wall_s"], 2),
                          fmt(s["median_iterations"], 0), fmt(s["expansions_per_s"], 1),
                          fmt(s.get("speedup_wall"), 2),
                          "–" if "speedup_wall_ci95" not in s else
                          "{:.2f}–{:.2f}".format(*s["speedup_wall_ci95"]),
                          fmt(s.get("speedup_wall_median_per_trial"), 2),
                          fmt(s.get("speedup_expansions_per_s"), 2),
                          fmt(s.get("speedup_wall_vs_inprocess"), 2), fmt(s["setup_s"], 1))
    out = make_console()
    out.print(table)
    lb, la = data["load_before"], data["load_after"]
    out.print(f"{elapsed:.1f} s wall time on {data['cpu_count']} cores; load average "
              f"{lb[0]:.2f} {lb[1]:.2f} {lb[2]:.2f} before, "
              f"{la[0]:.2f} {la[1]:.2f} {la[2]:.2f} after")


@benchmark
def _register_parallel_pool(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "parallel-pool",
        help="pool the trials of several `hcsp bench parallel` runs (other --seed values, "
        "same settings) into one table, JSON and plot",
        description="Pool hcsp bench parallel runs of the same settings into one sample "
        "(hcsp.bench.parallel_pool): medians, speed-ups and bootstrap intervals over every "
        "trial.",
        epilog="example:\n  hcsp bench parallel-pool docs/figures/parallel_table_clearing.json "
        "docs/figures/parallel_table_clearing_seed1.json \\\n"
        "      --json pooled.json --plot pooled.png",
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    one_line_errors(p)
    p.add_argument("runs", nargs="+", metavar="RUN.json", help="hcsp bench parallel --json files")
    p.add_argument("--json", default=None, metavar="FILE", help="write the pooled results")
    p.add_argument("--plot", default=None, metavar="FILE.png", help="write the pooled PNG")
    p.set_defaults(func=_run_parallel_pool)


def _run_parallel_pool(args: argparse.Namespace) -> int:
    import json

    from hcsp.bench.parallel_pool import pool_parallel_runs

    json_path = check_output(args.json)
    plot_path = check_output(args.plot, ".png")
    runs = []
    for name in args.runs:
        try:
            runs.append(json.loads(open(name, encoding="utf-8").read()))
        except OSError as exc:
            raise UserError(f"{name}: cannot read: {exc.strerror or exc}") from None
        except ValueError as exc:
            raise UserError(f"{name}: not a JSON file: {exc}") from None
        if not isinstance(runs[-1], dict) or runs[-1].get("benchmark") != "parallel":
            raise UserError(f"{name}: not the JSON of hcsp bench parallel")
    try:
        data = pool_parallel_runs(runs, args.runs)
    except (KeyError, ValueError) as exc:
        raise UserError(str(exc)) from None
    _print_parallel(data, elapsed=data["wall_time_s"])
    from hcsp.bench.parallel_plot import plot_parallel

    write_results(data, json_path, plot_path, plot_parallel)
    return 0


CHAIN_EPILOG = """\
what is measured (the plain sequential planner, the in-process tree):
  dive      of the iterations whose edge succeeded, the fraction after which the
            policy chose the new child next (the next expansion could not have
            been sent before this one returned)
  retry     of the failed ones, the fraction after which it chose the same source
  sample    share of expansion time spent sampling (IK, pose) rather than planning
  × 2       sequential expansion time over simulated 2-worker schedules of the
            same iterations (the sequential tree exactly; no transfers, no
            wasted speculation): exact starts a diving iteration once its
            parent's sample is known (a pipelined dive's bound), guess also guesses
            each choice after a failure right, oracle any order the states allow
  shorten   share of expansion time spent shortening found paths (OMPL
            simplification), which changes neither an edge's success nor its end
  bg ×2     the iterations one after another without their shortening, the
            shortenings as jobs of their own on whichever worker is idle: the
            sequential tree and trajectories; bg+exact ×2 the same with the
            iterations started as exact allows (shortening deferred + a pipelined dive)

example:
  hcsp bench parallel-chain --scene scenes/table_clearing.yaml --trials 10 --seed 0 \\
      --json docs/figures/parallel_chain.json
"""


@benchmark
def _register_parallel_chain(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "parallel-chain",
        help="how sequential is the search? dives after successes, and what overlapping "
        "them could gain (why parallel search speeds a scene up, or not)",
        description="Measure the dependency chain of sequential search (thesis §7.1.1).",
        epilog=CHAIN_EPILOG,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    one_line_errors(p)
    _add_search_arguments(p)
    p.add_argument("--json", default=None, metavar="FILE", help="write the results as JSON")
    p.add_argument("-q", "--quiet", action="store_true", help="no progress bar")
    p.set_defaults(func=_run_parallel_chain)


def _run_parallel_chain(args: argparse.Namespace) -> int:
    from rich.table import Table

    from hcsp.bench.parallel import DEFAULT_SCENE
    from hcsp.bench.parallel_chain import run_chain_analysis
    from hcsp.policies import make_policy
    from hcsp.scene import SceneError

    if args.trials < 1 or args.budget < 1 or not args.time_limit > 0:
        raise UserError("--trials and --budget must be >= 1 and --time-limit > 0")
    try:
        make_policy(args.strategy)
    except ValueError as exc:
        raise UserError(str(exc)) from None
    json_path = check_output(args.json)
    try:
        with make_progress(args.quiet) as bar:
            task = bar.add_task("sequential runs", total=args.trials)
            data = run_chain_analysis(args.scene or DEFAULT_SCENE, trials=args.trials,
                                      seed=args.seed, strategy=args.strategy,
                                      budget=args.budget, time_limit_s=args.time_limit,
                                      progress=lambda n: bar.advance(task, n))
    except SceneError as exc:
        raise UserError(str(exc).splitlines()[0]) from None
    table = Table(title=f"Dependency chain of {data['strategy']} on {data['scene']} "
                  f"({data['trials']} trials, seed {data['seed']})",
                  caption="dive: successes followed by their child; retry: failures followed "
                  "by the same source; sample: share of expansion time sampling; × 2: simulated "
                  "2-worker speed-ups of the sequential tree — exact (a choice after a failure "
                  "waits for all: a pipelined dive's bound), guess (it is guessed right), oracle "
                  "(any order the states allow); shorten: share of expansion time shortening "
                  "paths; bg: shortening deferred to an idle worker (+exact: with a pipelined "
                  "dive's rule)")
    for col in ("seed", "solved", "iter.", "dive", "retry", "sample", "expansion s",
                "exact ×2", "guess ×2", "oracle ×2", "shorten", "bg ×2", "bg+exact ×2"):
        table.add_column(col, justify="right", no_wrap=True)
    for r in data["rows"]:
        table.add_row(str(r["seed"]), "yes" if r["solved"] else "no", str(r["iterations"]),
                      fmt(r["dive_after_success"], 2), fmt(r["retry_after_failure"], 2),
                      fmt(r["sample_share"], 2), fmt(r["expansion_s"], 2),
                      fmt(r["exact_2_speedup"], 2), fmt(r["pipelined_2_speedup"], 2),
                      fmt(r["oracle_2_speedup"], 2), fmt(r["shortening_share"], 2),
                      fmt(r["background_2_speedup"], 2),
                      fmt(r["background_exact_2_speedup"], 2))
    m = data["median"]
    table.add_row("median", "", fmt(m.get("iterations"), 0), fmt(m.get("dive_after_success"), 2),
                  fmt(m.get("retry_after_failure"), 2), fmt(m.get("sample_share"), 2),
                  fmt(m.get("expansion_s"), 2), fmt(m.get("exact_2_speedup"), 2),
                  fmt(m.get("pipelined_2_speedup"), 2), fmt(m.get("oracle_2_speedup"), 2),
                  fmt(m.get("shortening_share"), 2), fmt(m.get("background_2_speedup"), 2),
                  fmt(m.get("background_exact_2_speedup"), 2))
    out = make_console()
    out.print(table)
    if json_path is not None:
        write_json(json_path, data)
        out.print(f"wrote {json_path}")
    return 0
