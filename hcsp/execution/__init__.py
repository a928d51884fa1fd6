"""Interleaved planning and execution (thesis ch. 6): traversal policies and the executor."""

from hcsp.execution.executor import (
    Conservative,
    Executor,
    Greedy,
    MinExpectedTraversals,
    Move,
    TraversalPolicy,
)

__all__ = ["Conservative", "Executor", "Greedy", "MinExpectedTraversals", "Move",
           "TraversalPolicy"]
