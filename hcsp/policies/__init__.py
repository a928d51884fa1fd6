"""Search strategies: where to grow the trajectory tree (thesis §2.2, ch. 5)."""

from __future__ import annotations

from collections.abc import Callable

from hcsp.core.policy import Policy
from hcsp.policies.backtracking import BacktrackingPolicy
from hcsp.policies.mcts import MCTSPolicy
from hcsp.policies.simple import NormalizedPolicy, RandomPolicy

POLICIES: dict[str, Callable[[], Policy]] = {
    "mcts": MCTSPolicy,
    "normalized": NormalizedPolicy,
    "random": RandomPolicy,
    "backtracking": BacktrackingPolicy,
}


def make_policy(name: str) -> Policy:
    """A fresh policy by name (one of :data:`POLICIES`)."""
    try:
        return POLICIES[name]()
    except KeyError:
        raise ValueError(f"unknown strategy {name!r} (known: {', '.join(POLICIES)})") from None


__all__ = [
    "POLICIES",
    "BacktrackingPolicy",
    "MCTSPolicy",
    "NormalizedPolicy",
    "RandomPolicy",
    "make_policy",
]
