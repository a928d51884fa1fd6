"""Speculating that a long expansion fails: the sequential search goes on without it.

Most of table clearing's expansions that run long fail (an RRT-Connect run
that spends its whole collision-check budget, IK whose restarts all collide:
of the traced expansions over 0.5 s, three in four failed; over 1 s, all).
The policy's next choice after a failure does not depend on *why* the edge
failed or where it was headed — no policy reads a failed node's state,
reason or planning time — so while such an expansion is still running the
driver can commit it as a failure with no sample, let the policy choose the
next node on that tree, and send that expansion to an idle worker.

* If the outcome is a failure, the speculation was right: the placeholder
  node gets the outcome's state, reason and planning time
  (:meth:`~hcsp.core.search.Planner.settle_failure`), and everything grown
  since is exactly what the sequential planner grows.
* If it succeeded, the tree and the policy are rewound to where they were
  (:meth:`~hcsp.core.search.Planner.rewind`), the speculative expansion still
  running is discarded, and the success is committed as usual.

Either way the tree is the sequential planner's, node for node. Events of the
speculative iterations are held back and emitted only when they are
confirmed, in order, so observers never see a node that is later taken back.
A speculation is never nested: while one runs, the speculative search's own
long expansions wait to be speculated on until the first is settled.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field

from hcsp.core.action import PlanResult, Sample
from hcsp.core.events import Event, Observer
from hcsp.core.search import Expansion, Planner, PlannerMark
from hcsp.parallel.driver import commit_timed

DEFAULT_SPECULATE_AFTER_S = 0.15
"""How long (s) an expansion runs before the driver speculates that it fails."""

SPECULATIVE_REASON = "speculation: the outcome has not come back yet"

Flight = tuple[int, Expansion, float]
"""An expansion in flight: its ticket, the expansion and when it was sent (perf_counter, s)."""


def check_speculate_after(value: float | None, *, what: str = "speculate_after_s") -> float | None:
    """``value`` (s, ≥ 0, or None: never speculate); raises ValueError naming ``what``."""
    if value is None:
        return None
    value = float(value)
    if not math.isfinite(value) or value < 0:
        raise ValueError(f"{what} must be a number of seconds >= 0 (or off), got {value:g}")
    return value


def parse_speculate_after(text: str, *, what: str = "--speculate-after") -> float | None:
    """A ``--speculate-after`` value: seconds (>= 0) or ``off`` (None)."""
    if text.strip().lower() == "off":
        return None
    try:
        value = float(text)
    except ValueError:
        raise ValueError(f"{what} takes seconds >= 0 or off, got {text!r}") from None
    return check_speculate_after(value, what=what)


@dataclass(eq=False)
class Speculation:
    """The search continued as if expansion ``node_id``'s edge failed.

    Attributes:
        mark: the planner before the placeholder failure was committed.
        node_id: the placeholder failed node.
        observers: the planner's observers, held back while events are buffered.
        events: the speculative iterations' events, in order.
        flight: the speculative expansion in flight (None between two).
        shortenings: ``(expansion, node id, shortening)`` of speculative edges whose
            shortening waits for the speculation to be confirmed.
        folded: speculative expansions folded into the tree.
        lost: of those, expansions lost with their worker.
        stopped: the speculative search proposes nothing more (solved, budget or
            nothing expandable); the driver decides again once it is confirmed.
    """

    mark: PlannerMark
    node_id: int
    observers: list[Observer]
    events: list[Event]
    flight: Flight | None = None
    shortenings: list[tuple[Expansion, int, object]] = field(default_factory=list)
    folded: int = 0
    lost: int = 0
    stopped: bool = False

    @classmethod
    def begin(cls, planner: Planner, expansion: Expansion,
              last_fold: float) -> tuple[Speculation, float]:
        """Commit ``expansion`` (in flight) as a failure with no sample, holding back
        the planner's events from now on; returns the speculation and the fold's time."""
        mark = planner.mark()
        observers, events = planner.observers, []
        planner.observers = [events.append]
        node, last_fold = commit_timed(planner, expansion, Sample(None, SPECULATIVE_REASON),
                                       PlanResult(False, reason=SPECULATIVE_REASON), 0.0,
                                       last_fold)
        return cls(mark, node.id, observers, events), last_fold

    def confirm(self, planner: Planner, sample: Sample, result: PlanResult,
                plan_time_s: float) -> None:
        """The expansion failed (``result``): settle its node and emit the held events."""
        planner.settle_failure(self.node_id, sample, result, plan_time_s)
        planner.observers = self.observers
        for event in self.events:
            planner.emit(event)

    def refute(self, planner: Planner, *, keep: Callable[[Event], bool]) -> None:
        """The expansion succeeded: rewind the planner and emit only the held events
        ``keep`` accepts (those about nodes older than the speculation)."""
        planner.rewind(self.mark)
        planner.observers = self.observers
        for event in self.events:
            if keep(event):
                planner.emit(event)
