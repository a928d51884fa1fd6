"""Checking a straight-line path against a validity function, at a stated resolution."""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np


def check_path(
    check: Callable[[np.ndarray], str | None], waypoints: np.ndarray, *, resolution: float = 0.02
) -> str | None:
    """Check the straight-line path through ``waypoints`` with ``check``.

    Args:
        check: validity function of one configuration: None when free, else a
            one-line reason.
        waypoints: shape (k, d) configurations (a 1-D array is k values of a
            one-joint group); taken literally, so an angle moves the numeric way.
        resolution: largest step of any single joint between checked
            configurations (rad or m). Each segment is cut into
            ``ceil(max |dq| / resolution)`` equal steps and every step's end is
            checked, plus the first waypoint.

    Returns:
        None when every checked configuration is free, else a reason naming the
        waypoint or segment, the fraction along it, and what ``check`` said.
    """
    if resolution <= 0:
        raise ValueError(f"resolution must be > 0, got {resolution}")
    W = np.asarray(waypoints, dtype=np.float64)
    if W.ndim == 1:
        W = W[:, None]
    if W.ndim != 2 or len(W) == 0:
        raise ValueError(f"waypoints need shape (k, d) with k >= 1, got {W.shape}")
    reason = check(W[0])
    if reason:
        return f"waypoint 0: {reason}"
    for i in range(len(W) - 1):
        a, b = W[i], W[i + 1]
        steps = max(1, math.ceil(float(np.max(np.abs(b - a))) / resolution))
        for k in range(1, steps + 1):
            reason = check(a + (b - a) * (k / steps))
            if reason:
                return f"segment {i} (waypoint {i} -> {i + 1}) at {k / steps:.2f}: {reason}"
    return None
