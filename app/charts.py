"""uPlot charts of a planning session's history.

Two charts, fed from :attr:`hcsp_app.session.PlanningSession.history` (one point per
iteration):

* **Tree growth**: nodes and failed edges vs iteration;
* **Root success**: the policy's estimate that the root leads to a solution
  (MCTS's posterior mean μ of the root, thesis eq. 5.3) vs iteration. Other
  policies keep no such estimate: the chart is hidden and a note says "n/a".

Charts redraw at most every ``min_interval_s`` and send at most
``max_points`` points (evenly spaced iterations, the newest always kept), so a
100,000-iteration history costs the page no more than a short one.
"""

from __future__ import annotations

import time
from collections.abc import Sequence

import numpy as np
import viser

from hcsp_app.session_settings import HistoryPoint


def downsample(n: int, max_points: int) -> np.ndarray:
    """Indices of at most ``max_points`` evenly spaced items of ``n`` (first and last kept)."""
    if n <= max_points:
        return np.arange(n)
    return np.unique(np.linspace(0, n - 1, max_points).round().astype(np.int64))


class _HistoryArrays:
    """Numpy columns of a growing history list, converted incrementally."""

    def __init__(self) -> None:
        self._source: list[HistoryPoint] | None = None
        self.data = np.zeros((0, 4))

    def sync(self, history: Sequence[HistoryPoint], n: int) -> None:
        if history is not self._source or n < len(self.data):
            self._source, self.data = history, np.zeros((0, 4))  # type: ignore[assignment]
        start = len(self.data)
        if n > start:
            fresh = np.array(
                [(h.iteration, h.nodes, h.failed, h.root_success) for h in history[start:n]],
                dtype=float,
            ).reshape(-1, 4)
            self.data = np.vstack([self.data, fresh])


class Charts:
    """The history charts in the GUI (created in the current GUI container).

    Args:
        gui: where to add them (``server.gui``).

    Keyword Args:
        max_points: most points sent per series.
        min_interval_s: least time between redraws (seconds).
    """

    def __init__(
        self, gui: viser.GuiApi, *, max_points: int = 400, min_interval_s: float = 0.4
    ) -> None:
        self.max_points = max_points
        self.min_interval_s = min_interval_s
        self._arrays = _HistoryArrays()
        self._last_draw = -np.inf
        self._drawn: tuple | None = None
        #: True when the history changed since the last redraw (it was too soon).
        self.pending = False
        empty = (np.zeros(1), np.zeros(1), np.zeros(1))
        self.growth = gui.add_uplot(
            empty,
            (
                {"label": "iteration"},
                {"label": "nodes", "stroke": "#404040", "width": 1.5},
                {"label": "failed edges", "stroke": "#dc2828", "width": 1.5},
            ),
            title="Tree growth",
            scales={"x": {"time": False}},
            aspect=1.6,
        )
        self.success = gui.add_uplot(
            (np.zeros(1), np.full(1, 0.5)),
            (
                {"label": "iteration"},
                {"label": "root μ", "stroke": "#1e6eff", "width": 1.5},
            ),
            title="Root success probability (MCTS μ)",
            scales={"x": {"time": False}, "y": {"auto": False, "range": (0.0, 1.0)}},
            aspect=1.6,
        )
        self.note = gui.add_markdown("")

    def update(
        self,
        history: Sequence[HistoryPoint],
        *,
        length: int | None = None,
        strategy: str = "",
        force: bool = False,
    ) -> bool:
        """Redraw from the first ``length`` points of ``history`` if due; True when sent.

        Read ``history`` and its length under the session lock; the points
        themselves are immutable, so the conversion can run outside it.
        """
        n = len(history) if length is None else length
        key = (id(history), n, strategy)
        if key == self._drawn:
            self.pending = False
            return False
        now = time.monotonic()
        if not force and now - self._last_draw < self.min_interval_s:
            self.pending = True  # draw it on a later call
            return False
        self._arrays.sync(history, n)
        data = self._arrays.data
        idx = downsample(len(data), self.max_points)
        cols = data[idx] if len(data) else np.zeros((1, 4))
        it = cols[:, 0]
        self.growth.data = (it, cols[:, 1], cols[:, 2])
        mu = cols[:, 3]
        has_mu = bool(len(data)) and bool(np.isfinite(mu).any())
        if has_mu or strategy == "mcts":
            self.success.data = (it, np.nan_to_num(mu, nan=0.5))
            self.success.visible = True
            root = f"{mu[-1]:.3f}" if np.isfinite(mu[-1]) else "n/a"
            self.note.content = f"Root success probability (MCTS μ of the root): {root}"
        else:
            self.success.visible = False
            self.note.content = (
                f"Root success probability: n/a ({strategy or 'this policy'} keeps no "
                "estimate; choose mcts)"
            )
        self._last_draw, self._drawn, self.pending = now, key, False
        return True
