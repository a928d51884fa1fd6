"""Validity checking as :func:`~hcsp.domains.manipulation.motion.plan_motion` does it.

The user's validity function (see :mod:`hcsp.domains.manipulation.motion`'s contract)
wrapped for our re-checks and for OMPL's callbacks, and the clean-up of an
exception raised inside such a callback.
"""

from __future__ import annotations

import time
from collections.abc import Callable

import numpy as np

ValidityFn = Callable[[np.ndarray], "str | None"]
ConstraintFn = Callable[[np.ndarray], float]
FreeFilter = Callable[[np.ndarray], np.ndarray]
"""``free(q)``: ``(k, dof)`` configurations -> ``(k,)`` bool, True only where the
validity function certainly returns None (a conservative broad phase)."""


class Checks:
    """The user's validity function wrapped for us and for OMPL, counting calls.

    ``reason_of(q)``: None or a one-line reason (constraint included);
    ``ompl_valid(q)``: a bool for OMPL callbacks, which must not raise: an
    exception is kept in ``budget.error`` (re-raised once OMPL returned) and
    every later call answers False.

    Answers are remembered by the configuration's exact bytes (the validity
    function is a deterministic function of ``q``): the re-check of a path
    tests the very points OMPL's motion validator tested on its edges
    (``a + (b - a) * j / n``, start to goal), so re-checking the planner's
    own path costs lookups, not collision checks. Every call still counts in
    ``budget.checks`` (the deterministic planning budget is unchanged);
    ``calls`` counts the validity function's real calls.

    ``free_filter`` (optional, ignored with a constraint): a conservative
    batch test used by :meth:`states_valid`; ``filtered`` counts the
    configurations it answered, ``filter_seconds`` the time (s) inside it.
    """

    def __init__(self, invalid_reason: ValidityFn, constraint: ConstraintFn | None,
                 constraint_tol: float, budget: object, *,
                 free_filter: FreeFilter | None = None) -> None:
        self.invalid_reason, self.constraint, self.tol = invalid_reason, constraint, constraint_tol
        self.budget = budget
        self.calls = 0
        self.filtered = 0
        self.filter_seconds = 0.0
        self.free_filter = free_filter if constraint is None else None
        self._known: dict[bytes, str | None] = {}

    def reason_of(self, q: np.ndarray) -> str | None:
        self.budget.checks += 1  # type: ignore[attr-defined]
        key = np.ascontiguousarray(q, dtype=np.float64).tobytes()
        if key in self._known:
            return self._known[key]
        reason = self._reason(q)
        self._known[key] = reason
        return reason

    def _reason(self, q: np.ndarray) -> str | None:
        self.calls += 1
        reason = self.invalid_reason(q)
        if reason is not None and not (isinstance(reason, str) and reason):
            raise ValueError(f"validity function must return None or a non-empty str: {reason!r}")
        if reason is None and self.constraint is not None:
            d = float(self.constraint(q))
            if not d <= self.tol:
                reason = f"constraint violated (distance {d:.3g} > {self.tol:g})"
        return reason

    def ompl_valid(self, q: np.ndarray) -> bool:
        budget = self.budget
        if budget.error is not None:  # type: ignore[attr-defined]
            return False
        try:
            return self.reason_of(q) is None
        except BaseException as exc:  # incl. KeyboardInterrupt: re-raised once OMPL returned
            budget.error = exc  # type: ignore[attr-defined]
            return False


def states_valid(checks: Checks, states: np.ndarray, *, min_batch: int = 4) -> bool:
    """Are all ``states`` ``(k, dof)`` valid, checked one by one in order up to the first
    invalid one? Answers and ``budget.checks`` as ``k`` calls of ``checks.ompl_valid``
    stopping at the first False would give them: states the free filter clears count
    as valid checks without calling the validity function.
    """
    budget = checks.budget
    if budget.error is not None:  # type: ignore[attr-defined]
        return False
    try:
        k = len(states)
        filt = checks.free_filter
        if filt is not None and k >= min_batch:
            t0 = time.perf_counter()
            free = filt(states)
            checks.filter_seconds += time.perf_counter() - t0
            unsure = np.flatnonzero(~free)
            checks.filtered += k - len(unsure)
            known = checks._known  # cleared states are valid: the path's re-check looks them up
            for q in states[free]:
                known[q.tobytes()] = None
        else:
            unsure = range(k)
        done = 0
        for i in unsure:
            budget.checks += int(i) - done  # type: ignore[attr-defined]
            done = int(i) + 1
            if checks.reason_of(states[i]) is not None:
                return False
        budget.checks += k - done  # type: ignore[attr-defined]
        return True
    except BaseException as exc:  # incl. KeyboardInterrupt: re-raised once OMPL returned
        budget.error = exc  # type: ignore[attr-defined]
        return False


def released(exc: BaseException) -> BaseException:
    """``exc`` after clearing the locals of the finished frames between OMPL and the user's code.

    The exception was caught in our validity wrapper, called back from inside
    OMPL; its traceback's frames reach (via ``f_back``) our frames holding OMPL
    objects, and the wrapper's closure closes a reference cycle. If that cycle
    is kept (e.g. by a test framework holding the exception), the garbage
    collector later frees those OMPL objects in arbitrary order, which crashed
    the next plan (segfault) or gave it wrong state values. Clearing stops at
    the first frame still running (this call); the user's own frames are kept.
    """
    tb = exc.__traceback__
    frame = tb.tb_frame.f_back if tb is not None else None
    while frame is not None:
        try:
            frame.clear()
        except RuntimeError:  # still executing
            break
        frame = frame.f_back
    return exc
