"""Plan once, execute many ways: replaying the executor over a finished planning run.

The planner is never told where the robot is (thesis §6.1), so the tree a
seed grows is the same whichever traversal policy rides along. A
:class:`PlanningTrace` keeps that tree and how long each planning iteration
took; :func:`replay` then runs an :class:`~hcsp.execution.Executor` over it as
if it had been there: at iteration ``i`` the robot knows exactly the nodes
created before ``i`` (each node records its creation iteration), the clock
advances by iteration ``i``'s duration, and once the last iteration ends the
robot finishes executing the solution. The result is the one
:func:`~hcsp.execution.interleave.run_interleaved` gives for the same seed and
iteration durations (tested), at the cost of one planner run for any number
of policies — which is how ``hcsp bench interleave`` compares them on the
same planning runs.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from hcsp.core.events import Event, StepFinished
from hcsp.core.tree import TrajectoryTree
from hcsp.execution.executor import Executor, TraversalPolicy
from hcsp.execution.interleave import InterleavedRun, conclude
from hcsp.scene.loader import Scene


@dataclass(frozen=True)
class PlanningTrace:
    """A finished planner run as the executor needs it.

    Attributes:
        tree: the final trajectory tree (node ``n`` created at ``tree[n].iteration``).
        iteration_s: measured duration of iterations 1, 2, … (s), the planner's own
            ``StepFinished.elapsed_s``.
        solved: planning found a solution.
        stopped_by: why planning stopped (``RunResult.stopped_by``).
    """

    tree: TrajectoryTree
    iteration_s: tuple[float, ...]
    solved: bool
    stopped_by: str

    @property
    def iterations(self) -> int:
        return len(self.iteration_s)

    @property
    def planning_s(self) -> float:
        """Total measured planning time (s)."""
        return float(sum(self.iteration_s))

    def known_before(self) -> np.ndarray:
        """``k[i - 1]`` = nodes created before iteration ``i`` (what the robot knows
        while iteration ``i`` runs), for ``i = 1 … iterations``."""
        created = np.fromiter((n.iteration for n in self.tree), dtype=np.int64,
                              count=len(self.tree))
        its = np.arange(1, self.iterations + 1)
        return np.searchsorted(created, its, side="left")


def record_trace(scene: Scene, *, seed: int, strategy: str = "mcts", budget: int = 2000,
                 time_limit: float | None = None) -> PlanningTrace:
    """Plan ``scene`` until solved (or out of budget/time) and keep the trace.

    Args:
        seed, strategy, budget, time_limit: as for ``hcsp plan``.
    """
    planner = scene.planner(strategy=strategy, seed=seed)
    durations: list[float] = []

    def observe(event: Event) -> None:
        if isinstance(event, StepFinished):
            durations.append(float(event.elapsed_s))

    planner.subscribe(observe)
    result = planner.run(budget=budget, time_limit=time_limit, until_solved=True)
    return PlanningTrace(planner.tree, tuple(durations), result.solved, result.stopped_by)


def replay(trace: PlanningTrace, policy: TraversalPolicy, *,
           iteration_time_s: float | None = None) -> InterleavedRun:
    """Run ``policy``'s robot over ``trace`` on the shared clock.

    Args:
        policy: where the robot heads while the solution is unknown (a fresh one per call:
            dynamic b keeps the values it used).
        iteration_time_s: the modelled duration of every planning iteration (s);
            None: each iteration's measured duration.
    """
    executor = Executor(trace.tree, policy)
    for dt, known in zip(trace.iteration_s, trace.known_before().tolist(), strict=True):
        executor.advance(dt if iteration_time_s is None else iteration_time_s, known=known)
    return conclude(executor, solved=trace.solved, iterations=trace.iterations)
