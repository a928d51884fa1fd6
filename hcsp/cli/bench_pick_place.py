"""``hcsp bench pick-place``: thesis §5.4 (Figs. 5.6, 5.7) and collision-check rates.

Registered with :func:`hcsp.cli.bench.benchmark` like the other benchmarks and
built from the shared helpers there; the work is :mod:`hcsp.bench.pick_place`.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

from hcsp.cli import UserError, one_line_errors
from hcsp.cli.arguments import add_plugin_argument
from hcsp.cli.bench_common import (
    add_strategies,
    benchmark,
    check_output,
    csv_list,
    fmt,
    make_console,
    make_progress,
    print_z_test,
    validated,
    write_json,
)

PICK_PLACE_EPILOG = """\
what is measured:
  Trial i of every strategy plans the scene from the same planner seed, the first
  32-bit word of SeedSequence([seed, i, 1]); a trial's outcome is the iteration on
  which the goal was first reached, or budget + 1 when unsolved (by the budget or
  the time limit). Per strategy: trials solved, success rate vs iteration budget
  (Fig. 5.6), iterations per trial mean / std / median (Fig. 5.7), planning time
  per trial (min, median, p90, max, mean; the planner's own clock), collision
  checks per second inside planning (all checks / time inside them), and the
  shares of planning time inside OMPL calls (their collision checks included),
  collision checks and IK. The first two strategies are compared by a z-test.

  Each worker process loads the scene once and runs many trials; results are
  sorted by trial index and do not depend on --workers (times do).

  Then, in this process, collision queries per second on --rate-configs random
  arm configurations (seeded by --seed), the same ones for every measurement:
  raw = a bare pybullet loop (resetJointState per joint, performCollisionDetection,
  getContactPoints, no filtering), raw batched = one resetJointStatesMultiDof,
  checked = PybulletWorld.collision(state), group checker = what the motion
  planner calls, batched = the sphere broad phase on --batch-size configurations
  at a time, then the group checker for those it does not clear (what the motion
  planner calls with the scene's motion.batch_checks on), broad phase = the
  broad phase alone. Each is measured --rate-repeats times, interleaved, and the
  best is kept (the machine is noisy). Target: checked >= 0.8 x raw.

  Then, with --batch-trials N, N seeds of the first strategy planned in this
  process with the broad phase on and off (interleaved per seed): median planning
  time, configurations checked per second inside planning (decided by pybullet
  or by the broad phase alone, over the time inside both), and how many seeds
  grew the same tree both ways.

output:
  DIR/pick_place.json (all of the above, per-trial columns included) and
  DIR/pick_place.png (success rate vs budget, iterations per trial with the
  thesis's mean +- std, planning time per trial).

example:
  hcsp bench pick-place --trials 30 --strategies mcts,normalized --out docs/figures
"""


@benchmark
def _register_pick_place(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "pick-place",
        help="pick and place with base movement: success rate, iterations per trial "
        "(Figs. 5.6, 5.7), planning time, collision-check rates",
        description="Plan the thesis's pick and place task (§4.1, results §5.4) with each\n"
        "strategy from the same seeds and measure where planning time goes.",
        epilog=PICK_PLACE_EPILOG,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    one_line_errors(p)
    p.add_argument("--trials", type=int, default=30, metavar="N",
                   help="trials per strategy (default 30, as the thesis)")
    add_strategies(p)
    p.add_argument("--budget", type=int, default=2000, metavar="N",
                   help="maximum planner iterations per trial (default 2000)")
    p.add_argument("--time-limit", type=float, default=60.0, metavar="S",
                   help="maximum planning seconds per trial; unsolved when reached (default 60)")
    p.add_argument("--seed", type=int, default=0, metavar="N",
                   help="seed the planner seeds and the random arm configurations derive "
                   "from (default 0)")
    p.add_argument("--workers", type=int, default=None, metavar="N",
                   help="worker processes (default: all cores; 1 runs in-process)")
    add_plugin_argument(p)
    p.add_argument("--scene", default=None, metavar="FILE",
                   help="the scene file (default: the repository's scenes/pick_and_place.yaml)")
    p.add_argument("--out", default=".", metavar="DIR",
                   help="directory for pick_place.json and pick_place.png (default: .)")
    p.add_argument("--rate-configs", type=int, default=3000, metavar="N",
                   help="random arm configurations of the collision-rate comparison "
                   "(default 3000; 0 skips it)")
    p.add_argument("--rate-repeats", type=int, default=5, metavar="N",
                   help="measurements of each collision rate; the best is kept (default 5)")
    p.add_argument("--batch-trials", type=int, default=0, metavar="N",
                   help="seeds planned with the broad phase on and off (default 0: skip)")
    p.add_argument("--batch-size", type=int, default=25, metavar="N",
                   help="configurations per broad-phase call in the rate comparison "
                   "(default 25, about one edge)")
    p.add_argument("-q", "--quiet", action="store_true", help="no progress bar")
    p.set_defaults(func=_run_pick_place)


def _run_pick_place(args: argparse.Namespace) -> int:
    from hcsp.bench.pick_place import COLLISION_TASK, DEFAULT_SCENE, PickPlaceConfig

    config = validated(PickPlaceConfig(
        trials=args.trials, strategies=tuple(csv_list(args.strategies, what="--strategies")),
        budget=args.budget, time_limit_s=args.time_limit, seed=args.seed,
        scene=str(DEFAULT_SCENE) if args.scene is None else args.scene, workers=args.workers,
        collision_configs=args.rate_configs, collision_repeats=args.rate_repeats,
        batch_trials=args.batch_trials, batch_size=args.batch_size,
    ))
    out_dir = Path(args.out)
    if not out_dir.is_dir():
        raise UserError(f"--out {args.out}: not a directory")
    json_path = check_output(str(out_dir / "pick_place.json"))
    plot_path = check_output(str(out_dir / "pick_place.png"), ".png")

    from hcsp.bench.pick_place import run_pick_place

    t0 = time.perf_counter()
    with make_progress(args.quiet) as bar:
        tasks = {name: bar.add_task(f"{name:<16}", total=config.trials)
                 for name in config.strategies}
        if config.collision_configs:
            tasks[COLLISION_TASK] = bar.add_task(f"{COLLISION_TASK:<16}",
                                                 total=config.collision_repeats)
        data = run_pick_place(config, progress=lambda name, n: bar.advance(tasks[name], n))
    elapsed = time.perf_counter() - t0

    _print_pick_place(data, elapsed=elapsed)
    write_json(json_path, data)
    from hcsp.bench.pick_place_plot import plot_pick_place

    plot_pick_place(data, plot_path)
    out = make_console()
    for path in (json_path, plot_path):
        out.print(f"wrote {path}")
    return 0


def _pct(x: float | None) -> str:
    return "–" if x is None else f"{100 * x:.0f} %"


def _print_pick_place(data: dict, *, elapsed: float) -> None:
    from rich.table import Table

    thesis = data["thesis"]["strategies"]
    table = Table(
        title=f"Pick and place: {data['trials']} trials, budget {data['budget']:,}, "
        f"time limit {data['time_limit_s']:g} s, seed {data['seed']}",
        caption="iterations per trial (unsolved = budget + 1); planning time per trial (s); "
        "collision checks/s inside planning; shares of planning time (they overlap: OMPL "
        "and IK time include their checks)",
    )
    cols = ("strategy", "solved", "mean ± std", "median", "thesis μ ± σ",
            "time med / p90 / max", "checks/s", "OMPL", "checks", "IK")
    for col in cols:
        table.add_column(col, justify="left" if col == "strategy" else "right", no_wrap=True)
    for name, s in data["strategies"].items():
        t, th = s["planning_time_s"], thesis.get(name)
        table.add_row(
            name, f"{s['solved']}/{s['n']}",
            f"{fmt(s['mean_iterations'])} ± {fmt(s['std_iterations'])}",
            fmt(s["median_iterations"]),
            f"{fmt(th['mean_iterations'])} ± {fmt(th['std_iterations'])}" if th else "–",
            " / ".join(fmt(t[k], 2) for k in ("median", "p90", "max")),
            fmt(s["checks_per_second"], 0),
            _pct(s["ompl_share"]), _pct(s["check_share"]), _pct(s["ik_share"]),
        )
    out = make_console()
    out.print(table)
    z = data["z_test"]
    if z is not None:
        print_z_test(out, [z["a"], z["b"]], z["z"], z["p"], data["ratio"], data["thesis"],
                      n_key="trials")
    rates = data["collision_rate"]
    if rates is not None:
        _print_rates(out, rates)
    if data.get("batch_checks"):
        _print_batch(out, data["batch_checks"])
    wall = data["wall_time_s"]
    out.print(f"{elapsed:.1f} s wall time ({wall['trials']:.1f} s trials on {data['workers']} "
              f"worker(s), {wall['collision_rate']:.1f} s collision rates)")


def _print_rates(out, rates: dict) -> None:
    from rich.table import Table

    table = Table(
        title=f"Collision queries per second: {rates['configs']:,} random arm configurations "
        f"({100 * rates['colliding_fraction']:.0f} % colliding)",
        caption=f"best of {rates['repeats']} interleaved repeats; the same configurations for "
        f"every row; target checked ≥ {rates['target_ratio']:g} × raw",
        min_width=96,
    )
    for col in ("measurement", "checks/s", "÷ raw", "÷ raw batched"):
        table.add_column(col, justify="left" if col == "measurement" else "right", no_wrap=True)
    raw = f"raw (resetJointState × {rates.get('arm_joints', 7)})"
    rows = ((raw, "raw"), ("raw batched", "raw_batched"),
            ("checked: collision(state)", "checked"), ("group checker (arm)", "group_checker"),
            (f"batched (broad phase × {rates.get('batch_size', 25)}, then group checker)",
             "batched"),
            (f"broad phase alone (clears {100 * rates.get('broad_phase_free', 0):.0f} %)",
             "broad_phase"))
    for label, key in rows:
        rate = rates.get(f"{key}_per_s")
        if rate is None:
            continue
        table.add_row(label, fmt(rate, 0), f"{rate / rates['raw_per_s']:.2f}",
                      f"{rate / rates['raw_batched_per_s']:.2f}")
    out.print(table)


def _print_batch(out, batch: dict) -> None:
    from rich.table import Table

    table = Table(
        title=f"Broad phase on / off: {batch['trials']} seeds ({batch['strategy']}), "
        f"{batch['same_tree']} with the same tree",
        caption="configurations checked per second inside planning: decided by pybullet or "
        "by the broad phase alone, over the time inside both",
    )
    for col in ("batch_checks", "solved", "median time (s)", "configs/s", "pybullet checks",
                "broad-phase free"):
        table.add_column(col, justify="left" if col == "batch_checks" else "right")
    for arm in ("on", "off"):
        a = batch["arms"][arm]
        table.add_row(arm, f"{a['solved']}/{batch['trials']}", fmt(a["median_planning_time_s"], 3),
                      fmt(a["configs_per_s"], 0), f"{a['pybullet_checks']:,}",
                      f"{a['filter_free']:,} / {a['filter_configs']:,}")
    out.print(table)
    out.print(f"median planning time off / on: {fmt(batch['planning_time_ratio_off_on'], 2)}; "
              f"configs/s on / off: {fmt(batch['configs_per_s_ratio_on_off'], 2)}")
