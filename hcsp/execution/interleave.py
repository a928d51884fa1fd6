"""Plan and execute at once (thesis ch. 6): the executor rides along a planner run.

:func:`run_interleaved` plans a scene while an :class:`~hcsp.execution.Executor`
moves the robot over the growing tree. After every planning iteration the
shared clock advances by that iteration's duration — the planner's own
measured step time, or ``iteration_time_s`` to model one (benchmarks state
which). The planner never learns where the robot is. When planning stops
with a solution the robot finishes executing it; the time that takes is the
execution time after planning (Fig. 6.3).
"""

from __future__ import annotations

from dataclasses import dataclass

from hcsp.core.events import Event, StepFinished
from hcsp.execution.executor import Executor, Move, TraversalPolicy
from hcsp.scene.loader import Scene


@dataclass(frozen=True)
class InterleavedRun:
    """One interleaved run.

    Attributes:
        solved: planning found a solution.
        iterations: planning iterations.
        planning_s: time on the shared clock when planning stopped (s).
        execution_after_s: execution time after planning stopped (s; None unsolved).
        traversals_after: edges traversed after planning stopped.
        moves: every edge the robot traversed, in order.
        policy: the traversal policy's name.
    """

    solved: bool
    iterations: int
    planning_s: float
    execution_after_s: float | None
    traversals_after: int
    moves: tuple[Move, ...]
    policy: str


def run_interleaved(scene: Scene, policy: TraversalPolicy, *, seed: int, strategy: str = "mcts",
                    budget: int = 2000, time_limit: float | None = None,
                    iteration_time_s: float | None = None) -> InterleavedRun:
    """Plan ``scene`` until solved (or out of budget/time) with the robot executing along.

    Args:
        policy: where the robot heads while the solution is unknown.
        seed, strategy, budget, time_limit: as for ``hcsp plan``.
        iteration_time_s: the modelled duration of every planning iteration (s);
            None: each iteration's measured duration.
    """
    planner = scene.planner(strategy=strategy, seed=seed)
    executor = Executor(planner.tree, policy)
    known = [len(planner.tree)]  # nodes the robot knows of while an iteration runs

    def observe(event: Event) -> None:
        if isinstance(event, StepFinished):
            step = event.elapsed_s if iteration_time_s is None else iteration_time_s
            executor.advance(step, known=known[0])  # what this iteration adds comes at its end
            known[0] = len(planner.tree)

    planner.subscribe(observe)
    result = planner.run(budget=budget, time_limit=time_limit, until_solved=True)
    return conclude(executor, solved=result.solved, iterations=result.iterations)


def conclude(executor: Executor, *, solved: bool, iterations: int) -> InterleavedRun:
    """Planning has stopped: finish executing (if solved) and summarise the run."""
    planning_s = executor.clock
    after = executor.finish() if solved else None  # now the whole tree is known
    return InterleavedRun(
        solved=solved,
        iterations=iterations,
        planning_s=planning_s,
        execution_after_s=after,
        traversals_after=executor.traversals_since(planning_s) if solved else 0,
        moves=tuple(executor.moves),
        policy=executor.policy.name,
    )
