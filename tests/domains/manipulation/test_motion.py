"""plan_motion: OMPL joint-space planning behind a pure-numpy validity function."""

from __future__ import annotations

import math
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import numpy as np
import pytest

from hcsp.domains.manipulation.motion import (
    PLANNERS,
    JointSpace,
    MotionResult,
    check_planner_name,
    interpolate,
    path_length,
    plan_motion,
)
from hcsp.domains.manipulation.motion_paths import densify_checked

REPO = Path(__file__).resolve().parents[3]
TWO_PI = 2.0 * math.pi

# -- worlds -----------------------------------------------------------------------------


def boxes(*bs: tuple[list[float], list[float]]):
    """Validity function: invalid inside any axis-aligned joint-space box (lo, hi)."""
    arr = [(np.array(lo), np.array(hi)) for lo, hi in bs]

    def invalid_reason(q: np.ndarray) -> str | None:
        for i, (lo, hi) in enumerate(arr):
            if np.all(q > lo) and np.all(q < hi):
                return f"inside box {i}"
        return None

    return invalid_reason


PLANE = JointSpace(("x", "y"), np.zeros(2), np.ones(2))
WALL_2D = boxes(([0.45, -1.0], [0.55, 0.8]))  # a wall with a gap at the top
S2, G2 = np.array([0.1, 0.1]), np.array([0.9, 0.1])

ARM = JointSpace(tuple(f"j{i}" for i in range(7)), -np.ones(7), np.ones(7))
# joint 0 must cross [-0.1, 0.1]; only possible through the window j1 in [0.2, 0.8]
WALL_7D = boxes(
    ([-0.1, -2.0] + [-2.0] * 5, [0.1, 0.2] + [2.0] * 5),
    ([-0.1, 0.8] + [-2.0] * 5, [0.1, 2.0] + [2.0] * 5),
    ([0.4, -0.3, -0.3, -2, -2, -2, -2], [0.6, 0.3, 0.3, 2, 2, 2, 2]),
)
S7, G7 = np.array([-0.8] + [0.0] * 6), np.array([0.8, 0.0, 0.5, -0.5, 0.0, 0.3, 0.0])

BASE = JointSpace(("base_x", "base_y", "base_theta"), [-2, -2, -math.pi], [2, 2, math.pi], "se2")


def long_robot(q: np.ndarray) -> str | None:
    """A 0.6 m stick centred at (x, y) along theta; a wall x in [-0.1, 0.1], y < 1."""
    s = np.linspace(-0.3, 0.3, 7)
    px, py = q[0] + s * math.cos(q[2]), q[1] + s * math.sin(q[2])
    if np.any((np.abs(px) < 0.1) & (py < 1.0)):
        return "stick hits wall"
    return None


def assert_good_path(space, r: MotionResult, qs, qg, invalid_reason, max_step=0.05):
    assert r.ok and r.reason == "", r.reason
    path = r.path
    assert path is not None and path.ndim == 2 and path.shape[1] == space.dof and len(path) >= 2
    assert not path.flags.writeable
    assert np.array_equal(path[0], qs)
    if space.kind == "se2":
        assert np.array_equal(path[-1, :2], qg[:2])
        k = round((path[-1, 2] - qg[2]) / TWO_PI)
        assert path[-1, 2] == qg[2] + k * TWO_PI
    else:
        assert np.array_equal(path[-1], qg)
    assert np.abs(np.diff(path, axis=0)).max() <= max_step
    assert all(invalid_reason(q) is None for q in path)
    assert r.checks > 0 and r.planning_time_s >= 0 and r.simplify_time_s >= 0


# -- success ------------------------------------------------------------------------------


def test_2d_wall_every_row_valid_and_steps_bounded() -> None:
    r = plan_motion(PLANE, S2, G2, WALL_2D, seed=1)
    assert_good_path(PLANE, r, S2, G2, WALL_2D)
    assert r.planner == "RRTConnect"
    assert r.path[:, 1].max() > 0.8  # went over the wall's top
    assert path_length(PLANE, r.path) < 2.2  # simplified (straight over the gap is ~1.7)
    # the shortening alone is timed, within simplification + re-check
    assert 0.0 < r.shorten_time_s <= r.simplify_time_s
    plain = plan_motion(PLANE, S2, G2, WALL_2D, seed=1, simplify=False)
    assert plain.ok and plain.shorten_time_s < r.shorten_time_s


def test_7d_boxes() -> None:
    for invalid in (WALL_7D(S7), WALL_7D(G7)):
        assert invalid is None
    r = plan_motion(ARM, S7, G7, WALL_7D, seed=3, max_step=0.04)
    assert_good_path(ARM, r, S7, G7, WALL_7D, max_step=0.04)
    crossing = r.path[np.abs(r.path[:, 0]) < 0.1]
    assert len(crossing) and np.all((crossing[:, 1] >= 0.2) & (crossing[:, 1] <= 0.8))


def test_se2_goes_around_the_wall_with_continuous_theta() -> None:
    qs, qg = np.array([-1.0, 0.0, 3.0]), np.array([1.0, 0.0, -3.0])
    r = plan_motion(BASE, qs, qg, long_robot, seed=2)
    assert_good_path(BASE, r, qs, qg, long_robot)
    assert r.path[:, 1].max() > 1.0  # around the wall's end
    assert np.abs(np.diff(r.path[:, 2])).max() <= 0.05  # never a 2*pi jump


def test_se2_unwrapped_start_theta_is_kept() -> None:
    qs, qg = np.array([-1.0, -1.5, 7.0]), np.array([-1.0, 1.5, 0.5])
    r = plan_motion(BASE, qs, qg, long_robot, seed=4)
    assert_good_path(BASE, r, qs, qg, long_robot)
    assert r.path[-1, 2] == pytest.approx(0.5 + TWO_PI)  # continuous from 7.0


def test_start_equal_goal_is_a_two_row_path() -> None:
    r = plan_motion(PLANE, S2, S2, WALL_2D, seed=0)
    assert r.ok and r.path.tolist() == [S2.tolist(), S2.tolist()] and r.checks == 2


@pytest.mark.parametrize("planner", sorted(PLANNERS))
def test_every_planner_solves_an_easy_problem(planner: str) -> None:
    # anytime optimizers (rrtstar, bitstar, ...) stop at the check budget
    r = plan_motion(PLANE, S2, G2, WALL_2D, seed=5, planner=planner.upper(), max_checks=20_000)
    assert_good_path(PLANE, r, S2, G2, WALL_2D)
    assert r.planner == PLANNERS[planner]


# -- failures ------------------------------------------------------------------------------


def test_start_invalid_reports_the_reason() -> None:
    r = plan_motion(PLANE, [0.5, 0.5], G2, WALL_2D, seed=0)
    assert not r.ok and r.path is None
    assert r.reason == "start configuration invalid: inside box 0"
    assert r.checks == 1


def test_goal_in_collision_reports_the_reason() -> None:
    r = plan_motion(PLANE, S2, [0.5, 0.2], WALL_2D, seed=0)
    assert not r.ok and r.reason == "goal configuration invalid: inside box 0"


def test_out_of_bounds_start_or_goal_fails_without_crashing() -> None:
    r = plan_motion(PLANE, [1.5, 0.1], G2, WALL_2D, seed=0)
    assert (
        not r.ok and r.reason == "start configuration outside bounds: x = 1.5 above upper bound 1"
    )
    r = plan_motion(BASE, [-1, -1, 0], [-1, -2.5, 9.0], long_robot, seed=0)  # theta is free
    assert not r.ok and r.reason.startswith("goal configuration outside bounds: base_y = -2.5")


ENCLOSED = boxes(  # a square ring around the goal (0.8, 0.8)
    ([0.6, 0.6], [1.1, 0.65]), ([0.6, 0.95], [1.1, 1.1]),
    ([0.6, 0.6], [0.65, 1.1]), ([0.95, 0.6], [1.1, 1.1]),
)  # fmt: skip


def test_unreachable_goal_fails_within_the_time_limit() -> None:
    t = time.perf_counter()
    r = plan_motion(PLANE, S2, [0.8, 0.8], ENCLOSED, seed=0, time_limit_s=0.5)
    assert time.perf_counter() - t < 1.5
    assert not r.ok and r.reason == "RRTConnect found no path in 0.5 s"
    assert 0.5 <= r.planning_time_s < 1.0 and r.checks > 1000


def test_check_budget_is_deterministic() -> None:
    runs = [
        plan_motion(PLANE, S2, [0.8, 0.8], ENCLOSED, seed=0, planner="prm", max_checks=3000)
        for _ in range(2)
    ]
    assert all(not r.ok for r in runs)
    assert runs[0].reason == "PRM found no path within 3000 validity checks"
    assert runs[0].checks == runs[1].checks and 3000 <= runs[0].checks < 3300


def test_unknown_planner_is_a_value_error_naming_the_known_ones() -> None:
    with pytest.raises(ValueError, match=r"unknown planner 'xyz' \(known: .*rrtconnect"):
        check_planner_name("xyz")
    with pytest.raises(ValueError, match="unknown planner 'nope'"):
        plan_motion(PLANE, S2, G2, WALL_2D, seed=0, planner="nope")
    assert check_planner_name("RRTConnect") == "rrtconnect"
    assert {"rrtconnect", "rrt", "rrtstar", "prm", "kpiece1", "bkpiece1", "fmt"} <= set(PLANNERS)


def test_programming_errors_raise() -> None:
    with pytest.raises(ValueError, match="q_start must be 2 finite numbers"):
        plan_motion(PLANE, [0.1, 0.2, 0.3], G2, WALL_2D, seed=0)
    with pytest.raises(ValueError, match="must return None or a non-empty str"):
        plan_motion(PLANE, S2, G2, lambda q: True, seed=0)  # a bool-style checker
    with pytest.raises(ValueError, match="bounds must have shape"):
        JointSpace(("a", "b"), [0.0], [1.0])
    with pytest.raises(ValueError, match="needs 3 joint names"):
        JointSpace(("x", "y"), [0, 0], [1, 1], "se2")


@pytest.mark.parametrize("error", [ZeroDivisionError, KeyboardInterrupt])
def test_an_exception_in_the_validity_function_propagates(error: type[BaseException]) -> None:
    def flaky(q: np.ndarray) -> str | None:
        if 0.3 < q[0] < 0.4:
            raise error("checker bug")
        return WALL_2D(q)

    with pytest.raises(error, match="checker bug"):
        plan_motion(PLANE, S2, G2, flaky, seed=0)
    assert plan_motion(PLANE, S2, G2, WALL_2D, seed=0).ok  # nothing left broken


# -- determinism -----------------------------------------------------------------------------


@pytest.mark.parametrize("planner", ["rrtconnect", "prm", "kpiece1"])
def test_same_seed_same_path_bitwise(planner: str) -> None:
    a, b = (plan_motion(ARM, S7, G7, WALL_7D, seed=11, planner=planner) for _ in range(2))
    assert a.ok and b.ok
    assert a.path.tobytes() == b.path.tobytes() and a.checks == b.checks
    others = [plan_motion(ARM, S7, G7, WALL_7D, seed=s, planner=planner).path for s in (12, 13)]
    assert any(p.shape != a.path.shape or not np.array_equal(p, a.path) for p in others)


def test_anytime_planner_is_deterministic_under_a_check_budget() -> None:
    a, b = (
        plan_motion(PLANE, S2, G2, WALL_2D, seed=3, planner="rrtstar", max_checks=5000)
        for _ in range(2)
    )
    assert a.ok and np.array_equal(a.path, b.path)


# -- constraints ----------------------------------------------------------------------------


def annulus(q: np.ndarray) -> float:
    """Distance to the ring 0.5 <= |q - c| <= 0.7 around c = (0.5, 0.5) (unit square)."""
    r = math.hypot(q[0] - 0.5, q[1] - 0.5)
    return max(0.0, 0.5 - r, r - 0.7)


def test_constraint_forbidding_the_straight_line_is_respected() -> None:
    space = JointSpace(("x", "y"), -np.ones(2) * 0.5, np.ones(2) * 1.5)
    qs, qg = np.array([1.1, 0.5]), np.array([-0.1, 0.5])  # the segment crosses the hole
    free = lambda q: None  # noqa: E731
    r = plan_motion(space, qs, qg, free, seed=1, constraint=annulus)
    assert_good_path(space, r, qs, qg, free)
    assert max(annulus(q) for q in r.path) <= 1e-3
    r = plan_motion(space, [0.5, 0.5], qg, free, seed=1, constraint=annulus)
    assert r.reason.startswith("start configuration invalid: constraint violated (distance 0.5")


def test_projected_constraint_plans_on_a_circle() -> None:
    space = JointSpace(("x", "y"), -np.ones(2), np.ones(2))
    circle = lambda q: abs(math.hypot(q[0], q[1]) - 0.7)  # noqa: E731
    top = boxes(([-0.15, 0.3], [0.15, 2.0]))  # blocks the upper arc
    qs, qg = np.array([0.7, 0.0]), np.array([-0.7, 0.0])
    r = plan_motion(space, qs, qg, top, seed=1, constraint=circle, constraint_mode="project")
    assert_good_path(space, r, qs, qg, top)
    assert max(circle(q) for q in r.path) <= 1e-3
    assert r.path[:, 1].min() < -0.6  # the lower arc
    # rejection cannot sample a zero-volume set
    r = plan_motion(space, qs, qg, top, seed=1, constraint=circle, time_limit_s=0.3)
    assert not r.ok and r.reason == "RRTConnect found no path in 0.3 s"


# -- path helpers ---------------------------------------------------------------------------


def test_interpolate_keeps_waypoints_and_bounds_steps() -> None:
    wp = np.array([[0.0, 0.0], [0.3, 0.1], [0.3, 0.1], [0.0, 1.0]])
    out = interpolate(PLANE, wp, max_step=0.07)
    assert np.array_equal(out[0], wp[0]) and np.array_equal(out[-1], wp[-1])
    assert all(any(np.array_equal(w, o) for o in out) for w in wp)
    assert np.abs(np.diff(out, axis=0)).max() <= 0.07 and len(out) == 1 + 5 + 1 + 13
    with pytest.raises(ValueError):
        interpolate(PLANE, np.zeros((3, 3)), max_step=0.1)


def test_se2_interpolation_and_length_take_the_short_way_round() -> None:
    wp = np.array([[0.0, 0.0, 3.0], [0.0, 0.0, -3.0], [0.0, 0.0, 3.0]])
    out = interpolate(BASE, wp, max_step=0.05)
    assert np.abs(np.diff(out[:, 2])).max() <= 0.05
    assert out[:, 2].max() == pytest.approx(TWO_PI - 3.0) and out[-1, 2] == 3.0
    assert path_length(BASE, wp) == pytest.approx(2 * (TWO_PI - 6.0))
    assert path_length(PLANE, [[0, 0], [3, 4]]) == 5.0


@pytest.mark.parametrize("max_step", [0.05, 0.013])
def test_output_rows_are_checked_points(max_step: float) -> None:
    wp = np.array([[0.0, 0.0], [0.37, 0.11], [0.5, 0.9], [0.5, 0.9001]])
    rows, checks = densify_checked(PLANE, wp, resolution=0.02, max_step=max_step)
    checked = {tuple(q) for q in checks}
    assert all(tuple(q) in checked for q in rows[1:-1]) and tuple(wp[-1]) not in checked
    assert np.abs(np.diff(rows, axis=0)).max() <= max_step
    if max_step >= 0.02:  # then the checks run along the path, resolution apart
        seq = np.vstack([wp[:1], checks, wp[-1:]])
        assert np.abs(np.diff(seq, axis=0)).max() <= 0.02


# -- process-level behaviour ----------------------------------------------------------------


def test_quiet_import_and_no_leak_report_at_exit() -> None:
    script = textwrap.dedent(
        """
        import sys
        import hcsp.domains.manipulation.motion as m
        assert "ompl" not in sys.modules, "importing motion must not load OMPL"
        space = m.JointSpace(("x", "y"), [0, 0], [1, 1])
        wall = lambda q: "wall" if 0.45 < q[0] < 0.55 and q[1] < 0.8 else None
        for p in ("rrtconnect", "prm", "kpiece1"):
            assert m.plan_motion(space, [.1, .1], [.9, .1], wall, seed=1, planner=p).ok

        # an exception kept in a reference cycle, then collected: this used to
        # free OMPL objects under a later plan (segfault / wrong values)
        import gc, math
        def flaky(q):
            if 0.3 < q[0] < 0.4:
                raise ZeroDivisionError
            return wall(q)
        circle = lambda q: abs(math.hypot(q[0] - .5, q[1] - .5) - .3)
        calls = [0]
        def collecting(q):
            calls[0] += 1
            if calls[0] % 50 == 0:
                gc.collect()
            return None
        paths = set()
        for _ in range(3):
            try:
                m.plan_motion(space, [.1, .1], [.9, .1], flaky, seed=0)
            except ZeroDivisionError as e:
                keep = [e]
                keep.append(keep)
            del keep
            r = m.plan_motion(space, [.8, .5], [.2, .5], collecting, seed=1, constraint=circle,
                              constraint_mode="project")
            paths.add(r.path.tobytes())
        assert len(paths) == 1
        print("done")
        """
    )
    proc = subprocess.run(
        [sys.executable, "-c", script], cwd=REPO, capture_output=True, text=True, timeout=60
    )
    assert proc.returncode == 0 and proc.stdout.strip() == "done", proc.stderr
    assert "leaked" not in proc.stderr and "Info:" not in proc.stderr, proc.stderr


# -- planner range ---------------------------------------------------------------------------


@pytest.mark.parametrize("planner_range", [0.05, 0.2])
def test_rrtconnect_extends_by_at_most_its_range(planner_range: float) -> None:
    from hcsp.domains.manipulation import ompl_backend as backend

    def free(q: np.ndarray) -> bool:
        return WALL_2D(q) is None

    problem = backend.build_problem(kind="real", lower=PLANE.lower, upper=PLANE.upper,
                                    q_start=S2, q_goal=G2, is_valid=free, resolution=0.01)
    budget = backend.Budget(deadline=time.perf_counter() + 10.0, max_checks=None)
    backend.seed_ompl(3)
    path, status = backend.solve(problem, "rrtconnect", budget, planner_range=planner_range)
    assert path is not None, status
    rows = backend.waypoints(problem, path)
    steps = np.linalg.norm(np.diff(rows, axis=0), axis=1)
    assert steps.max() <= planner_range + 1e-9
    assert steps.max() > planner_range / 2  # it does take steps near its range


def test_a_long_range_takes_long_steps_in_free_space() -> None:
    from hcsp.domains.manipulation import ompl_backend as backend

    problem = backend.build_problem(kind="real", lower=PLANE.lower, upper=PLANE.upper,
                                    q_start=S2, q_goal=G2, is_valid=lambda q: True,
                                    resolution=0.01)
    budget = backend.Budget(deadline=time.perf_counter() + 10.0, max_checks=None)
    backend.seed_ompl(3)
    path, _ = backend.solve(problem, "rrtconnect", budget, planner_range=5.0)
    assert path is not None
    rows = backend.waypoints(problem, path)
    assert len(rows) <= 3  # at most one tree state between start and goal
    assert np.linalg.norm(np.diff(rows, axis=0), axis=1).max() > 0.4
