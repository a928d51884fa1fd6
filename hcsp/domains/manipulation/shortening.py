"""Shortening a found path on its own seed, so that it can be done later or elsewhere.

:func:`~hcsp.domains.manipulation.motion.plan_motion` shortens every path it finds
(OMPL's ``reduceVertices`` / ``partialShortcutPath`` / ``collapseCloseVertices``,
:func:`~hcsp.domains.manipulation.ompl_backend.simplify`). On table clearing that is
a quarter to two fifths of the search's time (``hcsp bench parallel-chain``), yet it
decides neither whether the edge succeeds nor where it ends: the edge ends at
the goal configuration either way, and if the shortened path fails the
re-check the unshortened one is used. So the shortening is a function of plain
data — the planner's waypoints, a seed derived from the plan's seed, the
checking settings — and the validity function (:class:`PendingShortening`,
:func:`shorten_checked`): run inline or after the fact, in this process or a
worker that rebuilt the same validity function, it gives the same rows.

Angles and units are the joint space's (rad or m); shapes ``(k, dof)``.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from hcsp.domains.manipulation.motion_paths import densify_checked, first_invalid, unwrap

if TYPE_CHECKING:
    from hcsp.domains.manipulation.motion import JointSpace

_SEED_MIX = 0x9E3779B1  # odd: the derived seeds of distinct plan seeds differ


def shortening_seed(plan_seed: int) -> int:
    """The OMPL seed a plan's shortening uses (derived from the plan's own seed)."""
    return (int(plan_seed) * _SEED_MIX + 0x5BD1E995) % (2**31 - 1)


@dataclass(frozen=True, eq=False)
class PendingShortening:
    """A found path, not yet shortened (plain data: picklable, no OMPL object).

    Attributes:
        waypoints: the planner's waypoints ``(k, dof)``, ``k >= 2``; the first
            and last are the plan's start and goal exactly (se2: the goal's
            theta as given, the path is unwrapped after shortening).
        seed: the shortening's OMPL seed (:func:`shortening_seed`).
        resolution: edge-checking resolution (rad or m), as planned.
        max_step: output densification (rad or m per row), as planned.
        time_budget_s: the shortening's time budget (s; looked at between
            rounds only, so it decides nothing unless it runs out).
    """

    waypoints: np.ndarray
    seed: int
    resolution: float
    max_step: float
    time_budget_s: float


def shorten_checked(
    space: JointSpace,
    pending: PendingShortening,
    reason_of: Callable[[np.ndarray], str | None],
    ompl_valid: Callable[[np.ndarray], bool],
) -> tuple[np.ndarray | None, str, float]:
    """Shorten ``pending``'s path and re-check it as :func:`plan_motion` guarantees.

    ``ompl_valid(q) -> bool`` is what OMPL's shortcuts call; ``reason_of(q)``
    re-checks the densified result. Returns ``(rows, "", t)`` with the output
    rows ``(r, dof)`` (read-only) when the shortened path passes, else
    ``(None, reason, t)``; ``t`` is OMPL's shortening wall time (s).
    """
    from hcsp.domains.manipulation import ompl_backend as backend

    ends = pending.waypoints[[0, -1]]
    short, t_short = backend.shorten(
        seed=pending.seed,
        q_path=pending.waypoints,
        time_budget_s=pending.time_budget_s,
        kind=space.kind,
        lower=space.lower,
        upper=space.upper,
        is_valid=ompl_valid,
        resolution=pending.resolution,
    )
    short[0], short[-1] = ends[0], ends[1]
    rows, to_check = densify_checked(
        space, unwrap(space, short), resolution=pending.resolution, max_step=pending.max_step
    )
    reason = first_invalid(to_check, reason_of)
    if reason:
        return None, reason, t_short
    rows.setflags(write=False)
    return rows, "", t_short


@dataclass(frozen=True, eq=False)
class ShortenResult:
    """What :func:`shorten_pending` found.

    ``path``: the shortened rows ``(r, dof)``, or None when the shortened path
    failed the re-check (``reason``) and the unshortened path stands.
    ``shorten_time_s``: OMPL's shortening (s); ``total_time_s``: with the
    re-check (s); ``checks``: validity calls.
    """

    path: np.ndarray | None
    reason: str
    shorten_time_s: float
    total_time_s: float
    checks: int


def shorten_pending(
    space: JointSpace,
    pending: PendingShortening,
    invalid_reason: Callable[[np.ndarray], str | None],
    *,
    constraint: Callable[[np.ndarray], float] | None = None,
    constraint_tol: float = 1e-3,
) -> ShortenResult:
    """Finish a deferred shortening (``plan_motion(..., defer_shortening=True).pending``).

    ``invalid_reason`` and ``constraint`` must be the plan's (the same function
    of ``q``, e.g. rebuilt in another process from the same state). The path
    is exactly the one :func:`~hcsp.domains.manipulation.motion.plan_motion` returns
    for the same plan without deferral: the shortened rows, or (``path`` None)
    the unshortened ones. Exceptions of ``invalid_reason`` propagate.
    """
    from hcsp.domains.manipulation import ompl_backend as backend
    from hcsp.domains.manipulation.motion_checks import Checks, released

    budget = backend.Budget(deadline=math.inf, max_checks=None)
    checks = Checks(invalid_reason, constraint, constraint_tol, budget)
    t0 = time.perf_counter()
    rows, reason, t_short = shorten_checked(space, pending, checks.reason_of, checks.ompl_valid)
    if budget.error is not None:
        raise released(budget.error)
    why = f"shortened path failed the re-check: {reason}" if rows is None else ""
    return ShortenResult(rows, why, t_short, time.perf_counter() - t0, budget.checks)
