"""``hcsp bench record``: what recording a run to a Rerun file costs.

Registered with :func:`hcsp.cli.bench.benchmark` like the other benchmarks and
built from the shared helpers there; the work is :mod:`hcsp.bench.recording`.
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
from pathlib import Path

from hcsp.cli import UserError, one_line_errors
from hcsp.cli.arguments import add_plugin_argument
from hcsp.cli.bench_common import (
    benchmark,
    check_output,
    fmt,
    make_console,
    make_progress,
    write_json,
)

RECORD_EPILOG = """\
what is measured:
  Two cases, both planned with mcts from the planner seed --seed:
    gates       scenes/gates_8.yaml, exactly --gate-iterations iterations (the
                run is not stopped by a solution), --repeats pairs after one
                untimed warm-up run of each kind;
    pick_place  scenes/pick_and_place.yaml, until the first solution (budget
                --pick-budget), --pick-repeats pairs (0 skips the case); the
                scene is loaded once and every run gets a fresh planner on it.
  In this process the runs alternate: baseline, recorded, baseline, recorded,
  ... A baseline run's wall time is planner.run(); a recorded run's is
  planner.run() with a RunRecorder attached plus recorder.close() (the final
  flush to disk). Creating the recorder and attaching it (opening the file,
  logging the static scene data: meshes for pick and place) happens before
  planning starts: it is reported as "setup", not counted in the overhead.

  overhead   median over repeats of (recorded - baseline) / baseline
  min-based  min(recorded) / min(baseline) - 1
  file       size of the last recorded .rrd file
  target     overhead <= 5 % (the PASS/FAIL column; the exit code is 0
             whenever the bench ran: it reports, it does not gate)

  Every run of a case must grow the same tree (same scene, strategy and seed;
  the planner is deterministic); otherwise the bench stops with an error.
  Recorded files go to a temporary directory unless --keep DIR is given.

example:
  hcsp bench record --json docs/figures/record_overhead.json \\
      --plot docs/figures/record_overhead.png
"""


@benchmark
def _register_record(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "record",
        help="recording overhead: planning wall time with vs without the Rerun recorder, "
        "file sizes",
        description="Measure what recording a run (hcsp plan --record) adds to planning\n"
        "wall time, on a 2,000-iteration gate run and a pick and place run.",
        epilog=RECORD_EPILOG,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    one_line_errors(p)
    add_plugin_argument(p)
    p.add_argument("--seed", type=int, default=0, metavar="N",
                   help="planner seed of every run (default 0)")
    p.add_argument("--gate-iterations", type=int, default=2000, metavar="N",
                   help="iterations of each gate run (default 2000)")
    p.add_argument("--repeats", type=int, default=7, metavar="N",
                   help="baseline/recorded pairs of the gate case (default 7)")
    p.add_argument("--pick-repeats", type=int, default=3, metavar="N",
                   help="baseline/recorded pairs of the pick and place case "
                   "(default 3; 0 skips it)")
    p.add_argument("--pick-budget", type=int, default=2000, metavar="N",
                   help="iteration budget of a pick and place run; it stops at its first "
                   "solution (default 2000)")
    p.add_argument("--keep", default=None, metavar="DIR",
                   help="keep the last recorded file of each case as DIR/gates.rrd and "
                   "DIR/pick_place.rrd")
    p.add_argument("--json", default=None, metavar="FILE",
                   help="write every figure and the raw wall times as JSON")
    p.add_argument("--plot", default=None, metavar="FILE.png",
                   help="write a PNG: baseline vs recorded median wall time per case")
    p.add_argument("-q", "--quiet", action="store_true", help="no progress bar")
    p.set_defaults(func=_run_record)


def _run_record(args: argparse.Namespace) -> int:
    from hcsp.bench.recording import (
        BackendUnavailable,
        RecordBenchConfig,
        TreeMismatch,
        case_runs,
        run_record_bench,
    )

    config = RecordBenchConfig(seed=args.seed, gate_iterations=args.gate_iterations,
                               repeats=args.repeats, pick_repeats=args.pick_repeats,
                               pick_budget=args.pick_budget)
    try:
        config.validate()
    except ValueError as exc:
        raise UserError(str(exc)) from None
    if args.keep is not None and not Path(args.keep).is_dir():
        raise UserError(f"--keep {args.keep}: not a directory")
    json_path = check_output(args.json)
    plot_path = check_output(args.plot, ".png")

    t0 = time.perf_counter()
    try:
        with make_progress(args.quiet) as bar:
            tasks = {name: bar.add_task(f"{name:<12}", total=total)
                     for name, total in case_runs(config).items()}
            result = run_record_bench(config, keep=args.keep,
                                      progress=lambda name, n: bar.advance(tasks[name], n))
    except BackendUnavailable as exc:
        raise UserError(str(exc)) from None
    except TreeMismatch as exc:
        print(f"hcsp: error: {exc}", file=sys.stderr)
        return 1
    elapsed = time.perf_counter() - t0

    _print_record(result, elapsed=elapsed)
    if json_path:
        write_json(json_path, result.to_json())
    if plot_path:
        from hcsp.bench.recording_plot import plot_record_overhead

        plot_record_overhead(result, plot_path)
    out = make_console()
    for case in result.cases.values():
        if case.kept:
            out.print(f"kept {case.kept}")
    for path in (json_path, plot_path):
        if path:
            out.print(f"wrote {path}")
    return 0


def _pct(x: float) -> str:
    return f"{100 * x:+.1f} %"


def _print_record(result, *, elapsed: float) -> None:
    from rich.table import Table

    from hcsp.bench.recording import STRATEGY, TARGET_OVERHEAD

    table = Table(
        title=f"Recording overhead: {STRATEGY}, seed {result.config.seed}",
        caption="baseline s, recorded s: median wall seconds per run; overhead = median of "
        "(recorded − baseline) / baseline over interleaved repeats, min-based = min recorded "
        "/ min baseline − 1; setup "
        f"(recorder creation, static data) is not counted; target ≤ "
        f"{100 * TARGET_OVERHEAD:.0f} %",
    )
    cols = ("case", "iter", "nodes", "reps", "baseline s", "recorded s", "overhead",
            "min-based", "setup s", "file MB", "target")
    for col in cols:
        table.add_column(col, justify="left" if col == "case" else "right", no_wrap=True)
    for name, c in result.cases.items():
        verdict = "[green]PASS[/]" if c.passed else "[red]FAIL[/]"
        table.add_row(name, f"{c.iterations:,}", f"{c.nodes:,}", str(len(c.baseline_s)),
                      fmt(statistics.median(c.baseline_s), 3),
                      fmt(statistics.median(c.recorded_s), 3),
                      _pct(c.overhead), _pct(c.min_overhead),
                      fmt(statistics.median(c.setup_s), 3),
                      fmt(c.file_bytes[-1] / 1e6, 2), verdict)
    out = make_console()
    out.print(table)
    out.print(f"{elapsed:.1f} s wall time")
