"""The parallel-search flags (thesis §7.1.1), written once for ``hcsp plan``,
``hcsp bench parallel`` and ``hcsp app``, and ``hcsp plan``'s parallel run."""

from __future__ import annotations

import argparse
from typing import TYPE_CHECKING, Any

from hcsp.cli import UserError
from hcsp.cli.arguments import positive_int, positive_seconds

if TYPE_CHECKING:
    from hcsp.parallel.factory import Schedule

SCHEDULE_HELP = (
    "the parallel schedule: shortening (the sequential search on one worker, arm-path "
    "shortening on the others, long iterations speculated to fail: the sequential tree), "
    "tree (one shared tree, --in-flight expansions at once, folded as they arrive) or "
    "tree-ordered (the same folded in dispatch order: the same tree for a seed on any "
    "backend); default: the scene's defaults.parallel (the schedule measured best for "
    "it), else shortening where its edges are planned motions, tree where they are cheap")


def add_schedule_arguments(group: Any) -> None:
    """``--parallel MODE``, ``--in-flight K`` and ``--speculate-after S|off``."""
    from hcsp.parallel.factory import MODES

    group.add_argument("--parallel", choices=MODES, default=None, metavar="MODE",
                       help=SCHEDULE_HELP)
    group.add_argument("--in-flight", type=positive_int, metavar="K",
                       help="tree schedules: expansions in flight at once (default: the "
                       "workers)")
    group.add_argument("--speculate-after", default=None, metavar="SECONDS|off",
                       help="shortening schedule: an iteration still running after this long, "
                       "with a worker idle, is taken to fail and the search goes on past it; "
                       "if it succeeds after all that work is taken back (the sequential tree "
                       "either way; default 0.15, off: never)")


def add_worker_arguments(group: Any, *, ray_workers_help: str) -> None:
    """``--workers N``, ``--ray [ADDRESS]`` and ``--expansion-timeout S``."""
    group.add_argument("--workers", type=positive_int, metavar="N",
                       help="expand on N worker processes (local spawned processes, or Ray "
                       f"actors with --ray; {ray_workers_help})")
    group.add_argument("--ray", nargs="?", const="", default=None, metavar="ADDRESS",
                       help="expand on Ray actors: a new local Ray instance, or the cluster at "
                       "ADDRESS (HOST:PORT, ray://HOST:PORT or auto)")
    group.add_argument("--expansion-timeout", type=positive_seconds, default=300.0,
                       metavar="SECONDS",
                       help="a worker taking longer over one expansion is replaced and the "
                       "expansion counts as failed (default 300)")


def schedule_of(args: argparse.Namespace) -> Schedule:
    """The checked schedule flags of ``args`` (a one-line UserError otherwise)."""
    from hcsp.parallel.factory import Schedule, check_mode
    from hcsp.parallel.speculation import DEFAULT_SPECULATE_AFTER_S, parse_speculate_after

    try:
        speculate = (DEFAULT_SPECULATE_AFTER_S if args.speculate_after is None
                     else parse_speculate_after(args.speculate_after))
        check_mode(args.parallel, in_flight=args.in_flight,
                   speculate_given=args.speculate_after is not None)
    except ValueError as exc:
        raise UserError(str(exc)) from None
    return Schedule(args.parallel, args.in_flight, speculate)


def refuse_schedule_without_workers(args: argparse.Namespace) -> None:
    """The schedule flags need workers (UserError naming the first given)."""
    for flag, given in (("--parallel", args.parallel is not None),
                        ("--in-flight", args.in_flight is not None),
                        ("--speculate-after", args.speculate_after is not None)):
        if given:
            raise UserError(f"{flag} needs --workers or --ray")


def run_parallel(args: argparse.Namespace, scene: Any, strategy: str, seed: int, budget: int,
                 time_limit: float | None) -> tuple[Any, Any, dict[str, Any]]:
    """``hcsp plan`` with expansions on local processes or Ray actors: the result, the
    planner and the ``parallel`` part of the report."""
    from hcsp.parallel import BackendError, LocalBackend, SceneSpec, make_driver

    schedule = schedule_of(args)
    spec = SceneSpec.from_scene(scene)
    try:
        if args.ray is not None:
            from hcsp.parallel.ray_backend import RayBackend

            backend = RayBackend(workers=args.workers, address=args.ray or None,
                                 timeout_s=args.expansion_timeout)
        else:
            backend = LocalBackend(workers=args.workers, timeout_s=args.expansion_timeout)
        with backend:
            backend.start(spec)
            driver = make_driver(scene.planner(strategy=strategy, seed=seed), backend, spec,
                                 schedule=schedule)
            result = driver.run(budget=budget, time_limit=time_limit,
                                until_solved=not args.keep_going)
    except (BackendError, ValueError) as exc:
        raise UserError(str(exc)) from None
    info: dict[str, Any] = {
        "backend": backend.name,
        "workers": backend.workers,
        "mode": result.mode,
        "in_flight": getattr(driver, "k", 1),
        "expansions": result.expansions,
        "abandoned": result.abandoned,
        "lost": result.lost,
        "wall_s": result.wall_s,
        "restarts": backend.stats.restarts,
    }
    if result.mode == "shortening":
        info.update(search_wall_s=result.search_wall_s, shortened=result.shortened,
                    kept_unshortened=result.kept_unshortened, unshortened=result.unshortened,
                    shortening_lost=result.shortening_lost,
                    speculate_after_s=schedule.speculate_after_s, speculated=result.speculated,
                    speculation_held=result.speculation_held,
                    speculative_dropped=result.speculative_dropped)
    return result, driver.planner, info


def parallel_summary_lines(info: dict[str, Any] | None) -> list[str]:
    """The ``parallel`` lines of ``hcsp plan``'s summary."""
    if not info:
        return []
    lines = [f"parallel    {info['backend']}, {info['workers']} workers, schedule "
             f"{info['mode']}, {info['in_flight']} in flight: {info['expansions']} expansions "
             f"({info['abandoned']} abandoned, {info['lost']} lost to worker failures), "
             f"{info['wall_s']:.2f} s wall"]
    if "shortened" in info:
        lines.append(f"shortening  deferred: {info['shortened']} paths shortened on idle "
                     f"workers, {info['kept_unshortened']} kept unshortened (the shortened "
                     f"failed the re-check), {info['unshortened']} not waited for (off the "
                     f"solution, or past the time limit), "
                     f"{info['shortening_lost']} lost; search {info['search_wall_s']:.2f} s "
                     f"of the wall time")
        if info["speculate_after_s"] is not None:
            lines.append(f"speculation {info['speculated']} iterations running over "
                         f"{info['speculate_after_s']:g} s taken to fail, "
                         f"{info['speculation_held']} did; {info['speculative_dropped']} "
                         f"expansions grown past the others taken back")
    return lines
