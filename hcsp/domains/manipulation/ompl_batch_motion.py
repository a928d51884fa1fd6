"""A motion validator that hands OMPL's edge states to Python in one batch (private to motion).

OMPL's ``DiscreteMotionValidator::checkMotion(s1, s2)`` checks ``s2`` first,
then the ``n - 1`` inner states ``interpolate(s1, s2, j / n)``,
``n = validSegmentCount(s1, s2)``, in bisection order (a queue of index
ranges ``(lo, hi)``, starting with ``(1, n - 1)``; check ``mid = (lo + hi) // 2``,
then queue ``(lo, mid - 1)`` and ``(mid + 1, hi)``), stopping at the first
invalid state. :class:`BatchMotionValidator` computes the same states with
the same floating-point operations (real spaces: ``a + (b - a) * t`` with
``t = j / n``; SE(2): x and y the same, the angle the short way round as
``SO2StateSpace::interpolate`` does) and calls ``check_states(states)`` once
with all of them in that order; ``check_states`` must answer as if checking
them one by one in order and stop at the first invalid one
(:meth:`~hcsp.domains.manipulation.motion_checks.Checks.states_valid`).

Only for planners that call the two-state ``checkMotion`` (the bindings'
trampoline cannot fill ``lastValid``, which the KPIECE planners read): see
:data:`BATCH_PLANNERS`. Not for constrained (projected) spaces.
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np
import ompl.base as ob

#: OMPL planners (class names) known to call only ``checkMotion(s1, s2)``.
BATCH_PLANNERS = frozenset({"RRTConnect", "RRT", "PRM", "PRMstar", "RRTstar", "LazyRRT"})

_ORDERS: dict[int, np.ndarray] = {}


def bisection_order(n: int) -> np.ndarray:
    """Indices ``j`` in ``1 .. n-1`` in ``DiscreteMotionValidator``'s checking order."""
    hit = _ORDERS.get(n)
    if hit is not None:
        return hit
    out: list[int] = []
    queue = [(1, n - 1)] if n >= 2 else []
    head = 0
    while head < len(queue):
        lo, hi = queue[head]
        head += 1
        mid = (lo + hi) // 2
        out.append(mid)
        if lo < mid:
            queue.append((lo, mid - 1))
        if hi > mid:
            queue.append((mid + 1, hi))
    arr = np.array(out, dtype=np.int64)
    if len(_ORDERS) < 4096:
        _ORDERS[n] = arr
    return arr


def so2_interpolate(a: float, b: float, t: np.ndarray) -> np.ndarray:
    """``SO2StateSpace::interpolate(a, b, t)`` for angles in ``[-pi, pi)`` (rad), elementwise."""
    diff = b - a
    if abs(diff) <= math.pi:
        return a + diff * t
    diff = 2.0 * math.pi - diff if diff > 0.0 else -2.0 * math.pi - diff
    v = a - diff * t
    v = np.where(v > math.pi, v - 2.0 * math.pi, v)
    return np.where(v < -math.pi, v + 2.0 * math.pi, v)


class BatchMotionValidator(ob.MotionValidator):
    """``checkMotion(s1, s2)`` as OMPL's discrete validator, its states checked in one call.

    Args:
        si: the space information it validates for (not kept).
        space: that space (for ``validSegmentCount``).
        kind: "real" or "se2".
        dof: dimension.
        check_states: ``(k, dof)`` states in checking order -> all valid?
    """

    def __init__(self, si: ob.SpaceInformation, space: ob.StateSpace, kind: str, dof: int,
                 check_states: Callable[[np.ndarray], bool]) -> None:
        super().__init__(si)
        self._count = space.validSegmentCount
        self._se2 = kind == "se2"
        self._dof = dof
        self._check = check_states

    def _read(self, s: ob.State) -> np.ndarray:
        if self._se2:
            return np.array((s.getX(), s.getY(), s.getYaw()))
        return np.array(s[0 : self._dof])

    def checkMotion(self, s1: ob.State, s2: ob.State) -> bool:
        a, b = self._read(s1), self._read(s2)
        n = int(self._count(s1, s2))
        j = bisection_order(n)
        t = j / float(n)
        states = np.empty((len(j) + 1, len(a)))
        states[0] = b
        if self._se2:
            states[1:, :2] = a[:2] + (b[:2] - a[:2]) * t[:, None]
            states[1:, 2] = so2_interpolate(float(a[2]), float(b[2]), t)
        else:
            states[1:] = a + (b - a) * t[:, None]
        return bool(self._check(states))
