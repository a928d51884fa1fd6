"""The table-clearing benchmark (thesis §4.3): layouts with 0, 1 and 2 glasses in the plate's way.

Every variant is planned from the same planner seeds: trial ``i`` uses
:func:`~hcsp.bench.gates.planner_seed` ``(seed, i)``. Per trial it records
whether the first solution was found (within the iteration budget and the
time limit), the planner's iterations and time, and what the solution does
in the repetition (§3.1.3): its **repetitions**, read from the solution's
action paths — each start of a branch of the Parallel under the Repetition
is one repetition, a *glass move* or a *slide* — and, for each glass move,
whether that glass stood in the plate's slide corridor when it was picked up
(:func:`~hcsp.domains.manipulation.tabletop.blocks_slide`, the corridor of the
scene's ``slide`` action to its largest overhang).

Trials run on spawned worker processes (:func:`~hcsp.bench.pool.run_jobs`),
each loading the three scenes once; results are sorted by trial index, so
they do not depend on ``workers`` (measured times do).
"""

from __future__ import annotations

import os
import time
from collections.abc import Sequence
from dataclasses import asdict, dataclass, fields
from pathlib import Path
from typing import Any

from hcsp.bench.common import cached_scene, distribution
from hcsp.bench.gates import default_workers, planner_seed
from hcsp.bench.pick_place import ProgressFn
from hcsp.bench.pool import run_jobs
from hcsp.policies import make_policy

SCENES_DIR = Path(__file__).resolve().parents[2] / "scenes"
#: blocking glasses -> the scene of that layout.
VARIANTS: dict[int, Path] = {
    0: SCENES_DIR / "table_clearing_blocked_0.yaml",
    1: SCENES_DIR / "table_clearing_blocked_1.yaml",
    2: SCENES_DIR / "table_clearing.yaml",
}


@dataclass(frozen=True)
class Repetition:
    """One pass of the table-clearing repetition in a solution.

    Attributes:
        branch: the Parallel branch taken (e.g. ``"move_glass_2"``).
        kind: ``"slide"`` (the branch holds a slide action) or ``"move"``.
        obj: the object the branch's first step acts on (the glass moved).
        blocking: for a move, did that glass stand in the plate's slide
            corridor when the move began.
        node: the tree node where the branch's first step ended.
    """

    branch: str
    kind: str
    obj: str
    blocking: bool
    node: int


def _repetition_parallel(root: Any) -> Any:
    """The Parallel that is the child of the hierarchy's first Repetition."""
    from hcsp.actions.general import ParallelAction, RepetitionAction

    for action in root.walk():
        if isinstance(action, RepetitionAction) and isinstance(action.child, ParallelAction):
            return action.child
    raise ValueError("the hierarchy has no repetition of a parallel")


def solution_repetitions(scene: Any, tree: Any, node_ids: Sequence[int]) -> list[Repetition]:
    """The repetitions of a table-clearing solution (``node_ids``: root first).

    A repetition begins at each node whose action is the first primitive of a
    branch of the repeated Parallel; a branch holding a
    :class:`~hcsp.domains.manipulation.slide.SlideAction` is a slide, any other a move of
    the object its first primitive names (``params["object"]`` of its sampler).
    """
    from hcsp.domains.manipulation.slide import SlideAction

    parallel = _repetition_parallel(scene.root)
    world = scene.world
    first: dict[str, Any] = {}  # branch name -> its first primitive
    slide: SlideAction | None = None
    slide_branches: set[str] = set()
    for branch in parallel.children():
        prims = [a for a in branch.walk() if a.is_primitive]
        first[branch.name] = prims[0]
        for a in prims:
            if isinstance(a, SlideAction):
                slide = a
                slide_branches.add(branch.name)
    out: list[Repetition] = []
    for node_id in node_ids[1:]:
        node = tree[node_id]
        path = node.action_path
        if parallel.name not in path[:-1]:
            continue
        branch = path[path.index(parallel.name) + 1]
        if first[branch].name != path[-1]:
            continue
        if branch in slide_branches:
            out.append(Repetition(branch, "slide", slide.obj if slide else "", False, node_id))
            continue
        obj = str(getattr(first[branch], "params", {}).get("object", ""))
        out.append(Repetition(branch, "move", obj,
                              _blocks(world, tree[node.parent].state, slide, obj), node_id))
    return out


def _blocks(world: Any, state: Any, slide: Any, obj: str) -> bool:
    """Does ``obj`` stand in the corridor of ``slide``'s object in ``state``?"""
    from hcsp.domains.manipulation.tabletop import blocks_slide, edge, support

    if slide is None or obj not in world.movable:
        return False
    top = support(world, state, slide.obj)
    if top is None:
        return False
    return blocks_slide(
        edge(top, slide.edge), world.object_pose(state, slide.obj)[:2],
        world.object_info(slide.obj).radius, world.object_pose(state, obj)[:2],
        world.object_info(obj).radius, overhang=slide.overhang[1])


@dataclass(frozen=True)
class TableClearingConfig:
    """What to run.

    Attributes:
        trials: trials per variant (trial ``i`` has the same seed in each).
        variants: the layouts, by their number of blocking glasses (keys of
            :data:`VARIANTS`).
        strategy: the search strategy.
        budget: maximum planner iterations per trial.
        time_limit_s: maximum planning seconds per trial (unsolved when reached).
        seed: the benchmark seed planner seeds derive from.
        workers: worker processes (None: all cores; 1 runs in-process).
    """

    trials: int = 10
    variants: tuple[int, ...] = (0, 1, 2)
    strategy: str = "mcts"
    budget: int = 3000
    time_limit_s: float = 120.0
    seed: int = 0
    workers: int | None = None

    def validate(self) -> None:
        """Raise ValueError with a one-line message on a bad setting."""
        for flag, value in (("--trials", self.trials), ("--budget", self.budget)):
            if value < 1:
                raise ValueError(f"{flag} must be >= 1 (got {value})")
        if not self.time_limit_s > 0.0:
            raise ValueError(f"--time-limit must be > 0 (got {self.time_limit_s})")
        if self.seed < 0:
            raise ValueError(f"--seed must be >= 0 (got {self.seed})")
        if self.workers is not None and self.workers < 1:
            raise ValueError(f"--workers must be >= 1 (got {self.workers})")
        if not self.variants or len(set(self.variants)) != len(self.variants):
            raise ValueError("--variants needs distinct layouts")
        for v in self.variants:
            if v not in VARIANTS:
                raise ValueError(f"--variants: unknown layout {v} (known: "
                                 f"{', '.join(map(str, VARIANTS))} blocking glasses)")
        make_policy(self.strategy)  # ValueError naming the known strategies

    def scenes(self) -> tuple[str, ...]:
        return tuple(str(VARIANTS[v]) for v in self.variants)


@dataclass(frozen=True)
class TableClearingTrial:
    """One layout on one seed. Times in seconds (wall clock, one core).

    Attributes:
        index, seed: trial index and its planner seed.
        solved, iterations, stopped_by: the run's outcome (iterations performed).
        planning_time_s: the planner's own time.
        nodes, failed_edges: tree size and failed (red) edges.
        moves, blocking_moves, slides: repetitions of the solution: glass
            moves, of them moves of a glass in the slide corridor, and slides
            (all 0 when unsolved).
        moved: the glasses moved, in order.
        motion_calls, motion_seconds, ik_calls, ik_seconds: backend calls and
            the time inside them (OMPL and straight-line edges; IK).
    """

    index: int
    seed: int
    solved: bool
    iterations: int
    stopped_by: str
    planning_time_s: float
    nodes: int
    failed_edges: int
    moves: int
    blocking_moves: int
    slides: int
    moved: tuple[str, ...]
    motion_calls: int
    motion_seconds: float
    ik_calls: int
    ik_seconds: float


def run_trial(variant: int, index: int, config: TableClearingConfig) -> TableClearingTrial:
    """Plan layout ``variant`` from trial ``index``'s seed."""
    scene = cached_scene(str(VARIANTS[variant]))
    world = scene.world
    seed = planner_seed(config.seed, index)
    planner = scene.planner(strategy=config.strategy, seed=seed)
    world.collision.reset_counters()
    world.stats.reset()
    result = planner.run(budget=config.budget, time_limit=config.time_limit_s,
                         until_solved=True)
    reps = solution_repetitions(scene, planner.tree, result.solution) if result.solved else []
    moves = [r for r in reps if r.kind == "move"]
    stats = world.stats
    return TableClearingTrial(
        index=index, seed=seed, solved=result.solved, iterations=result.iterations,
        stopped_by=result.stopped_by, planning_time_s=result.planning_time_s,
        nodes=len(planner.tree), failed_edges=planner.tree.failed_count,
        moves=len(moves), blocking_moves=sum(r.blocking for r in moves),
        slides=sum(r.kind == "slide" for r in reps), moved=tuple(r.obj for r in moves),
        motion_calls=stats.motion_calls, motion_seconds=stats.motion_seconds,
        ik_calls=stats.ik_calls, ik_seconds=stats.ik_seconds,
    )


def _counts(values: list[int]) -> dict[str, int]:
    """How many trials had each value (keys as text, sorted)."""
    keys = sorted(set(values))
    return {str(k): values.count(k) for k in keys}


def _variant_json(trials: list[TableClearingTrial]) -> dict[str, Any]:
    solved = [t for t in trials if t.solved]
    out: dict[str, Any] = {
        "solved": len(solved),
        "n": len(trials),
        "planning_time_s": distribution([t.planning_time_s for t in trials]),
        "iterations": distribution([float(t.iterations) for t in trials]),
    }
    if solved:
        out["solved_planning_time_s"] = distribution([t.planning_time_s for t in solved])
        out["moves"] = distribution([float(t.moves) for t in solved])
        out["moves_count"] = _counts([t.moves for t in solved])
        out["blocking_moves_count"] = _counts([t.blocking_moves for t in solved])
        out["slides_count"] = _counts([t.slides for t in solved])
        out["repetitions_count"] = _counts([t.moves + t.slides for t in solved])
    out["trials"] = {
        f.name: [list(v) if isinstance(v := getattr(t, f.name), tuple) else v for t in trials]
        for f in fields(TableClearingTrial)
    }
    return out


def _load_scenes(paths: tuple[str, ...]) -> None:
    """Worker initializer: load every layout's scene once."""
    for path in paths:
        cached_scene(path)


def run_table_clearing(
    config: TableClearingConfig, *, progress: ProgressFn | None = None
) -> dict[str, Any]:
    """Run every variant for every trial.

    Keyword Args:
        progress: ``progress(variant_key, 1)`` as trials finish (keys ``"0"``, ``"1"``, ...).

    Returns:
        Plain JSON-able data: the configuration, per variant (keyed by its
        number of blocking glasses, as text) the statistics and the per-trial
        columns, and the wall time (s).
    """
    config.validate()
    workers = default_workers() if config.workers is None else int(config.workers)
    workers = max(1, min(workers, config.trials * len(config.variants)))
    jobs = [(str(v), (v, i, config)) for i in range(config.trials) for v in config.variants]
    t0 = time.perf_counter()
    raw: dict[str, list[TableClearingTrial]] = {key: [] for key, _ in jobs}

    def done(job: tuple, trial: TableClearingTrial) -> None:
        key = str(job[0])
        raw[key].append(trial)
        if progress:
            progress(key, 1)

    run_jobs(run_trial, [args for _, args in jobs], workers=workers,
             initializer=_load_scenes, initargs=(config.scenes(),), done=done)
    wall = time.perf_counter() - t0
    settings = asdict(config)
    settings.update(workers=workers, variants=list(config.variants))
    root = SCENES_DIR.parent
    variants = {}
    for v in config.variants:
        trials = sorted(raw[str(v)], key=lambda t: t.index)
        variants[str(v)] = {"blocking": v, "scene": str(VARIANTS[v].relative_to(root)),
                            **_variant_json(trials)}
    return {
        "domain": "table_clearing",
        **settings,
        "cpu_count": os.cpu_count(),
        "variants": variants,
        "wall_time_s": wall,
    }
