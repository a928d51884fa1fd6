"""``hcsp plan``'s parallel search (thesis §7.1.1): its flags and its run."""

from __future__ import annotations

import argparse
from collections.abc import Callable

from hcsp.cli import UserError


def add_parallel_arguments(parser: argparse.ArgumentParser, *,
                           positive_int: Callable[[str], int],
                           seconds: Callable[[str], float]) -> None:
    """The ``parallel search`` flags of ``hcsp plan``."""
    par = parser.add_argument_group("parallel search (thesis §7.1.1)")
    par.add_argument("--workers", type=positive_int, metavar="N",
                     help="expand on N worker processes (local spawned processes, or Ray "
                     "actors with --ray; default with --ray: the cluster's CPUs)")
    par.add_argument("--ray", nargs="?", const="", default=None, metavar="ADDRESS",
                     help="expand on Ray actors: a new local Ray instance, or the cluster at "
                     "ADDRESS (HOST:PORT, ray://HOST:PORT or auto)")
    par.add_argument("--in-flight", type=positive_int, metavar="K",
                     help="expansions in flight at once (default: the workers; with "
                     "--pipeline: iterations along the chain, default twice the workers)")
    par.add_argument("--deterministic", action="store_true",
                     help="fold outcomes in dispatch order: the same seed and --in-flight give "
                     "the same tree on any backend (workers may wait for the oldest)")
    par.add_argument("--pending", choices=("visit", "loss"), default=None,
                     help="how MCTS counts an expansion in flight in its source's score: a "
                     "virtual visit (σ shrinks; default) or a virtual loss (a failed child)")
    par.add_argument("--pipeline", action="store_true",
                     help="keep the sequential planner's tree and overlap its dive: as soon as "
                     "an expansion's sample is back, its would-be child is expanded too "
                     "(--in-flight iterations along the chain; kept only if the policy then "
                     "chooses it)")
    par.add_argument("--trees", type=positive_int, metavar="T", default=None,
                     help="grow T independent trees (own seeds, own policies) on the shared "
                     "workers and report the first to solve: root parallelization, fastest "
                     "where time to a solution is heavy-tailed (T <= --in-flight; the budget "
                     "is per tree; --deterministic: the lowest-iteration solve wins)")
    par.add_argument("--defer-shortening", action="store_true",
                     help="the sequential search one iteration at a time, each arm path's "
                     "shortening on an idle worker (the sequential tree and trajectories; "
                     "the run ends when every edge is shortened)")
    par.add_argument("--speculate-after", default=None, metavar="SECONDS|off",
                     help="with --defer-shortening: an iteration still running after this "
                     "long, with a worker idle, is taken to fail and the search goes on past "
                     "it there; if it succeeds after all, that work is taken back (the "
                     "sequential tree either way; default 0.15, off: never)")
    par.add_argument("--idle-spin", type=float, default=0.0, metavar="SECONDS",
                     help="an idle worker polls for its next job this long before it blocks "
                     "(default 0: at once); on a VM whose idle vCPUs come back slowly this "
                     "makes a worker with short gaps between jobs faster, at the cost of "
                     "CPU while idle")
    par.add_argument("--expansion-timeout", type=seconds, default=300.0, metavar="SECONDS",
                     help="a worker taking longer over one expansion is replaced and the "
                     "expansion counts as failed (default 300)")


def run_parallel(args: argparse.Namespace, scene, strategy: str, seed: int, budget: int,
                  time_limit: float | None):
    """Plan with expansions on local processes or Ray actors (thesis §7.1.1)."""
    from hcsp.parallel import BackendError, LocalBackend, SceneSpec, parallel_planner
    from hcsp.parallel.idle import check_idle_spin
    from hcsp.parallel.speculation import DEFAULT_SPECULATE_AFTER_S, parse_speculate_after

    spec = SceneSpec.from_scene(scene)
    try:
        check_idle_spin(args.idle_spin, what="--idle-spin")
        if args.speculate_after is not None and not args.defer_shortening:
            raise UserError("--speculate-after needs --defer-shortening")
        speculate_after = (DEFAULT_SPECULATE_AFTER_S if args.speculate_after is None
                           else parse_speculate_after(args.speculate_after))
        if args.ray is not None:
            from hcsp.parallel.ray_backend import RayBackend

            backend = RayBackend(workers=args.workers, address=args.ray or None,
                                 timeout_s=args.expansion_timeout, idle_spin_s=args.idle_spin)
        else:
            backend = LocalBackend(workers=args.workers, timeout_s=args.expansion_timeout,
                                   idle_spin_s=args.idle_spin)
        if args.pipeline and (args.deterministic or args.pending is not None):
            raise UserError("--pipeline keeps the sequential tree by itself: drop "
                            "--deterministic / --pending")
        if args.trees is not None and args.pipeline:
            raise UserError("--trees grows independent trees, --pipeline one: pick one")
        if args.defer_shortening and (args.pipeline or args.trees is not None
                                      or args.deterministic or args.pending is not None
                                      or args.in_flight is not None):
            raise UserError("--defer-shortening runs the sequential search as it is: drop "
                            "--pipeline / --trees / --deterministic / --pending / --in-flight")
        if args.trees is not None and args.keep_going:
            raise UserError("--trees stops at the first tree to solve: drop --keep-going")
        with backend:
            backend.start(spec)
            if args.trees is not None:
                from hcsp.parallel.roots import independent_trees

                driver = independent_trees(scene, backend, trees=args.trees,
                                           strategy=strategy, seed=seed,
                                           in_flight=args.in_flight,
                                           deterministic=args.deterministic,
                                           pending=args.pending)
            elif args.defer_shortening:
                from hcsp.parallel.refine import RefiningPlanner

                driver = RefiningPlanner(scene.planner(strategy=strategy, seed=seed),
                                         backend, spec, speculate_after_s=speculate_after)
            elif args.pipeline:
                from hcsp.parallel.pipeline import PipelinedPlanner

                driver = PipelinedPlanner(scene.planner(strategy=strategy, seed=seed),
                                          backend, spec, depth=args.in_flight)
            else:
                driver = parallel_planner(scene, backend, strategy=strategy, seed=seed,
                                          in_flight=args.in_flight,
                                          deterministic=args.deterministic,
                                          pending=args.pending)
            # independent trees always stop at the first solve (--keep-going refused above)
            until = {} if args.trees is not None else {"until_solved": not args.keep_going}
            result = driver.run(budget=budget, time_limit=time_limit, **until)
    except (BackendError, ValueError) as exc:
        raise UserError(str(exc)) from None
    pipelined, refining = args.pipeline, args.defer_shortening
    in_order = pipelined or refining
    info = {
        "backend": backend.name,
        "workers": backend.workers,
        "in_flight": driver.depth if pipelined else 1 if refining else driver.k,
        "deterministic": True if in_order else driver.deterministic,
        "mode": "in order, pipelined" if pipelined else
                "in order, shortening deferred" if refining else (
                "in dispatch order" if driver.deterministic else "as completed"),
        "pending": None if in_order else getattr(driver.planner.policy, "pending", None),
        "expansions": result.expansions,
        "abandoned": result.abandoned,
        "lost": result.lost,
        "wall_s": result.wall_s,
        "restarts": backend.stats.restarts,
        "idle_spin_s": backend.idle_spin_s,
        **({"speculated": result.speculated, "hits": result.hits} if pipelined else {}),
        **({"search_wall_s": result.search_wall_s, "shortened": result.refined,
            "kept_unshortened": result.kept, "unshortened": result.unrefined,
            "shortening_lost": result.refine_lost, "speculate_after_s": speculate_after,
            "speculated_failures": result.speculated,
            "speculations_held": result.speculation_held,
            "speculative_dropped": result.speculative_dropped} if refining else {}),
        **({"trees": len(result.tree_seeds), "winner": result.winner,
            "tree_seeds": list(result.tree_seeds),
            "tree_iterations": list(result.tree_iterations),
            "tree_solved": list(result.tree_solved)} if args.trees is not None else {}),
    }
    return result, driver.planner, info
