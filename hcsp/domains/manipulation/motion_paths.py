"""Joint-space path geometry for :mod:`hcsp.domains.manipulation.motion` (no OMPL).

Paths are float arrays of shape ``(k, dof)``; for an se2 space the columns are
``(x, y, theta)`` (m, m, rad) and theta is an angle, compared mod 2*pi.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Callable
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from hcsp.domains.manipulation.motion import JointSpace

TWO_PI = 2.0 * math.pi
_SHRINK = 1.0 - 1e-9  # keeps float rounding from pushing a step past its limit


def as_path(space: JointSpace, path: object) -> np.ndarray:
    """A float copy of ``path``, checked to be ``(k >= 1, dof)`` (else ValueError)."""
    arr = np.array(path, dtype=float)
    if arr.ndim != 2 or arr.shape[1] != space.dof or len(arr) == 0:
        raise ValueError(f"path must have shape (k >= 1, {space.dof}), got {arr.shape}")
    return arr


def unwrap(space: JointSpace, path: np.ndarray) -> np.ndarray:
    """se2, in place: each theta moved by a multiple of 2*pi to within pi of the previous row's."""
    if space.kind == "se2":
        for i in range(1, len(path)):
            k = round((path[i - 1, 2] - path[i, 2]) / TWO_PI)
            if k:
                path[i, 2] += k * TWO_PI
    return path


def interpolate(space: JointSpace, path: np.ndarray, *, max_step: float) -> np.ndarray:
    """``path`` (k, dof) densified linearly so no joint moves more than ``max_step`` per row.

    Waypoints are kept exactly. For se2, theta is first unwrapped (each
    waypoint's theta replaced by its representative mod 2*pi nearest the
    previous row's, i.e. shortest rotations), so the output is continuous and
    starts at ``path[0]``'s theta. Returns ``(m, dof)``, ``m >= k``.
    """
    if not max_step > 0:
        raise ValueError(f"max_step must be > 0, got {max_step}")
    pts = unwrap(space, as_path(space, path))
    rows = [pts[:1]]
    for a, b in itertools.pairwise(pts):
        n = max(1, math.ceil(float(np.max(np.abs(b - a))) / (max_step * _SHRINK)))
        if n > 1:
            rows.append(a + (b - a) * (np.arange(1, n, dtype=float)[:, None] / n))
        rows.append(b[None])
    return np.concatenate(rows)


def path_length(space: JointSpace, path: np.ndarray) -> float:
    """Sum of the Euclidean norms of consecutive row differences (rad and/or m, mixed).

    For se2, theta differences are the shortest rotations (1 rad counts as 1 m).
    """
    pts = unwrap(space, as_path(space, path))
    return float(np.sum(np.linalg.norm(np.diff(pts, axis=0), axis=1)))


def check_count(space: JointSpace, a: np.ndarray, b: np.ndarray, resolution: float) -> int:
    """Segments OMPL's motion validator cuts edge ``a -> b`` into (see ``build_problem``).

    Real: ``ceil(|b - a|_2 / resolution)``; se2: the larger of the xy-distance's
    and the rotation's count. Either way no joint moves more than
    ``resolution`` between checked points.
    """
    d = b - a
    if space.kind == "se2":
        n = max(math.ceil(math.hypot(d[0], d[1]) / resolution), math.ceil(abs(d[2]) / resolution))
    else:
        n = math.ceil(float(np.linalg.norm(d)) / resolution)
    return max(1, n)


def densify_checked(
    space: JointSpace, waypoints: np.ndarray, *, resolution: float, max_step: float
) -> tuple[np.ndarray, np.ndarray]:
    """``(rows, checks)``: the output path and every configuration to re-check.

    For each waypoint edge, ``checks`` holds the points OMPL's motion validator
    tested (fractions ``j / n``, ``n = check_count(...)``) plus the waypoints,
    start and goal excluded. ``rows`` takes every ``m``-th of those points with
    the largest ``m`` that keeps each joint's step within ``max_step``, so
    every row was checked; only if ``max_step`` is finer than the check grid are
    extra rows made, and they are added to ``checks``. ``waypoints`` must be
    unwrapped (se2). Shapes ``(r, dof)`` and ``(c, dof)``.
    """
    rows: list[np.ndarray] = [waypoints[:1]]
    checks: list[np.ndarray] = []
    for a, b in itertools.pairwise(waypoints):
        n = check_count(space, a, b, resolution)
        span = float(np.max(np.abs(b - a)))
        t_grid = np.arange(1, n, dtype=float) / n
        grid = a + (b - a) * t_grid[:, None]
        checks.append(grid)
        m = math.floor(max_step * _SHRINK * n / span) if span > 0 else n
        if m >= 1:
            rows.append(grid[m - 1 :: m])
        else:  # output finer than the check grid: extra rows, checked too
            n_out = math.ceil(span / (max_step * _SHRINK))
            extra = a + (b - a) * (np.arange(1, n_out, dtype=float)[:, None] / n_out)
            rows.append(extra)
            checks.append(extra)
        rows.append(b[None])
        checks.append(b[None])
    checks.pop()  # the goal (checked before planning)
    return np.concatenate(rows), (
        np.concatenate(checks) if checks else np.empty((0, space.dof), dtype=float)
    )


def first_invalid(checks: np.ndarray, reason_of: Callable[[np.ndarray], str | None]) -> str:
    """ "" if ``reason_of`` accepts every row of ``checks``, else the first reason and where."""
    for q in checks:
        bad = reason_of(q)
        if bad is not None:
            return f"{bad} at q = {np.array2string(q, precision=4, max_line_width=10**6)}"
    return ""
