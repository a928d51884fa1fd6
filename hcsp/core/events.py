"""Typed events the planner emits; observers draw, log or count them.

The planner never draws, logs or prints: the web app, the Rerun recorder and
the benchmark statistics all watch the same events.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

from hcsp.core.policy import Selection
from hcsp.core.tree import Node, TrajectoryTree


@dataclass(frozen=True)
class SearchStarted:
    """The tree exists with its root; emitted once before the first step."""

    tree: TrajectoryTree


@dataclass(frozen=True)
class NodeSelected:
    iteration: int
    selection: Selection


@dataclass(frozen=True)
class NodeAdded:
    """An edge was attempted; ``node`` holds its outcome (status, reason, timing)."""

    iteration: int
    node: Node


@dataclass(frozen=True)
class NodesLocked:
    """``node_ids`` will not grow again: a checkpoint was reached at ``at_node``, or
    (``checkpoint`` "gave up") the failed edge ``at_node`` made an action give up on
    them, ``reason`` says why."""

    iteration: int
    checkpoint: str
    at_node: int
    node_ids: tuple[int, ...]
    reason: str = ""


@dataclass(frozen=True)
class SolutionFound:
    iteration: int
    goal_id: int
    path: tuple[int, ...]


@dataclass(frozen=True)
class SearchExhausted:
    """No node can be expanded any more."""

    iteration: int


@dataclass(frozen=True)
class StepFinished:
    iteration: int
    elapsed_s: float


Event = (
    SearchStarted
    | NodeSelected
    | NodeAdded
    | NodesLocked
    | SolutionFound
    | SearchExhausted
    | StepFinished
)
Observer = Callable[[Event], None]
