"""The gate world drawn in 3-D: wall ``i`` stands at ``x = i`` along ``y = p · WALL_LENGTH``.

Shared by the workbench's scene view and the Rerun recorder, so both draw
the same world: the blocked stretches of each wall as boxes, its openings as
floor segments, the start set as the segment at ``x = 0``, and a state's
point ``(wall, p)`` just above the walls.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from hcsp.core.state import State
from hcsp.domains.gates import GateWorld

#: a wall's length (m per unit of p), its height and thickness, the points' height (m).
WALL_LENGTH = 3.0
WALL_HEIGHT = 0.15
WALL_THICKNESS = 0.05
POINT_Z = WALL_HEIGHT + 0.03  # above the walls, so failed samples show
FLOOR_Z = 0.002


def blocked_boxes(world: GateWorld) -> tuple[np.ndarray, np.ndarray]:
    """The walls' blocked stretches as boxes: centres ``(k, 3)`` and full sizes ``(k, 3)`` (m)."""
    centres, sizes = [], []
    for i, ops in enumerate(world.openings, start=1):
        ops = ops[np.argsort(ops[:, 0])]
        edges = np.concatenate([[0.0], ops.ravel(), [1.0]])
        for lo, hi in edges.reshape(-1, 2):  # the blocked stretches between openings
            if hi - lo > 1e-9:
                centres.append((i, (lo + hi) / 2 * WALL_LENGTH, WALL_HEIGHT / 2))
                sizes.append((WALL_THICKNESS, (hi - lo) * WALL_LENGTH, WALL_HEIGHT))
    return np.reshape(centres, (-1, 3)).astype(float), np.reshape(sizes, (-1, 3)).astype(float)


def opening_segments(world: GateWorld) -> np.ndarray:
    """Every opening as a floor segment, ``(k, 2, 3)`` (m)."""
    segs = [
        [(i, lo * WALL_LENGTH, FLOOR_Z), (i, hi * WALL_LENGTH, FLOOR_Z)]
        for i, ops in enumerate(world.openings, start=1)
        for lo, hi in ops
    ]
    return np.reshape(segs, (-1, 2, 3)).astype(float)


def start_segment() -> np.ndarray:
    """The start set (the whole left edge), ``(1, 2, 3)`` (m)."""
    return np.array([[(0.0, 0.0, FLOOR_Z), (0.0, WALL_LENGTH, FLOOR_Z)]])


def gate_point(state: State) -> np.ndarray | None:
    """A state's ``(wall, p)``; None for the root, whose start is the whole left edge."""
    if "p" not in state.parts:
        return None
    return np.array([state.scalar("wall"), state.scalar("p")])


def gate_points(states: Sequence[State]) -> tuple[np.ndarray, np.ndarray]:
    """:func:`gate_point` of many states: which have one (bool ``(n,)``) and their
    ``(wall, p)`` rows ``(k, 2)``, in order."""
    have = np.array(["p" in s.parts for s in states], dtype=bool).reshape(len(states))
    points = np.array([(s["wall"][0], s["p"][0]) for s, h in zip(states, have.tolist(),
                                                                   strict=True) if h],
                      dtype=float).reshape(-1, 2)
    return have, points


def gate_xyz(points: np.ndarray) -> np.ndarray:
    """World points ``(k, 3)`` of gate points ``(k, 2)`` of ``(wall, p)``."""
    points = np.reshape(np.asarray(points, dtype=float), (-1, 2))
    return np.column_stack(
        [points[:, 0], points[:, 1] * WALL_LENGTH, np.full(len(points), POINT_Z)]
    )
