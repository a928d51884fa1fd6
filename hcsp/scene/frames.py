"""Scrub frames: a node path of the trajectory tree as a dense sequence of full states.

The workbench's **Scrub** slider walks :func:`path_frames` of the solution (or
of the path root → selected node) and hands each :class:`Frame` to its scene
view; the Rerun recorder logs the solution's frames on a ``solution_time``
timeline.

* **manipulation**: every waypoint of every edge trajectory becomes a full
  state through ``world.with_group`` (held objects follow the hand); a
  virtual step (grasp, release) is one frame at its node's state. Times
  accumulate at :data:`hcsp.domains.manipulation.solution.SPEED` on the largest joint
  change, as the exported solution record does.
* **gates**: the point moves on straight lines between the edge's waypoints
  ``(x, p)`` (x is the wall index, p the position along the wall), cut into
  steps of at most :data:`GATE_STEP`; in-between frames carry a fractional
  ``"wall"`` part (the point's x). Each edge takes its trajectory's
  ``duration_s`` (a failed move, which has none, 1 s towards its sample).
* any other domain: one frame per node.

The frame that closes an edge is always the node's own state, so the last
frame of a path is exactly its last node's state.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from itertools import pairwise

import numpy as np

from hcsp.core.state import State
from hcsp.core.tree import Node, TrajectoryTree
from hcsp.scene.loader import Scene

#: largest change of the gate point's (x, p) between two frames (wall units).
GATE_STEP = 0.05


@dataclass(frozen=True)
class Frame:
    """One instant of a path being scrubbed.

    Attributes:
        t: time from the path's start (s).
        state: the full state shown at that instant.
        node_id: the tree node whose incoming edge this frame lies on (the
            root for the first frame).
        label: the action moving at that instant (the last name of the node's
            action path; ``"start"`` for the root).
    """

    t: float
    state: State
    node_id: int
    label: str


def _label(node: Node) -> str:
    if not node.action_path:
        return "start"
    name = node.action_path[-1]
    return f"{name} (failed)" if node.failed else name


def _gate_state(x: float, p: float) -> State:
    return State({"wall": [float(x)], "p": [float(p)]})


def _motion_rows(node: Node) -> np.ndarray | None:
    """Waypoints after the first of a moving edge, None for virtual or missing ones."""
    traj = node.trajectory
    if traj is None or traj.virtual or len(traj.waypoints) < 2:
        return None
    return traj.waypoints[1:]


def _manipulation_frames(scene: Scene, tree: TrajectoryTree, ids: Sequence[int]) -> list[Frame]:
    from hcsp.domains.manipulation.solution import SPEED

    world = scene.world
    state = tree[ids[0]].state
    frames = [Frame(0.0, state, ids[0], _label(tree[ids[0]]))]
    t = 0.0
    for node_id in ids[1:]:
        node = tree[node_id]
        label = _label(node)
        rows = _motion_rows(node)
        if rows is not None:
            group = node.trajectory.group  # type: ignore[union-attr]
            steps = np.abs(np.diff(rows, axis=0, prepend=state[group][None, :])).max(axis=1)
            times = t + np.cumsum(steps) / SPEED
            states = world.states_along(state, group, rows[:-1])
            frames += [Frame(tq, s, node_id, label)
                       for tq, s in zip(times[:-1].tolist(), states, strict=True)]
            t = float(times[-1])
        frames.append(Frame(t, node.state, node_id, label))
        state = node.state
    return frames


def _gate_point(state: State) -> np.ndarray | None:
    if "p" not in state.parts:
        return None
    return np.array([state.scalar("wall"), state.scalar("p")])


def _densify(pts: np.ndarray, step: float) -> tuple[np.ndarray, np.ndarray]:
    """Points along the polyline ``pts`` (k, 2) at most ``step`` apart per coordinate.

    Returns the points after the first (the last included) and the fraction
    of the polyline's length reached at each.
    """
    legs = np.diff(pts, axis=0)
    n = np.maximum(1, np.ceil(np.abs(legs).max(axis=1) / step)).astype(int)
    dense = np.vstack(
        [a + d * (np.arange(1, k + 1) / k)[:, None] for a, d, k in zip(pts, legs, n, strict=False)]
    )
    seg = np.linalg.norm(np.diff(np.vstack([pts[:1], dense]), axis=0), axis=1)
    total = float(seg.sum())
    frac = np.cumsum(seg) / total if total > 0 else np.ones(len(dense))
    return dense, frac


def _gate_frames(tree: TrajectoryTree, ids: Sequence[int]) -> list[Frame]:
    root = tree[ids[0]]
    start = root.state
    if _gate_point(start) is None and len(ids) > 1:
        traj = tree[ids[1]].trajectory
        if traj is not None and len(traj.waypoints):
            # the start set is the whole left edge: show the point the path leaves from
            start = start.with_parts(p=[float(traj.waypoints[0][1])])
    frames = [Frame(0.0, start, ids[0], _label(root))]
    t = 0.0
    for node_id in ids[1:]:
        node = tree[node_id]
        label = _label(node)
        traj = node.trajectory
        a, b = _gate_point(frames[-1].state), _gate_point(node.state)
        if traj is not None and not traj.virtual and len(traj.waypoints) >= 2:
            pts, duration = np.asarray(traj.waypoints[:, :2], dtype=float), traj.duration_s
        elif a is not None and b is not None:  # a failed move: towards its sample
            pts, duration = np.vstack([a, b]), 1.0
        else:
            pts, duration = None, 0.0
        if pts is not None:
            dense, frac = _densify(pts, GATE_STEP)
            for (x, p), f in zip(dense[:-1], frac[:-1], strict=True):
                frames.append(Frame(t + duration * float(f), _gate_state(x, p), node_id, label))
        t += duration
        frames.append(Frame(t, node.state, node_id, label))
    return frames


def path_frames(scene: Scene, tree: TrajectoryTree, node_ids: Sequence[int]) -> list[Frame]:
    """The frames along the node path ``node_ids`` (root first, each the parent of the next).

    With a planner running in another thread, call this under the session's
    lock: the manipulation frames run the world's forward kinematics (for
    held objects), which shares its pybullet client with the planner.

    Raises:
        ValueError: when ``node_ids`` is not a parent → child chain.
    """
    ids = [int(i) for i in node_ids]
    if not ids:
        return []
    for a, b in pairwise(ids):
        if tree[b].parent != a:
            raise ValueError(f"node {b} is not a child of node {a}: not a tree path")
    if scene.domain == "manipulation":
        return _manipulation_frames(scene, tree, ids)
    if scene.domain == "gates":
        return _gate_frames(tree, ids)
    return [Frame(float(i), tree[n].state, n, _label(tree[n])) for i, n in enumerate(ids)]
