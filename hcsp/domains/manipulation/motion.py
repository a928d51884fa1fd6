"""Joint-space motion planning with OMPL behind a plain validity function.

Like caelan/motion-planners, this knows nothing of pybullet: the caller hands
:func:`plan_motion` a :class:`JointSpace` and a validity function.

**Validity-function contract** (:data:`ValidityFn`): ``invalid_reason(q)`` gets
a configuration ``q``, a float array of shape ``(dof,)`` in the space's units
(rad or m; se2 is ``(x, y, theta)``) that it must not keep or modify, and
returns ``None`` when ``q`` is valid, else a non-empty one-line reason (e.g.
``"link7 hits table"``). Anything else is a programming error (ValueError).
It must be a deterministic function of ``q``; for se2 it must treat theta as
an angle (OMPL passes thetas wrapped to ``[-pi, pi)``, the final re-check
passes the continuous ones). Exceptions it raises propagate out of
:func:`plan_motion`.

**Guarantees of a successful result** (re-checked by us with the validity
function after OMPL returns): along the path, configurations no more than
``resolution`` apart in every joint are all valid (and satisfy the
constraint), and every row of ``path`` is one of them; no joint moves more
than ``max_step`` between consecutive rows; ``path[0] == q_start`` and
``path[-1] == q_goal`` exactly, except that for se2 the goal's theta may be
shifted by a multiple of 2*pi to keep theta continuous (``path[-1]`` is the
reached goal; thetas never jump by 2*pi between rows). Planning failures
never raise: ``ok`` is False with a one-line ``reason``.

**Resolution mapping**: OMPL checks an edge at ``n`` evenly spaced points
with ``n = ceil(d / L)``, ``d`` its own distance. Real spaces: Euclidean ``d``
and ``L = resolution`` (longest-valid-segment fraction ``resolution /
|upper - lower|``), so no joint moves more than ``resolution`` between checked
points. se2: OMPL takes the larger count of its R2 and SO2 components; we set
each component's fraction so both ``L`` equal ``resolution`` (m for xy, rad
for theta). The re-check tests exactly those points on the final path's
edges, and the output rows are chosen among them, so a path that grazes an
obstacle between OMPL's points is not turned into invalid rows.

**Planners** (:data:`PLANNERS`): the OMPL geometric planners that
``ompl.geometric`` exposes (OMPL 2.0.1 has no BiTRRT, EST, SBL, LazyPRM, ...).
Most stop at their first solution; the anytime optimizers (rrtstar,
informedrrtstar, sorrtstar, aorrtc, bitstar) use the whole budget; fmt/bfmt
sample a fixed 1000 states and may give up early. PRM and PRM* are driven
here (roadmap grown in check-count chunks, queried after each) because
OMPL's own ``PRM.solve`` answers from a timing-dependent thread.

**Determinism**: same inputs and seed => bitwise the same path (also across
processes) as long as no limit is reached: a planner stopped by
``time_limit_s`` (or simplification stopped by ``simplify_time_s``) gives a
timing-dependent result. ``max_checks`` is a deterministic budget; give it to
the anytime optimizers to make them reproducible. OMPL's seed generator is
process-global, so calls are serialized by a lock.

A constraint in ``"project"`` mode yields rows about ``resolution`` apart (the
manifold's geodesic states are all kept, the path bends between them).
"""

from __future__ import annotations

import math
import time
from collections.abc import Mapping
from dataclasses import dataclass
from types import MappingProxyType
from typing import TYPE_CHECKING, Literal

import numpy as np

from hcsp.domains.manipulation.motion_checks import (
    Checks,
    ConstraintFn,
    FreeFilter,
    ValidityFn,
    released,
    states_valid,
)
from hcsp.domains.manipulation.motion_paths import (
    densify_checked,
    first_invalid,
    interpolate,
    path_length,
    unwrap,
)
from hcsp.domains.manipulation.shortening import PendingShortening, shorten_checked, shortening_seed

if TYPE_CHECKING:
    PLANNERS: Mapping[str, str]

DEFAULT_PLANNER = "rrtconnect"
__all__ = [
    "DEFAULT_PLANNER",
    "PLANNERS",
    "ConstraintFn",
    "JointSpace",
    "MotionResult",
    "PendingShortening",
    "ValidityFn",
    "check_planner_name",
    "interpolate",
    "path_length",
    "plan_motion",
    "planner_table",
]


@dataclass(frozen=True, eq=False)
class JointSpace:
    """A group's configuration space (compares by identity).

    ``names``: joint names, e.g. ``("base_x", "base_y", "base_theta")``.
    ``lower`` / ``upper``: bounds, shape ``(dof,)``, rad or m, ``lower < upper``.
    ``kind="se2"``: ``(x, y, theta)`` with theta an unbounded angle (OMPL's
    ``SE2StateSpace``); the bounds apply to x and y, entry 2 is ignored.
    """

    names: tuple[str, ...]
    lower: np.ndarray
    upper: np.ndarray
    kind: Literal["real", "se2"] = "real"

    def __post_init__(self) -> None:
        names = tuple(self.names)
        lower = np.array(self.lower, dtype=float)
        upper = np.array(self.upper, dtype=float)
        dof = len(names)
        if self.kind not in ("real", "se2"):
            raise ValueError(f"JointSpace kind must be 'real' or 'se2', not {self.kind!r}")
        if dof == 0 or (self.kind == "se2" and dof != 3):
            raise ValueError(
                f"a {self.kind} JointSpace needs {'3' if self.kind == 'se2' else '>= 1'}"
                f" joint names, got {dof}"
            )
        if lower.shape != (dof,) or upper.shape != (dof,):
            raise ValueError(
                f"bounds must have shape ({dof},), got {lower.shape} and {upper.shape}"
            )
        bounded = slice(0, 2) if self.kind == "se2" else slice(None)
        if not (np.all(np.isfinite(lower[bounded])) and np.all(lower[bounded] < upper[bounded])):
            raise ValueError(f"bounds must be finite with lower < upper: {lower} / {upper}")
        lower.setflags(write=False)
        upper.setflags(write=False)
        object.__setattr__(self, "names", names)
        object.__setattr__(self, "lower", lower)
        object.__setattr__(self, "upper", upper)

    @property
    def dof(self) -> int:
        """Number of joints."""
        return len(self.names)

    def bounds_violation(self, q: np.ndarray) -> str | None:
        """None if ``q`` is within bounds (se2: x and y only), else which joint is out."""
        idx = range(2) if self.kind == "se2" else range(self.dof)
        for i in idx:
            if q[i] < self.lower[i]:
                return f"{self.names[i]} = {q[i]:.6g} below lower bound {self.lower[i]:.6g}"
            if q[i] > self.upper[i]:
                return f"{self.names[i]} = {q[i]:.6g} above upper bound {self.upper[i]:.6g}"
        return None


@dataclass(frozen=True, eq=False)
class MotionResult:
    """Outcome of :func:`plan_motion`.

    ``path``: ``(k, dof)`` with ``k >= 2`` (see the module's guarantees), None on
    failure. ``reason``: "" on success, else one line. ``planner``: OMPL class
    name. ``planning_time_s``: OMPL planning wall time (s, perf_counter).
    ``simplify_time_s``: simplification + densification + re-check (s).
    ``checks``: validity-function calls, start/goal and re-check included.
    ``shorten_time_s``: OMPL's shortening of the found path alone (s, part of
    ``simplify_time_s``): the work that neither decides whether the edge
    succeeds nor where it ends while the unshortened path passes the re-check.
    ``pending``: with ``defer_shortening``, the path still to shorten
    (:func:`~hcsp.domains.manipulation.shortening.shorten_pending`); ``path`` is then the
    unshortened one.
    """

    ok: bool
    path: np.ndarray | None
    reason: str
    planner: str
    planning_time_s: float
    simplify_time_s: float
    checks: int
    shorten_time_s: float = 0.0
    pending: PendingShortening | None = None


def planner_table() -> dict[str, str]:
    """Selectable planners: lower-case key -> OMPL class name (what ``ompl.geometric`` has)."""
    from hcsp.domains.manipulation.ompl_backend import PLANNER_CLASSES

    return dict(PLANNER_CLASSES)


def __getattr__(name: str) -> object:
    # PLANNERS is computed on first use so that importing this module does not load OMPL.
    if name == "PLANNERS":
        return MappingProxyType(planner_table())
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def check_planner_name(name: str) -> str:
    """The canonical (lower-case) key of planner ``name``, case-insensitive.

    Raises ValueError("unknown planner 'xyz' (known: ...)") otherwise.
    """
    table = planner_table()
    key = str(name).lower()
    if key not in table:
        raise ValueError(f"unknown planner {name!r} (known: {', '.join(sorted(table))})")
    return key


def _config(space: JointSpace, q: object, what: str) -> np.ndarray:
    arr = np.array(q, dtype=float)
    if arr.shape != (space.dof,) or not np.all(np.isfinite(arr)):
        raise ValueError(f"{what} must be {space.dof} finite numbers, got {q!r}")
    arr.setflags(write=False)
    return arr


def _check_args(
    planner: str,
    time_limit_s: float,
    resolution: float,
    max_step: float,
    simplify_time_s: float,
    constraint_tol: float,
    max_checks: int | None,
) -> str:
    key = check_planner_name(planner)
    for label, value in (
        ("time_limit_s", time_limit_s),
        ("resolution", resolution),
        ("max_step", max_step),
        ("constraint_tol", constraint_tol),
    ):
        if not value > 0:
            raise ValueError(f"{label} must be > 0, got {value}")
    if not simplify_time_s >= 0:
        raise ValueError(f"simplify_time_s must be >= 0, got {simplify_time_s}")
    if max_checks is not None and max_checks < 1:
        raise ValueError(f"max_checks must be >= 1 or None, got {max_checks}")
    return key


def plan_motion(
    space: JointSpace,
    q_start: np.ndarray,
    q_goal: np.ndarray,
    invalid_reason: ValidityFn,
    *,
    seed: int,
    planner: str = DEFAULT_PLANNER,
    time_limit_s: float = 5.0,
    resolution: float = 0.02,
    simplify: bool = True,
    simplify_time_s: float = 0.5,
    max_step: float = 0.05,
    constraint: ConstraintFn | None = None,
    constraint_tol: float = 1e-3,
    constraint_mode: Literal["reject", "project"] = "reject",
    max_checks: int | None = None,
    defer_shortening: bool = False,
    planner_range: float | None = None,
    free_filter: FreeFilter | None = None,
) -> MotionResult:
    """Plan a collision-free joint-space path from ``q_start`` to ``q_goal`` (both ``(dof,)``).

    ``invalid_reason``: see the module docstring. ``planner``: a key of
    :data:`PLANNERS` (case-insensitive). ``time_limit_s``: planning wall-time
    limit (s). ``seed``: OMPL's seed. ``resolution``: edges are checked every
    ``resolution`` (rad or m) in every joint. ``simplify``: shorten the path with
    deterministic OMPL steps within ``simplify_time_s`` (s); if the shortened
    path fails our re-check the unsimplified one is used. ``max_step``: output
    densification (rad or m per row). ``max_checks``: optional deterministic
    budget of validity calls for planning. ``planner_range``: the longest
    motion a tree-growing planner (RRT-Connect, ...) adds at once, in the
    space's metric (None: OMPL's, a fifth of the space's extent).

    Shortening runs on its own seed (derived from ``seed``) from the planner's
    waypoints (:mod:`hcsp.domains.manipulation.shortening`). ``defer_shortening``
    (real spaces only: an se2 path's winding decides the reached goal's
    continuous theta; not with ``"project"``): when the unshortened path passes the re-check,
    return it at once with the shortening still to do in ``pending``
    (:func:`~hcsp.domains.manipulation.shortening.shorten_pending` then gives the path this
    call would have returned without deferral); when it does not, shorten here.

    ``constraint(q) >= 0`` is a distance to a constraint set (0 inside; e.g. a
    TSR's pose error): every checked configuration must have
    ``constraint(q) <= constraint_tol``. ``constraint_mode="reject"`` treats
    violations as invalid states (right for regions of nonzero volume);
    ``"project"`` (real spaces only) plans on OMPL's ``ProjectedStateSpace``,
    which Newton-projects samples onto ``constraint = 0`` (for equality-like,
    zero-volume constraints; needs a smooth-ish distance).

    ``free_filter(q)`` (optional; not used with a constraint or with planners
    that read a motion's last valid state, e.g. the KPIECE ones): ``(k, dof)``
    configurations -> ``(k,)`` bool, True only where ``invalid_reason`` certainly
    returns None (a conservative broad phase). Each edge OMPL checks is then
    handed to it at once and only the rest go to ``invalid_reason``, in OMPL's
    order and counted as OMPL counts them: with a sound filter the result
    (path, ``checks``) is the same as without it.
    """
    key = _check_args(
        planner, time_limit_s, resolution, max_step, simplify_time_s, constraint_tol, max_checks
    )
    if constraint_mode not in ("reject", "project"):
        raise ValueError(f"constraint_mode must be 'reject' or 'project', not {constraint_mode!r}")
    if constraint_mode == "project" and (constraint is None or space.kind != "real"):
        raise ValueError("constraint_mode='project' needs a constraint and a real JointSpace")
    qs = _config(space, q_start, "q_start")
    qg = _config(space, q_goal, "q_goal")

    from hcsp.domains.manipulation import ompl_backend as backend

    name = backend.PLANNER_CLASSES[key]
    budget = backend.Budget(deadline=math.inf, max_checks=max_checks)

    checks = Checks(invalid_reason, constraint, constraint_tol, budget, free_filter=free_filter)
    reason_of = checks.reason_of

    def fail(reason: str, t_plan: float = 0.0, t_simp: float = 0.0) -> MotionResult:
        one_line = " ".join(reason.split())
        return MotionResult(False, None, one_line, name, t_plan, t_simp, budget.checks)

    for what, q in (("start", qs), ("goal", qg)):
        out = space.bounds_violation(q)
        if out is not None:
            return fail(f"{what} configuration outside bounds: {out}")
        bad = reason_of(q)
        if bad is not None:
            return fail(f"{what} configuration invalid: {bad}")
    if np.array_equal(qs, qg):
        return MotionResult(True, np.stack([qs, qg]), "", name, 0.0, 0.0, budget.checks)

    projected = constraint_mode == "project"
    separate = simplify and not projected  # shortened on its own seed, below
    outcome = backend.plan(
        kind=space.kind,
        lower=space.lower,
        upper=space.upper,
        q_start=qs,
        q_goal=qg,
        is_valid=checks.ompl_valid,
        resolution=resolution,
        constraint=constraint if projected else None,
        constraint_tol=constraint_tol,
        check_states=(None if checks.free_filter is None or projected
                      else lambda states: states_valid(checks, states)),
        planner_key=key,
        seed=seed,
        budget=budget,
        time_limit_s=time_limit_s,
        simplify_time_s=simplify_time_s if simplify and projected else None,
        planner_range=planner_range,
    )
    if budget.error is not None:
        raise released(budget.error)
    t_plan = outcome.planning_time_s
    if outcome.error:
        return fail(f"{name}: OMPL error: {outcome.error}", t_plan)
    if not outcome.candidates:
        if budget.hit == "checks":
            return fail(f"{name} found no path within {max_checks} validity checks", t_plan)
        if budget.hit == "time":
            return fail(f"{name} found no path in {time_limit_s:g} s", t_plan)
        return fail(f"{name} found no path ({outcome.status}, {t_plan:.2f} s)", t_plan)
    t1 = time.perf_counter() - outcome.simplify_time_s
    for waypoints in outcome.candidates:
        waypoints[0], waypoints[-1] = qs, qg
    pending = None
    if separate:
        raw = outcome.candidates[0]
        raw.setflags(write=False)
        pending = PendingShortening(raw, shortening_seed(seed), resolution, max_step,
                                    simplify_time_s)
    t_short = outcome.simplify_time_s

    def recheck(waypoints: np.ndarray) -> tuple[np.ndarray, str]:
        rows, to_check = densify_checked(
            space, unwrap(space, waypoints.copy()), resolution=resolution, max_step=max_step
        )
        rows.setflags(write=False)
        return rows, first_invalid(to_check, reason_of)

    def done(rows: np.ndarray, later: PendingShortening | None = None) -> MotionResult:
        t_simp = time.perf_counter() - t1
        return MotionResult(True, rows, "", name, t_plan, t_simp, budget.checks, t_short, later)

    reason, candidates = "", outcome.candidates
    if pending is not None and defer_shortening and space.kind == "real":
        rows, reason = recheck(pending.waypoints)
        if not reason:
            return done(rows, pending)
        candidates = []  # the unshortened path, the only candidate, failed already
    if pending is not None:
        short, _, dt = shorten_checked(space, pending, reason_of, checks.ompl_valid)
        t_short += dt
        if budget.error is not None:
            raise released(budget.error)
        if short is not None:
            return done(short)
    for waypoints in candidates:
        rows, reason = recheck(waypoints)
        if not reason:
            return done(rows)
    return fail(f"{name} path failed the re-check: {reason}", t_plan, time.perf_counter() - t1)
