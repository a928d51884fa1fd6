"""Deferred shortening: a path shortened later (or elsewhere) is the path planned inline."""

from __future__ import annotations

import math

import numpy as np
import pytest

from hcsp.domains.manipulation.motion import JointSpace, path_length, plan_motion
from hcsp.domains.manipulation.shortening import shorten_pending, shortening_seed
from tests.domains.manipulation.test_motion import (
    ARM,
    BASE,
    G2,
    G7,
    PLANE,
    S2,
    S7,
    WALL_2D,
    WALL_7D,
    assert_good_path,
    long_robot,
)

CASES = [
    ("plane", PLANE, S2, G2, WALL_2D),
    ("arm", ARM, S7, G7, WALL_7D),
    ("se2", BASE, np.array([-1.0, 0.0, 0.0]), np.array([1.0, 0.0, math.pi / 2]), long_robot),
]


@pytest.mark.parametrize(("label", "space", "qs", "qg", "check"), CASES, ids=[c[0] for c in CASES])
@pytest.mark.parametrize("seed", [1, 7])
def test_deferred_then_shortened_equals_inline(label: str, space: JointSpace, qs: np.ndarray,
                                               qg: np.ndarray, check, seed: int) -> None:
    inline = plan_motion(space, qs, qg, check, seed=seed)
    deferred = plan_motion(space, qs, qg, check, seed=seed, defer_shortening=True)
    assert inline.ok and deferred.ok
    assert inline.pending is None
    pending = deferred.pending
    if space.kind == "se2":  # never deferred: the path's winding decides the goal's theta
        assert pending is None and np.array_equal(deferred.path, inline.path)
        return
    assert pending is not None and pending.seed == shortening_seed(seed)
    # what is returned at once is the unshortened path, itself a good path
    assert_good_path(space, deferred, qs, qg, check)
    assert path_length(space, deferred.path) >= path_length(space, inline.path)
    # another plan in between must not change the deferred shortening's result
    plan_motion(space, qs, qg, check, seed=seed + 100)
    later = shorten_pending(space, pending, check)
    # the final path is the inline one: the shortened rows, or (they failed the
    # re-check) the unshortened ones
    final = deferred.path if later.path is None else later.path
    assert np.array_equal(final, inline.path)
    assert 0.0 < later.shorten_time_s <= later.total_time_s and later.checks > 0


def test_deferred_shortening_shortens() -> None:
    inline = plan_motion(PLANE, S2, G2, WALL_2D, seed=1)
    deferred = plan_motion(PLANE, S2, G2, WALL_2D, seed=1, defer_shortening=True)
    later = shorten_pending(PLANE, deferred.pending, WALL_2D)
    assert later.path is not None and np.array_equal(later.path, inline.path)
    assert path_length(PLANE, later.path) < 0.9 * path_length(PLANE, deferred.path)


def test_distinct_plan_seeds_shorten_on_distinct_seeds() -> None:
    seeds = {shortening_seed(s) for s in range(1000)}
    assert len(seeds) == 1000 and all(0 <= s < 2**31 - 1 for s in seeds)


def test_no_deferral_without_simplification_or_on_a_manifold() -> None:
    plain = plan_motion(PLANE, S2, G2, WALL_2D, seed=1, simplify=False, defer_shortening=True)
    assert plain.ok and plain.pending is None
    circle = JointSpace(("x", "y"), -np.ones(2) * 2, np.ones(2) * 2)
    on = plan_motion(circle, np.array([1.0, 0.0]), np.array([0.0, 1.0]), lambda q: None,
                     seed=1, constraint=lambda q: abs(float(np.hypot(*q)) - 1.0),
                     constraint_tol=1e-2, constraint_mode="project", defer_shortening=True)
    assert on.ok and on.pending is None


def test_rechecking_the_planners_path_is_lookups() -> None:
    """The re-check tests the points OMPL's motion validator tested on the path's
    edges, so an unshortened path costs (almost) no new validity calls."""
    calls = [0]

    def counting(q: np.ndarray) -> str | None:
        calls[0] += 1
        return WALL_7D(q)

    r = plan_motion(ARM, S7, G7, counting, seed=2, simplify=False)
    assert r.ok
    answered = r.checks  # every answer, remembered or not
    assert calls[0] < answered
    # the same plan without memory would have called the function for every answer;
    # the path's re-check alone tests this many configurations
    from hcsp.domains.manipulation.motion_paths import densify_checked, unwrap

    _, to_check = densify_checked(ARM, unwrap(ARM, r.path.copy()), resolution=0.02,
                                  max_step=0.05)
    assert answered - calls[0] >= 0.9 * len(to_check)
