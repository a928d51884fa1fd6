"""What a planning session plans and what it remembers of each iteration.

:class:`SessionSettings` (scene file, strategy, seed, budget), checked by
:func:`check_settings`, and the per-iteration :class:`HistoryPoint` the
charts draw. Plain data, no threads: :mod:`hcsp_app.session` owns the session.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

STRATEGIES: tuple[str, ...] = ("mcts", "normalized", "random", "backtracking")


@dataclass(frozen=True)
class HistoryPoint:
    """The tree after one iteration, for the charts.

    Attributes:
        iteration: planner iteration (1-based).
        nodes: nodes in the tree.
        failed: failed edges.
        root_success: the policy's estimate that the root leads to a solution
            (MCTS's posterior mean; NaN for policies without one).
    """

    iteration: int
    nodes: int
    failed: int
    root_success: float


@dataclass
class SessionSettings:
    """What a session plans: a scene file, a strategy, a seed, an iteration budget."""

    scene_path: Path
    strategy: str
    seed: int
    budget: int


def check_settings(strategy: str | None, seed: int | None, budget: int | None) -> None:
    """Raise ValueError (one line) for an unknown strategy, a negative or
    non-integer seed, or a budget below one iteration; None passes."""
    if strategy is not None and strategy not in STRATEGIES:
        raise ValueError(f"unknown strategy {strategy!r} (known: {', '.join(STRATEGIES)})")
    if seed is not None and (isinstance(seed, bool) or int(seed) != seed or seed < 0):
        raise ValueError(f"seed must be an integer >= 0, got {seed}")
    if budget is not None and (isinstance(budget, bool) or int(budget) != budget or budget < 1):
        raise ValueError(f"budget must be an integer >= 1, got {budget}")
