"""The workbench's **Failures** folder: why does it fail, action by action.

A markdown list (:func:`panel_markdown`: each action of the hierarchy that
failed, with its attempts, failures, planning time, the policy's estimate and
its top reason patterns of :mod:`hcsp.core.failure_summary`) and one button per
action that failed,
labelled ``<action>: <failed>/<tried> failed``, at most :data:`MAX_ROWS` of
them, most failures first. A button selects that action's failed nodes in the
tree (highlighted, the first one inspected): see
:meth:`hcsp_app.workbench.Workbench.select_nodes`.

The summary is computed from a copy of the tree's node list and the policy's
μ taken under the session lock (:meth:`FailurePanel.take`) and built outside
it (:meth:`FailurePanel.draw`), at most every ``every_s(n)`` seconds.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Any

import numpy as np
import viser

from hcsp.core.failure_summary import ActionSummary, FailureSummary, failure_summary

MAX_ROWS = 12
"""Most action buttons shown (the list above them names every failing action)."""


def panel_markdown(summary: FailureSummary, *, reasons_per_action: int = 3) -> str:
    """The summary for a narrow panel: each failing action in bold with its counts, time
    and the policy's estimate, its top reason patterns as a list; then how many actions
    never failed."""
    if not summary.actions:
        return "No attempts yet."
    failing = summary.with_failures()
    blocks = []
    for a in failing:
        estimate = "" if a.estimate is None else f" · estimate {a.estimate:.2f}"
        lines = [f"**{_escape(a.name)}** — {a.failures} of {a.attempts} failed · "
                 f"{a.planning_time_s:.2f} s{estimate}"]
        lines += [f"- {g.count}× {_escape(g.pattern)}" for g in a.reasons[:reasons_per_action]]
        if len(a.reasons) > reasons_per_action:
            lines.append(f"- {sum(g.count for g in a.reasons[reasons_per_action:])}× other "
                         "reasons")
        blocks.append("\n".join(lines))
    quiet = len(summary.actions) - len(failing)
    blocks.append(f"{quiet} other action{'s' if quiet != 1 else ''} tried, none failed."
                  if failing else f"No failures in {len(summary.actions)} actions tried.")
    return "\n\n".join(blocks)


def _escape(text: str) -> str:
    """Plain text inside markdown (``*``, ``_`` and ``#`` shown as typed)."""
    return text.replace("\\", "\\\\").replace("*", "\\*").replace("_", "\\_").replace(
        "#", "\\#")


def row_label(action: ActionSummary) -> str:
    """A button's text: the action's last two names and its counts."""
    return f"{'/'.join(action.action_path[-2:])}: {action.failures}/{action.attempts} failed"


class FailurePanel:
    """The Failures folder.

    Args:
        gui: where to add it (``server.gui``, inside a tab).
        on_select: called with an action's failed node ids when its button is clicked.
    """

    def __init__(self, gui: viser.GuiApi, on_select: Callable[[Sequence[int]], None]) -> None:
        self.gui = gui
        self.on_select = on_select
        self.summary = FailureSummary(())
        with gui.add_folder("Failures", expand_by_default=True) as folder:
            self.folder = folder
            self.table = gui.add_markdown("No attempts yet.")
        self.buttons: list[Any] = []
        self.ids: list[tuple[int, ...]] = []
        self._pending: tuple[list[Any], np.ndarray | None] | None = None

    @staticmethod
    def every_s(n_nodes: int) -> float:
        """Seconds between summaries of an ``n_nodes`` tree while planning (≥ 0.5 s; a
        summary costs ~1.5 µs per node, so this keeps it under a tenth of a second)."""
        return max(0.5, n_nodes * 20e-6)

    def take(self, tree: Any, policy: Any) -> None:
        """Copy what a summary needs (call under the session lock)."""
        values = policy.value_arrays()
        self._pending = (list(tree.nodes), None if values is None else values[0])

    def draw(self) -> None:
        """Build the summary taken last and show it (outside the lock)."""
        if self._pending is None:
            return
        nodes, mu = self._pending
        self._pending = None
        self.show(failure_summary(nodes, mu))

    def show(self, summary: FailureSummary) -> None:
        """Show ``summary``: the table, and a button per failing action."""
        self.summary = summary
        self.table.content = panel_markdown(summary)
        rows = summary.with_failures()[:MAX_ROWS]
        self.ids = [a.failed_ids for a in rows]
        labels = [row_label(a) for a in rows]
        if len(self.buttons) == len(rows):  # relabel in place (no flicker while planning)
            for handle, label in zip(self.buttons, labels, strict=True):
                if handle.label != label:
                    handle.label = label
            return
        for handle in self.buttons:
            handle.remove()
        self.buttons = []
        with self.folder:
            for k, label in enumerate(labels):
                handle = self.gui.add_button(label, hint="Select these failed nodes in the tree")
                handle.on_click(lambda _, k=k: self.on_select(self.ids[k]))
                self.buttons.append(handle)
