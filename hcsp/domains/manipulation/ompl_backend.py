"""OMPL 2.0 glue for :mod:`hcsp.domains.manipulation.motion` (private: import that module instead).

Everything that touches ``ompl`` lives here, so that importing
:mod:`hcsp.domains.manipulation.motion` (e.g. from scene validation) does not load OMPL.

What this module knows about OMPL 2.0.1's nanobind bindings (verified):

* Seeding: ``ompl.util.RNG.setSeed`` re-seeds the process-wide generator that
  hands out the seeds of every RNG OMPL constructs afterwards (samplers,
  projections, the path simplifier). Calling it a second time works but logs
  the spurious error "Random number generation already started"; we mute the
  log around that one call. Seeds must be positive.
* ``PRM.solve`` runs a solution-checking thread that polls the roadmap every
  millisecond, so which roadmap it answers on depends on timing (same seed gave
  the same path in 4 of 15 runs here). We therefore drive PRM ourselves:
  ``growRoadmapPtc`` / ``expandRoadmapPtc`` with check-count budgets, then a
  query via ``solve(plannerAlwaysTerminatingCondition())``, which adds start and
  goal as milestones and returns, as an "approximate" solution with difference
  0, the A* shortest roadmap path when they are connected.
* A Python termination condition must never be evaluated on an OMPL worker
  thread (the calling thread holds the GIL during ``solve`` -> deadlock); only
  PRM's checker thread does that, and it only ever sees C++ conditions here.
* OMPL objects are kept local to one call and callbacks never reference them,
  so no reference cycle through C++ keeps them alive until interpreter exit
  (that is what produces nanobind's "leaked instances" report). Cycles are also
  unsafe: OMPL objects freed by the garbage collector while another plan runs
  crashed it or corrupted its state values (see ``motion._released``).
* A Python ``MotionValidator`` subclass is not an option: the bindings'
  trampoline never fills ``lastValid``, which the KPIECE planners read.
* ``ob.Constraint`` can be subclassed (``function(x, out)``; numeric Jacobian)
  and ``ProjectedStateSpace`` + ``ConstrainedSpaceInformation`` plan with it.
"""

from __future__ import annotations

import math
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
import ompl.base as ob
import ompl.geometric as og
import ompl.util as ou

# Info/Debug chatter off; warnings and errors stay visible. A caller who chose a
# quieter level before importing us keeps it.
if ou.getLogLevel().value < ou.LOG_WARN.value:
    ou.setLogLevel(ou.LOG_WARN)

#: Geometric planners we would like to offer, by OMPL class name. Only those
#: that ``ompl.geometric`` actually exposes end up in :data:`PLANNER_CLASSES`
#: (OMPL 2.0.1 lacks BiTRRT, EST, SBL, LazyPRM, ...).
_WISHLIST = (
    "RRTConnect RRT RRTstar InformedRRTstar SORRTstar AORRTC BITstar PRM PRMstar LazyPRM"
    " LazyPRMstar FMT BFMT KPIECE1 BKPIECE1 LBKPIECE1 EST BiEST ProjEST SBL STRIDE BiTRRT TRRT"
    " LazyRRT PDST"
).split()
PLANNER_CLASSES: dict[str, str] = {n.lower(): n for n in _WISHLIST if hasattr(og, n)}
_ROADMAP_PLANNERS = {"PRM", "PRMstar"}
_PRM_CHUNK_CHECKS = 200  # least validity calls per roadmap-growing chunk between queries
_TWO_PI = 2.0 * math.pi
_LOCK = threading.Lock()  # OMPL's seed generator is process-global


def wrap_angle(a: float) -> float:
    """``a`` (rad) mapped to OMPL's SO(2) range ``[-pi, pi)``."""
    return (a + math.pi) % _TWO_PI - math.pi


@dataclass
class Budget:
    """Termination bookkeeping shared by the validity wrapper and OMPL's condition.

    ``deadline`` is a ``time.perf_counter`` value (s); ``max_checks`` caps the
    validity calls (None: no cap). ``error`` holds an exception raised by the
    user's function: planning then stops and the caller re-raises it.
    """

    deadline: float
    max_checks: int | None
    checks: int = 0
    error: BaseException | None = None
    hit: str = ""  # "time" | "checks" | "error" once a limit stopped the planner

    def exhausted(self) -> bool:
        """True when planning must stop (records which limit was hit)."""
        if self.error is not None:
            self.hit = "error"
        elif self.max_checks is not None and self.checks >= self.max_checks:
            self.hit = "checks"
        elif time.perf_counter() >= self.deadline:
            self.hit = "time"
        else:
            return False
        return True


@dataclass
class OmplProblem:
    """One planning query's OMPL objects (never kept beyond the call).

    ``dof`` joints; ``kind`` "real" or "se2"; ``projected`` when the space is an
    OMPL ``ProjectedStateSpace`` (constraint manifold) around a real space.
    """

    si: ob.SpaceInformation
    start: ob.State
    goal: ob.State
    dof: int
    kind: str
    projected: bool
    keep: list[object] = field(default_factory=list)  # C++-owned helpers to keep alive

    def path_array(self, path: og.PathGeometric) -> np.ndarray:
        """The path's states as a ``(k, dof)`` array (se2 thetas in ``[-pi, pi)``)."""
        to_array = state_reader(self.kind, self.dof, self.projected)
        return np.array([to_array(s) for s in path.getStates()])


def state_reader(kind: str, dof: int, projected: bool) -> Callable[[ob.State], np.ndarray]:
    """A function: OMPL state -> joint vector ``(dof,)`` (se2 theta wrapped to ``[-pi, pi)``).

    It references no OMPL object, so handing it to OMPL creates no reference
    cycle through C++ (such cycles keep objects alive until exit -> nanobind
    "leaked" reports).
    """
    if kind == "se2":
        return lambda s: np.array((s.getX(), s.getY(), s.getYaw()))
    if projected:
        return lambda s: np.array([s[i] for i in range(dof)])
    return lambda s: np.array(s[0:dof])


class _DistanceConstraint(ob.Constraint):
    """OMPL constraint ``F(q) = [distance(q)] = 0`` (co-dimension 1, numeric Jacobian)."""

    def __init__(self, dof: int, distance: Callable[[np.ndarray], float], tol: float) -> None:
        super().__init__(dof, 1, tol)
        self._distance = distance

    def function(self, x: np.ndarray, out: np.ndarray) -> None:  # OMPL callback
        out[0] = float(self._distance(np.array(x)))


def _set(problem_kind: str, projected: bool, s: ob.State, q: np.ndarray) -> None:
    if problem_kind == "se2":
        s.setXY(float(q[0]), float(q[1]))
        s.setYaw(wrap_angle(float(q[2])))
    elif projected:
        s.copy([float(v) for v in q])
    else:
        s[0 : len(q)] = [float(v) for v in q]


def seed_ompl(seed: int) -> None:
    """Re-seed OMPL's global seed generator (maps any int to a valid positive seed)."""
    level = ou.getLogLevel()
    ou.setLogLevel(ou.LOG_NONE)  # mute only the spurious "already started" error
    try:
        ou.RNG.setSeed(1 + seed % (2**31 - 2))
    finally:
        ou.setLogLevel(level)


def build_problem(
    *,
    kind: str,
    lower: np.ndarray,
    upper: np.ndarray,
    q_start: np.ndarray,
    q_goal: np.ndarray,
    is_valid: Callable[[np.ndarray], bool],
    resolution: float,
    constraint: Callable[[np.ndarray], float] | None = None,
    constraint_tol: float = 1e-3,
    check_states: Callable[[np.ndarray], bool] | None = None,
) -> OmplProblem:
    """Space, space information (checking edges every ``resolution`` per joint), start, goal.

    ``is_valid(q)`` gets a ``(dof,)`` array and returns a bool. ``check_states``
    (not with a constraint): edges are checked by a
    :class:`~hcsp.domains.manipulation.ompl_batch_motion.BatchMotionValidator`
    handing it each edge's states at once, in OMPL's order. With
    ``constraint`` the space is OMPL's ``ProjectedStateSpace`` on
    ``constraint(q) = 0`` (real spaces only), projecting to ``constraint_tol / 2``.
    """
    dof = len(lower)
    keep: list[object] = []
    if kind == "se2":
        space = ob.SE2StateSpace()
        bounds = ob.RealVectorBounds(2)
        for i in range(2):
            bounds.setLow(i, float(lower[i]))
            bounds.setHigh(i, float(upper[i]))
        space.setBounds(bounds)
        # OMPL counts edge segments per component (max over R2 and SO2), each
        # with its own extent: make both component segments `resolution` long.
        xy_extent = float(np.hypot(upper[0] - lower[0], upper[1] - lower[1]))
        space.getSubspace(0).setLongestValidSegmentFraction(min(1.0, resolution / xy_extent))
        space.getSubspace(1).setLongestValidSegmentFraction(min(1.0, resolution / math.pi))
    else:
        space = ob.RealVectorStateSpace(dof)
        bounds = ob.RealVectorBounds(dof)
        for i in range(dof):
            bounds.setLow(i, float(lower[i]))
            bounds.setHigh(i, float(upper[i]))
        space.setBounds(bounds)
        # Euclidean segments of length `resolution` => no joint moves more.
        extent = float(np.linalg.norm(upper - lower))
        space.setLongestValidSegmentFraction(min(1.0, resolution / extent))
    projected = constraint is not None
    if constraint is not None:
        c = _DistanceConstraint(dof, constraint, 0.5 * constraint_tol)
        css = ob.ProjectedStateSpace(space, c)
        css.setDelta(resolution)  # geodesic step: the edge-checking resolution
        si: ob.SpaceInformation = ob.ConstrainedSpaceInformation(css)
        keep += [space, c, css]
    else:
        si = ob.SpaceInformation(space)
        keep.append(space)

    to_array = state_reader(kind, dof, projected)
    si.setStateValidityChecker(lambda s: is_valid(to_array(s)))
    if check_states is not None and not projected:
        from hcsp.domains.manipulation.ompl_batch_motion import BatchMotionValidator

        validator = BatchMotionValidator(si, space, kind, dof, check_states)
        si.setMotionValidator(validator)
        keep.append(validator)
    si.setup()
    problem = OmplProblem(si, si.allocState(), si.allocState(), dof, kind, projected, keep)
    _set(kind, projected, problem.start, q_start)
    _set(kind, projected, problem.goal, q_goal)
    return problem


def _prm_solve(
    planner: og.PRM, pdef: ob.ProblemDefinition, problem: OmplProblem, budget: Budget
) -> og.PathGeometric | None:
    """Grow PRM's roadmap in check-count chunks (2 grow : 1 expand) and query after each.

    Chunk sizes depend only on the check count, so the result is deterministic.
    """
    never = ob.plannerAlwaysTerminatingCondition()
    grow = 0
    while True:
        pdef.clearSolutionPaths()
        planner.solve(never)  # adds start/goal milestones; A* query on the roadmap
        if pdef.hasSolution():
            path = pdef.getSolutionPath()
            if problem.si.equalStates(path.getState(path.getStateCount() - 1), problem.goal):
                return og.PathGeometric(path)
        if budget.exhausted():
            return None
        # chunks grow with the roadmap, so the A* queries stay a fixed fraction of the work
        chunk_end = budget.checks + max(_PRM_CHUNK_CHECKS, budget.checks // 4)
        ptc = ob.PlannerTerminationCondition(
            lambda end=chunk_end: budget.checks >= end or budget.exhausted()
        )
        if grow < 2:
            planner.growRoadmapPtc(ptc)
        else:
            planner.expandRoadmapPtc(ptc)
        grow = (grow + 1) % 3


def solve(
    problem: OmplProblem, planner_key: str, budget: Budget, *, planner_range: float | None = None
) -> tuple[og.PathGeometric | None, str]:
    """Run the planner ``PLANNER_CLASSES[planner_key]``; ``(path or None, status text)``.

    Only exact solutions count. Planners stop at the first solution except the
    anytime optimizing ones (rrtstar, bitstar, ...), which use the whole budget.
    ``planner_range``: the longest motion a tree-growing planner adds at once
    (``setRange``, in the space's metric; None: OMPL's, a fifth of the
    space's extent); ignored by planners without one.
    """
    name = PLANNER_CLASSES[planner_key]
    si = problem.si
    pdef = ob.ProblemDefinition(si)
    pdef.setStartAndGoalStates(problem.start, problem.goal)
    planner = getattr(og, name)(si)
    if planner_range is not None and hasattr(planner, "setRange"):
        planner.setRange(float(planner_range))
    planner.setProblemDefinition(pdef)
    planner.setup()
    if name in _ROADMAP_PLANNERS:
        path = _prm_solve(planner, pdef, problem, budget)
        return path, "Exact solution" if path is not None else "Timeout"
    status = planner.solve(ob.PlannerTerminationCondition(budget.exhausted))
    if status.getStatus() == ob.PlannerStatus.EXACT_SOLUTION and pdef.hasExactSolution():
        return og.PathGeometric(pdef.getSolutionPath()), status.asString()
    return None, status.asString()


def simplify(
    problem: OmplProblem, path: og.PathGeometric, *, time_budget_s: float, rounds: int = 5
) -> og.PathGeometric:
    """A shortened copy of ``path``: deterministic OMPL steps, no B-spline smoothing.

    Up to ``rounds`` rounds of ``reduceVertices``, ``partialShortcutPath`` and
    ``collapseCloseVertices`` (default, state-count based step counts) until
    nothing changes; then (not on a constraint manifold, where subdivided
    geodesics only fragment) the path is subdivided at the checking resolution
    and shortened the same way again (about 5-10 % shorter, for 2-3x the checks).
    The time budget (s) is only looked at between rounds, so the result
    depends on timing only when the budget runs out.
    """
    out = og.PathGeometric(path)
    simplifier = og.PathSimplifier(problem.si)
    t_end = time.perf_counter() + time_budget_s
    for phase in range(1 if problem.projected else 2):
        if phase == 1:
            out.interpolate()
        for _ in range(rounds):
            changed = simplifier.reduceVertices(out)
            changed = simplifier.partialShortcutPath(out) or changed
            changed = simplifier.collapseCloseVertices(out) or changed
            if time.perf_counter() >= t_end:
                return out
            if not changed:
                break
    return out


def shorten(
    *, seed: int, q_path: np.ndarray, time_budget_s: float, **problem_args: object
) -> tuple[np.ndarray, float]:
    """:func:`simplify` a found path given as waypoints ``(k, dof)``, on its own seed.

    ``problem_args`` go to :func:`build_problem` (start and goal are the path's
    ends; no constraint manifold). The result depends only on ``q_path``,
    ``seed`` and the validity function, not on what was planned before, so a
    path can be shortened later or in another process with the same result.
    Returns the shortened waypoints and the shortening's wall time (s).
    Serialized by the same lock as :func:`plan`.
    """
    with _LOCK:
        seed_ompl(seed)
        problem = build_problem(q_start=q_path[0], q_goal=q_path[-1], **problem_args)  # type: ignore[arg-type]
        assert not problem.projected, "paths on a constraint manifold are shortened in plan()"
        t0 = time.perf_counter()
        path = og.PathGeometric(problem.si)
        for q in q_path:
            state = problem.si.allocState()  # owned by the path once appended: never freed here
            _set(problem.kind, False, state, q)
            path.append(state)
        short = simplify(problem, path, time_budget_s=time_budget_s)
        return waypoints(problem, short), time.perf_counter() - t0


def waypoints(problem: OmplProblem, path: og.PathGeometric) -> np.ndarray:
    """The path's states ``(k, dof)``; a projected path is first densified along the manifold.

    (Between two projected states the edge is a geodesic on ``constraint = 0``,
    not the straight line, so the caller's linear densification needs states
    about ``resolution`` apart.)
    """
    if problem.projected:
        path = og.PathGeometric(path)
        path.interpolate()
    return problem.path_array(path)


@dataclass
class Outcome:
    """What :func:`plan` found: numpy only, so no OMPL object outlives the call.

    ``candidates``: waypoint arrays ``(k, dof)`` to try in order (simplified
    first, then the planner's own path); empty when no path was found.
    ``status``: OMPL's status text. ``error``: first line of an OMPL exception.
    Times in s.
    """

    candidates: list[np.ndarray]
    status: str
    planning_time_s: float
    simplify_time_s: float = 0.0
    error: str = ""


def plan(
    *,
    planner_key: str,
    seed: int,
    budget: Budget,
    time_limit_s: float,
    simplify_time_s: float | None,
    planner_range: float | None = None,
    **problem_args: object,
) -> Outcome:
    """Seed, build the problem (``problem_args`` go to :func:`build_problem`), solve, simplify.

    ``budget.deadline`` is set to now + ``time_limit_s``; ``simplify_time_s``
    None skips simplification. A ``check_states`` problem argument is dropped for
    planners outside :data:`~hcsp.domains.manipulation.ompl_batch_motion.BATCH_PLANNERS`.
    Serialized by a lock (global seed generator).
    """
    from hcsp.domains.manipulation.ompl_batch_motion import BATCH_PLANNERS

    if PLANNER_CLASSES[planner_key] not in BATCH_PLANNERS:
        problem_args.pop("check_states", None)
    with _LOCK:
        seed_ompl(seed)
        t0 = time.perf_counter()
        try:
            problem = build_problem(**problem_args)  # type: ignore[arg-type]
            t0 = time.perf_counter()
            budget.deadline = t0 + time_limit_s
            path, status = solve(problem, planner_key, budget, planner_range=planner_range)
        except RuntimeError as exc:  # an OMPL exception (e.g. a planner/space mismatch)
            first = (str(exc).strip().splitlines() or [type(exc).__name__])[0]
            return Outcome([], "error", time.perf_counter() - t0, error=first)
        t_plan = time.perf_counter() - t0
        if path is None or budget.error is not None:
            return Outcome([], status, t_plan)
        t1 = time.perf_counter()
        candidates = [waypoints(problem, path)]
        if simplify_time_s is not None:
            short = simplify(problem, path, time_budget_s=simplify_time_s)
            candidates.insert(0, waypoints(problem, short))
        return Outcome(candidates, status, t_plan, time.perf_counter() - t1)
