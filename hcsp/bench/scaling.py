"""How the MCTS policy's own cost per iteration grows with the tree.

A real :class:`~hcsp.core.search.Planner` with an
:class:`~hcsp.policies.mcts.MCTSPolicy` grows one tree on a gate world whose
last wall has no opening, so the goal is never reached and the tree's depth
stays bounded by the wall count (8 by default, as in the 8-wall experiment):
the measurement isolates the cost of tree *size*; costs that grow with depth
(O(depth²) per update) are the same at every size. At each requested size the
next ``iterations`` planner steps are run with ``policy.select`` and
``policy.observe`` wrapped by ``time.perf_counter`` accumulators: only the
policy's selection and statistics update are timed, not the domain's
sampling and edge planning nor the planner's bookkeeping.

Every planner step adds exactly one node (succeeded or failed), so the
measurement at size ``s`` sees trees of ``s`` … ``s + iterations`` nodes; the
next size is grown from there.
"""

from __future__ import annotations

import cProfile
import io
import pstats
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

from hcsp.core.search import Planner
from hcsp.domains.gates import (
    DEFAULT_C,
    GateWorld,
    gate_hierarchy,
    generate_gate_world,
    start_state,
)
from hcsp.policies.mcts import MCTSPolicy

ScalingProgressFn = Callable[[int, int, str], None]
"""``progress(steps_done, steps_total, what)``: planner steps so far of all planned."""


@dataclass(frozen=True)
class ScalingPoint:
    """Policy cost at one tree size.

    Attributes:
        size: the requested tree size (nodes).
        nodes: the tree's size when the measurement started (``size``, or
            more when an earlier measurement already grew past it).
        select_us: mean microseconds per ``policy.select`` call.
        observe_us: mean microseconds per ``policy.observe`` call.
        step_us: mean microseconds per whole planner step (for context).
        max_depth: deepest succeeded node when the measurement started.
    """

    size: int
    nodes: int
    select_us: float
    observe_us: float
    step_us: float
    max_depth: int

    @property
    def us_per_iteration(self) -> float:
        """Policy microseconds per iteration: select + observe."""
        return self.select_us + self.observe_us


@dataclass(frozen=True)
class ScalingResult:
    """Measured points, in increasing size; ``profile`` is pstats text or ''."""

    points: tuple[ScalingPoint, ...]
    iterations: int
    seed: int
    walls: int
    profile: str = ""

    @property
    def ratio(self) -> float:
        """Cost at the largest size / cost at the smallest."""
        return self.points[-1].us_per_iteration / self.points[0].us_per_iteration

    def to_json(self) -> dict:
        return {
            "sizes": [p.size for p in self.points],
            "us_per_iteration": [p.us_per_iteration for p in self.points],
            "ratio_largest_to_smallest": self.ratio,
            "nodes_at_start": [p.nodes for p in self.points],
            "select_us_per_iteration": [p.select_us for p in self.points],
            "observe_us_per_iteration": [p.observe_us for p in self.points],
            "step_us_per_iteration": [p.step_us for p in self.points],
            "max_depth": [p.max_depth for p in self.points],
            "iterations": self.iterations,
            "seed": self.seed,
            "walls": self.walls,
        }


class _Timed:
    """Wraps a bound method with a perf_counter accumulator (and optional profiler)."""

    def __init__(self, fn: Callable) -> None:
        self.fn = fn
        self.seconds = 0.0
        self.calls = 0
        self.profiler: cProfile.Profile | None = None

    def __call__(self, *args, **kwargs):
        prof = self.profiler
        if prof is not None:
            prof.enable()
        t0 = time.perf_counter()
        try:
            return self.fn(*args, **kwargs)
        finally:
            self.seconds += time.perf_counter() - t0
            self.calls += 1
            if prof is not None:
                prof.disable()

    def reset(self) -> None:
        self.seconds = 0.0
        self.calls = 0


def _plan_total(sizes: Sequence[int], iterations: int, *, profile: bool) -> int:
    """Planner steps the whole measurement performs (one node per step)."""
    nodes, total = 1, 0
    for s in sizes:
        grow = max(s - nodes, 0)
        total += grow + iterations
        nodes += grow + iterations
    return total + (iterations if profile else 0)


def check_scaling_args(
    sizes: Sequence[int], *, iterations: int, walls: int, seed: int
) -> list[int]:
    """The sorted distinct sizes; ValueError with a one-line message on a bad setting."""
    unique = sorted({int(s) for s in sizes})
    if not unique or unique[0] < 1:
        raise ValueError(f"--sizes must be positive tree sizes (got {list(sizes)})")
    if iterations < 1:
        raise ValueError(f"--iterations must be >= 1 (got {iterations})")
    if walls < 1:
        raise ValueError(f"--walls must be >= 1 (got {walls})")
    if seed < 0:
        raise ValueError(f"--seed must be >= 0 (got {seed})")
    return unique


def measure_mcts_scaling(
    sizes: Sequence[int] = (1_000, 10_000, 100_000),
    *,
    iterations: int = 500,
    seed: int = 0,
    walls: int = 8,
    c: float = DEFAULT_C,
    profile: bool = False,
    progress: ScalingProgressFn | None = None,
) -> ScalingResult:
    """Measure MCTS select + observe microseconds per iteration at each tree size.

    Keyword Args:
        iterations: planner steps timed at each size.
        seed: seeds the world (``default_rng([seed, 0])``) and the planner.
        walls: walls of the gate world (the last one closed): the tree's depth.
        c: the world's transition half-width (wall units).
        profile: after the largest size, profile ``iterations`` more steps'
            select/observe calls with cProfile and return the stats text.
        progress: called every few hundred steps (see :data:`ScalingProgressFn`).
    """
    sizes = check_scaling_args(sizes, iterations=iterations, walls=walls, seed=seed)
    world = generate_gate_world(walls, np.random.default_rng([seed, 0]), c=c)
    closed = np.zeros((0, 2))
    world = GateWorld((*world.openings[:-1], closed), world.c)
    policy = MCTSPolicy()
    planner = Planner(gate_hierarchy(world), start_state(), policy, seed=seed)
    select = _Timed(policy.select)
    observe = _Timed(policy.observe)
    policy.select = select  # type: ignore[method-assign]
    policy.observe = observe  # type: ignore[method-assign]
    total = _plan_total(sizes, iterations, profile=profile)
    done = 0

    def steps(n: int, what: str) -> float:
        nonlocal done
        t0 = time.perf_counter()
        for k in range(n):
            if planner.step().exhausted:
                raise RuntimeError("the MCTS tree ran out of expandable nodes")
            if progress and (k % 200 == 199 or k == n - 1):
                progress(done + k + 1, total, what)
        done += n
        return time.perf_counter() - t0

    points = []
    for size in sizes:
        steps(max(size - len(planner.tree), 0), f"growing to {size:,} nodes")
        start = len(planner.tree)
        depth = planner.tree.max_depth()
        select.reset()
        observe.reset()
        seconds = steps(iterations, f"timing at {size:,} nodes")
        points.append(
            ScalingPoint(
                size=size,
                nodes=start,
                select_us=1e6 * select.seconds / max(select.calls, 1),
                observe_us=1e6 * observe.seconds / max(observe.calls, 1),
                step_us=1e6 * seconds / iterations,
                max_depth=depth,
            )
        )
    text = ""
    if profile:
        prof = cProfile.Profile()
        select.profiler = observe.profiler = prof
        steps(iterations, f"profiling at {len(planner.tree):,} nodes")
        select.profiler = observe.profiler = None
        buf = io.StringIO()
        pstats.Stats(prof, stream=buf).sort_stats("cumulative").print_stats(20)
        text = buf.getvalue()
    return ScalingResult(tuple(points), iterations, seed, walls, text)
