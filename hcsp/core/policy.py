"""The policy interface: CHOOSESTARTGOALSETS of Alg. 1 (thesis §2.2 item 2).

A policy decides which node of the trajectory tree to grow next. It keeps its
own statistics keyed by node id and explains each choice with the candidates
it weighed, so a user can see *why* it went there.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import ClassVar

import numpy as np

from hcsp.core.tree import TrajectoryTree


@dataclass(frozen=True)
class Candidate:
    """A node the policy weighed, with the numbers it weighed it by."""

    node_id: int
    weights: Mapping[str, float]
    chosen: bool = False


@dataclass(frozen=True)
class Selection:
    """A policy's choice of node to expand, and its reasons.

    Attributes:
        node_id: the node to expand.
        rule: a short name of the rule that chose it (e.g. ``"bayes-ucb2"``).
        candidates: the best-ranked candidates (chosen one included), for
            inspection; not necessarily every node.
    """

    node_id: int
    rule: str
    candidates: Sequence[Candidate] = field(default=())


class Policy(ABC):
    """Chooses where to grow the tree."""

    name: ClassVar[str] = "policy"

    def reset(self, tree: TrajectoryTree, rng: np.random.Generator) -> None:
        """Start over on a fresh tree (holding only its root)."""
        self.rng = rng

    @abstractmethod
    def select(self, tree: TrajectoryTree, iteration: int) -> Selection | None:
        """The node to expand at ``iteration`` (1-based); None if none is expandable."""

    def observe(self, tree: TrajectoryTree, node_id: int) -> None:  # noqa: B027
        """Fold in a node just added to the tree (succeeded or failed)."""

    def add_pending(self, tree: TrajectoryTree, node_id: int) -> None:  # noqa: B027
        """An expansion of ``node_id`` was dispatched and has not come back yet.

        Parallel search (:mod:`hcsp.parallel`, thesis §7.1.1) keeps several
        expansions in flight; a policy may count them when it selects the next
        one (e.g. MCTS's virtual loss), until :meth:`remove_pending`. Called
        once per pending expansion, never by the one-at-a-time planner.
        """

    def remove_pending(self, tree: TrajectoryTree, node_id: int) -> None:  # noqa: B027
        """Undo one :meth:`add_pending` of ``node_id`` (its outcome is about to be
        observed, or was abandoned)."""

    def on_locked(self, tree: TrajectoryTree, node_ids: Sequence[int]) -> None:  # noqa: B027
        """Nodes a checkpoint froze; they must never be selected again."""

    def node_stats(self, node_id: int) -> dict[str, float]:
        """The policy's statistics for one node (for inspectors and recorders)."""
        return {}

    def track_changes(self) -> bool:
        """Start noting which nodes' μ or σ change (for :meth:`drain_changes`).

        Returns False for policies that keep no such values.
        """
        return False

    def drain_changes(self) -> list[float] | None:
        """Every change of a node's μ or σ since the last call, in order, as one flat
        list ``[id, μ, σ, id, μ, σ, …]`` (a node may appear more than once: its
        last entry holds); None unless :meth:`track_changes` returned True."""
        return None

    def value_arrays(self) -> tuple[np.ndarray, np.ndarray] | None:
        """Every node's estimated success probability μ and its standard deviation σ,
        as two arrays indexed by node id (copies); None for policies without them."""
        return None
