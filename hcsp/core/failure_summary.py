"""Why does it fail: the tree's attempts, failures and their reasons, action by action.

Every node but the root is one attempt of the primitive its ``action_path``
names. :func:`failure_summary` groups the attempts by that path and, within an
action, its failures by *reason pattern*: the reason with its measurements
(every number standing on its own, e.g. ``78.5 mm``, ``8 restarts``,
``wall 1``) replaced by ``#``, and names that merely contain digits
(``panda_link3``, ``table_2``) kept. So "IK solutions in 8 restarts all invalid,
e.g. panda_link3 collides with table_2 (penetration 78.5 mm)" and the same with
64.0 mm are one group, and a collision with ``glass_1`` another.

The policy's estimate for an action (``estimate``) is the mean posterior success
μ of its attempts (a failed attempt counts 0; a reached node its subtree's μ):
the chance, as the policy sees it now, that trying the action once leads to a
solution. Policies without values (the baselines) give none.

Pure: the tree, optionally μ by node id; no backends.
"""

from __future__ import annotations

import re
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from hcsp.core.tree import EdgeStatus, Node, TrajectoryTree

#: a number standing on its own (not part of a name such as ``panda_link3``)
_NUMBER = re.compile(r"(?<![\w.])[-+]?\d+(?:\.\d+)?(?:e[-+]?\d+)?(?![\w])")


def reason_pattern(reason: str) -> str:
    """``reason`` with every free-standing number replaced by ``#`` (see the module doc)."""
    return _NUMBER.sub("#", reason)


@dataclass(frozen=True)
class ReasonGroup:
    """Failures of one action that share a reason pattern.

    Attributes:
        pattern: the reason with its numbers as ``#``.
        example: the first such failure's full reason.
        node_ids: the failed nodes, in creation order.
    """

    pattern: str
    example: str
    node_ids: tuple[int, ...]

    @property
    def count(self) -> int:
        return len(self.node_ids)


@dataclass(frozen=True)
class ActionSummary:
    """One action of the hierarchy (a primitive, by its path from the root).

    Attributes:
        action_path: the names from the hierarchy's root to the primitive.
        node_ids: every attempt (node) of it, in creation order.
        failed_ids: the failed ones.
        reasons: the failures grouped by reason pattern, largest group first.
        planning_time_s: time spent generating and planning its edges (s).
        estimate: the policy's mean success μ over the attempts (None: no values).
    """

    action_path: tuple[str, ...]
    node_ids: tuple[int, ...]
    failed_ids: tuple[int, ...]
    reasons: tuple[ReasonGroup, ...]
    planning_time_s: float
    estimate: float | None

    @property
    def attempts(self) -> int:
        return len(self.node_ids)

    @property
    def failures(self) -> int:
        return len(self.failed_ids)

    @property
    def name(self) -> str:
        """The path joined with ``/``."""
        return "/".join(self.action_path)

    def to_json(self) -> dict[str, Any]:
        return {
            "action_path": list(self.action_path),
            "attempts": self.attempts,
            "node_ids": list(self.node_ids),
            "failures": self.failures,
            "planning_time_s": self.planning_time_s,
            "estimate": self.estimate,
            "reasons": [{"pattern": g.pattern, "count": g.count, "example": g.example,
                         "node_ids": list(g.node_ids)} for g in self.reasons],
        }


@dataclass(frozen=True)
class FailureSummary:
    """Every action that was attempted, those with the most failures first."""

    actions: tuple[ActionSummary, ...]

    @property
    def failures(self) -> int:
        return sum(a.failures for a in self.actions)

    def with_failures(self) -> tuple[ActionSummary, ...]:
        """The actions that failed at least once."""
        return tuple(a for a in self.actions if a.failures)

    def to_json(self) -> list[dict[str, Any]]:
        return [a.to_json() for a in self.actions]

    @classmethod
    def from_json(cls, data: Sequence[dict[str, Any]]) -> FailureSummary:
        """Inverse of :meth:`to_json`."""
        actions = []
        for a in data:
            reasons = tuple(ReasonGroup(g["pattern"], g["example"], tuple(g["node_ids"]))
                            for g in a["reasons"])
            failed = tuple(i for g in reasons for i in g.node_ids)
            actions.append(ActionSummary(
                action_path=tuple(a["action_path"]), node_ids=tuple(a["node_ids"]),
                failed_ids=tuple(sorted(failed)), reasons=reasons,
                planning_time_s=float(a["planning_time_s"]), estimate=a["estimate"]))
        return cls(tuple(actions))

    def lines(self, *, reasons_per_action: int = 3) -> list[str]:
        """A text table for a terminal: one line per action that failed, its top reason
        patterns indented below it."""
        attempts = sum(a.attempts for a in self.actions)
        failing = self.with_failures()
        if not failing:
            return [f"failures    none in {attempts} attempts"]
        out = [f"failures    {self.failures} of {attempts} attempts, in {len(failing)} of "
               f"{len(self.actions)} actions (tried, failed, time, policy's estimate):"]
        width = max(len(a.name) for a in failing)
        for a in failing:
            estimate = "—" if a.estimate is None else f"{a.estimate:.2f}"
            out.append(f"  {a.name:<{width}}  {a.attempts:>5} tried  {a.failures:>5} failed  "
                       f"{a.planning_time_s:8.3f} s  est {estimate}")
            for g in a.reasons[:reasons_per_action]:
                out.append(f"      {g.count:>5} × {g.pattern}")
            if len(a.reasons) > reasons_per_action:
                rest = sum(g.count for g in a.reasons[reasons_per_action:])
                out.append(f"      {rest:>5} × ({len(a.reasons) - reasons_per_action} "
                           f"other reasons)")
        return out

    def markdown(self) -> str:
        """A markdown table (the workbench and the recording show it)."""
        if not self.actions:
            return "No attempts yet."
        rows = ["| action | tried | failed | time (s) | estimate | top reasons |",
                "|---|---:|---:|---:|---:|---|"]
        for a in self.actions:
            estimate = "—" if a.estimate is None else f"{a.estimate:.2f}"
            top = "; ".join(f"{g.count}× {_cell(g.pattern)}" for g in a.reasons[:3]) or "—"
            rows.append(f"| {_cell(a.name)} | {a.attempts} | {a.failures} | "
                        f"{a.planning_time_s:.3f} | {estimate} | {top} |")
        return "\n".join(rows)


def _cell(text: str) -> str:
    """Text safe inside a markdown table cell."""
    return text.replace("|", "\\|").replace("\n", " ")


def failure_summary(tree: TrajectoryTree | Sequence[Node],
                    mu: np.ndarray | None = None) -> FailureSummary:
    """The summary of ``tree`` (or its nodes); ``mu``: the policy's posterior mean
    success by node id (e.g. the first array of ``Policy.value_arrays()``), or None."""
    nodes = tree.nodes if isinstance(tree, TrajectoryTree) else list(tree)
    by_action: dict[tuple[str, ...], list[Node]] = {}
    for node in nodes:
        if node.parent is not None:
            by_action.setdefault(tuple(node.action_path), []).append(node)
    values = None if mu is None else np.asarray(mu, dtype=float)
    actions = []
    for path, attempts in by_action.items():
        failed_mask = np.array([n.status is EdgeStatus.FAILED for n in attempts], dtype=bool)
        failed = [n for n, f in zip(attempts, failed_mask.tolist(), strict=True) if f]
        groups: dict[str, list[Node]] = {}
        for node in failed:
            groups.setdefault(reason_pattern(node.reason), []).append(node)
        reasons = sorted(
            (ReasonGroup(p, g[0].reason, tuple([n.id for n in g])) for p, g in groups.items()),
            key=lambda g: (-g.count, g.node_ids[0]))
        ids = np.array([n.id for n in attempts], dtype=np.int64)
        estimate = None
        if values is not None:  # a failed attempt counts 0; a node without a value, not
            known = ids < len(values)
            v = np.where(known, values[np.minimum(ids, max(len(values) - 1, 0))]
                         if len(values) else np.nan, np.nan)
            v[failed_mask] = 0.0
            finite = v[np.isfinite(v)]
            estimate = float(finite.mean()) if len(finite) else None
        actions.append(ActionSummary(
            action_path=path, node_ids=tuple(ids.tolist()),
            failed_ids=tuple([n.id for n in failed]), reasons=tuple(reasons),
            planning_time_s=float(sum([n.planning_time_s for n in attempts])),
            estimate=estimate))
    actions.sort(key=lambda a: (-a.failures, -a.attempts, a.action_path))
    return FailureSummary(tuple(actions))
