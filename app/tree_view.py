"""The trajectory tree drawn beside the world, with one scene node per layer.

A tree of 10,000 nodes must redraw many times a second, so nothing here loops
over nodes in Python per frame:

* :class:`TreeArrays` keeps an append-only numpy copy of the tree's structure
  (parent, depth, status, goal), topped up with only the nodes added since the
  last frame (tree nodes never change status once added);
* :func:`tidy_layout` places every node with a handful of vectorised passes,
  one per depth: ``depth`` downwards, ``order`` the centre of the node's span
  of leaves (leaves in depth-first order, children in creation order);
* :class:`TreeView` draws the result as one point cloud (nodes), one line
  segments node (edges), one for the solution path and one marker for the
  selected node, under the scene node ``/tree``.

Frames: the panel is a vertical plane (world x–z) to the left of the scene's
bounding box, root at the top, leaves spread along +x, depth going down −z.
All lengths are metres in the world frame.
"""

from __future__ import annotations

import threading
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import viser
import viser.transforms as vtf

from hcsp.core.tree import EdgeStatus, TrajectoryTree

SUCCEEDED, FAILED, PENDING = 0, 1, 2
_STATUS_CODE = {EdgeStatus.SUCCEEDED: SUCCEEDED, EdgeStatus.FAILED: FAILED, EdgeStatus.PENDING: PENDING}

#: RGB colours (uint8) by status code, as in the thesis's Fig. 5.1 (failed = red).
STATUS_COLORS = np.array([(45, 45, 45), (220, 40, 40), (165, 165, 165)], dtype=np.uint8)
SOLUTION_COLOR = np.array((20, 170, 70), dtype=np.uint8)
SELECTED_COLOR = np.array((30, 110, 255), dtype=np.uint8)

SHADINGS: tuple[str, ...] = ("none", "MCTS mean", "MCTS uncertainty")


class TreeArrays:
    """Append-only numpy mirror of a :class:`TrajectoryTree`'s structure.

    Call :meth:`sync` with the session lock held; it copies only new nodes
    (and starts over when handed a different tree, e.g. after a reset).
    """

    def __init__(self, *, capacity: int = 1024) -> None:
        self._tree: TrajectoryTree | None = None
        self.n = 0
        self._parent = np.zeros(capacity, dtype=np.int64)
        self._depth = np.zeros(capacity, dtype=np.int64)
        self._status = np.zeros(capacity, dtype=np.int8)
        self._goal = np.zeros(capacity, dtype=bool)

    def sync(self, tree: TrajectoryTree) -> bool:
        """Catch up with ``tree``; True when anything changed."""
        if tree is not self._tree:
            self._tree, self.n = tree, 0
        nodes = tree.nodes
        new = len(nodes) - self.n
        if new <= 0:
            return False
        if len(nodes) > len(self._parent):
            cap = max(len(nodes), 2 * len(self._parent))
            for name in ("_parent", "_depth", "_status", "_goal"):
                old = getattr(self, name)
                grown = np.zeros(cap, dtype=old.dtype)
                grown[: self.n] = old[: self.n]
                setattr(self, name, grown)
        fresh = nodes[self.n :]
        sl = slice(self.n, len(nodes))
        self._parent[sl] = [-1 if n.parent is None else n.parent for n in fresh]
        self._depth[sl] = [n.depth for n in fresh]
        self._status[sl] = [_STATUS_CODE[n.status] for n in fresh]
        self._goal[sl] = [n.is_goal for n in fresh]
        self.n = len(nodes)
        return True

    def snapshot(self) -> TreeSnapshot:
        """Copies of the arrays, safe to use after the lock is released."""
        n = self.n
        return TreeSnapshot(
            self._parent[:n].copy(),
            self._depth[:n].copy(),
            self._status[:n].copy(),
            self._goal[:n].copy(),
        )


@dataclass(frozen=True)
class TreeSnapshot:
    """A tree's structure as arrays indexed by node id (root 0, parent −1)."""

    parent: np.ndarray
    depth: np.ndarray
    status: np.ndarray
    goal: np.ndarray

    def __len__(self) -> int:
        return len(self.parent)


@dataclass(frozen=True)
class TreeLayout:
    """Where each node sits, in layout units.

    Attributes:
        order: centre of the node's span of leaves, in [0, leaves].
        depth: edges from the root.
        leaves: number of leaves (the width of the layout).
        max_depth: the deepest node's depth.
    """

    order: np.ndarray
    depth: np.ndarray
    leaves: int
    max_depth: int


def tidy_layout(parent: np.ndarray, depth: np.ndarray) -> TreeLayout:
    """A tidy tree layout: each leaf its own slot, each parent centred over its leaves.

    Leaves are numbered in depth-first order with children in id (creation)
    order, so subtrees never overlap. Cost: a few numpy passes per depth.
    """
    n = len(parent)
    depth = np.asarray(depth, dtype=np.int64)
    if n == 0:
        return TreeLayout(np.zeros(0), depth, 0, 0)
    kids = parent[1:]
    has_child = np.zeros(n, dtype=bool)
    has_child[kids] = True
    leaves = (~has_child).astype(np.float64)
    by_depth = np.argsort(depth, kind="stable")
    bounds = np.searchsorted(depth[by_depth], np.arange(int(depth.max()) + 2))
    levels = [by_depth[bounds[d] : bounds[d + 1]] for d in range(len(bounds) - 1)]
    # leaves under each node, bottom-up one depth at a time
    for ids in reversed(levels[1:]):
        leaves += np.bincount(parent[ids], weights=leaves[ids], minlength=n)
    # leaves of the earlier siblings of each node (children grouped by parent, in id order)
    sib = np.argsort(kids, kind="stable") + 1
    counts = leaves[sib]
    before = np.cumsum(counts) - counts
    first = np.r_[True, parent[sib][1:] != parent[sib][:-1]]
    group_start = np.maximum.accumulate(np.where(first, np.arange(len(sib)), 0))
    offset = np.zeros(n)
    offset[sib] = before - before[group_start]
    # first leaf slot of each node, top-down
    start = np.zeros(n)
    for ids in levels[1:]:
        start[ids] = start[parent[ids]] + offset[ids]
    return TreeLayout(start + leaves / 2.0, depth, int(leaves[0]), int(depth.max()))


@dataclass(frozen=True)
class Panel:
    """The vertical plane the tree is drawn on (world frame, metres).

    Attributes:
        origin: world position of the panel's top-left corner (the root's row).
        width: extent along +x (the leaves).
        height: extent along −z (the depths).
    """

    origin: np.ndarray
    width: float
    height: float

    @staticmethod
    def beside(lo: np.ndarray, hi: np.ndarray, *, gap: float = 0.4) -> Panel:
        """A panel left of the box ``[lo, hi]``, as tall as it (at least 1 m), 1.6x as wide."""
        lo, hi = np.asarray(lo, dtype=float), np.asarray(hi, dtype=float)
        size = float(max(np.max(hi - lo), 1.0))
        height = max(float(hi[2] - lo[2]), 0.6 * size, 1.0)
        width = 1.6 * height
        origin = np.array([lo[0] - gap * size - width, 0.5 * (lo[1] + hi[1]), lo[2] + height])
        return Panel(origin, width, height)

    def positions(self, layout: TreeLayout) -> np.ndarray:
        """World positions (N, 3) of a layout's nodes."""
        n = len(layout.order)
        pos = np.empty((n, 3))
        pos[:, 0] = self.origin[0] + layout.order / max(layout.leaves, 1) * self.width
        pos[:, 1] = self.origin[1]
        pos[:, 2] = self.origin[2] - layout.depth / max(layout.max_depth, 1) * self.height
        return pos


def colormap(values: np.ndarray) -> np.ndarray:
    """Values in [0, 1] to RGB uint8 on a viridis-like ramp (NaN: grey)."""
    stops = np.array([0.0, 0.35, 0.7, 1.0])
    rgb = np.array([(68, 1, 84), (49, 104, 142), (53, 183, 121), (253, 231, 37)], dtype=float)
    v = np.clip(np.nan_to_num(values, nan=0.0), 0.0, 1.0)
    out = np.stack([np.interp(v, stops, rgb[:, c]) for c in range(3)], axis=1)
    out[np.isnan(values)] = STATUS_COLORS[PENDING]
    return out.astype(np.uint8)


def policy_shading(policy: object, n: int, mode: str) -> np.ndarray | None:
    """Per-node values in [0, 1] to shade by (call under the session lock).

    ``"MCTS mean"`` is the posterior mean μ, ``"MCTS uncertainty"`` the
    standard deviation σ scaled by its maximum. None when ``mode`` is
    ``"none"`` or the policy keeps no such statistics (not MCTS).
    """
    index = getattr(policy, "index", None)
    if mode == "none" or index is None or not hasattr(index, "mu"):
        return None
    size = min(int(index.size), n)
    values = np.full(n, np.nan)
    if mode == SHADINGS[1]:
        values[:size] = index.mu[:size]
    elif mode == SHADINGS[2]:
        sigma = np.asarray(index.sigma[:size], dtype=float)
        top = float(sigma.max()) if size else 0.0
        values[:size] = sigma / top if top > 0 else sigma
    else:
        raise ValueError(f"unknown shading {mode!r} (known: {', '.join(SHADINGS)})")
    return values


def node_colors(
    snap: TreeSnapshot, solution: Sequence[int], shade: np.ndarray | None = None
) -> np.ndarray:
    """RGB (N, 3) uint8: by status (or ``shade`` for non-failed nodes), solution in green."""
    colors = STATUS_COLORS[snap.status]
    if shade is not None:
        ok = snap.status != FAILED
        colors[ok] = colormap(shade[ok])
    colors[snap.goal] = SOLUTION_COLOR
    if len(solution):
        colors[np.asarray(solution, dtype=np.int64)] = SOLUTION_COLOR
    return colors


def pick_nearest(
    points: np.ndarray,
    origin: np.ndarray,
    direction: np.ndarray,
    *,
    angle_tol: float = 0.015,
    radius: float = 0.0,
) -> int | None:
    """Index of the point nearest a ray, or None when none is close enough.

    A point is a candidate when it lies in front of ``origin`` and within
    ``angle_tol`` radians of the ray as seen from its origin, or within
    ``radius`` metres of the ray; the smallest angle wins.
    """
    if len(points) == 0:
        return None
    d = np.asarray(direction, dtype=float)
    d = d / np.linalg.norm(d)
    v = points - np.asarray(origin, dtype=float)
    t = v @ d
    perp = np.linalg.norm(v - t[:, None] * d, axis=1)
    angle = np.where(t > 1e-9, perp / np.maximum(t, 1e-9), np.inf)
    ok = (t > 1e-9) & ((angle <= angle_tol) | (perp <= radius))
    if not ok.any():
        return None
    return int(np.flatnonzero(ok)[np.argmin(angle[ok])])


def project_to_screen(
    point: np.ndarray,
    *,
    position: np.ndarray,
    wxyz: np.ndarray,
    fov: float,
    width: float,
    height: float,
) -> tuple[float, float] | None:
    """Pixel (x right, y down) of a world point in a pinhole camera.

    The camera follows viser's (OpenCV) convention: ``wxyz`` and ``position``
    are the camera-to-world rotation and translation, +z looks forward, +y is
    down; ``fov`` is the vertical field of view in radians. None when the
    point is behind the camera or off the ``width`` x ``height`` canvas.
    """
    R = vtf.SO3(np.asarray(wxyz, dtype=float)).as_matrix()
    p = R.T @ (np.asarray(point, dtype=float) - np.asarray(position, dtype=float))
    if p[2] <= 1e-9:
        return None
    f = 0.5 * height / np.tan(0.5 * fov)
    x = 0.5 * width + f * p[0] / p[2]
    y = 0.5 * height + f * p[1] / p[2]
    if not (0.0 <= x < width and 0.0 <= y < height):
        return None
    return float(x), float(y)


class TreeView:
    """Draws a tree snapshot under ``root`` with batched primitives.

    Args:
        server: the viser server (the drawing is shared by every client).
        root: scene node name of the tree's layers.

    Keyword Args:
        edge_px: edge thickness in screen pixels.
        solution_px: thickness of the solution path's edges.
    """

    def __init__(
        self,
        server: viser.ViserServer,
        *,
        root: str = "/tree",
        edge_px: float = 1.5,
        solution_px: float = 4.0,
    ) -> None:
        self.server = server
        self.root = root
        self.edge_px = edge_px
        self.solution_px = solution_px
        self.panel = Panel.beside(np.array([-1.0, -1.0, 0.0]), np.array([1.0, 1.0, 1.0]))
        self._lock = threading.Lock()
        self._positions = np.zeros((0, 3))
        self._point_size = 0.02
        self._handles: dict[str, viser.SceneNodeHandle] = {}
        self._key: tuple | None = None

    def place(self, lo: np.ndarray, hi: np.ndarray) -> None:
        """Move the panel beside the world box ``[lo, hi]`` (redrawn on the next update)."""
        self.panel = Panel.beside(lo, hi)
        self._key = None

    def node_position(self, node_id: int) -> np.ndarray:
        """World position (metres) of a drawn node; KeyError if not drawn."""
        pos = self._positions
        if not 0 <= node_id < len(pos):
            raise KeyError(f"node {node_id} is not drawn")
        return pos[node_id].copy()

    @property
    def size(self) -> int:
        """Number of nodes drawn."""
        return len(self._positions)

    def pick(self, origin: np.ndarray, direction: np.ndarray) -> int | None:
        """The drawn node nearest the ray, within a few pixels' angle or a point's size."""
        return pick_nearest(self._positions, origin, direction, radius=self._point_size)

    def update(
        self,
        snap: TreeSnapshot,
        *,
        solution: Sequence[int] = (),
        selected: int | None = None,
        shade: np.ndarray | None = None,
        shade_key: object = None,
    ) -> bool:
        """Redraw when anything differs from the last call; True when it sent something.

        ``shade_key`` identifies the shading values (e.g. the session version)
        so equal keys skip the redraw.
        """
        key = (len(snap), tuple(solution), selected, shade_key if shade is not None else None,
               id(self.panel))
        if key == self._key:
            return False
        layout = tidy_layout(snap.parent, snap.depth)
        pos = self.panel.positions(layout)
        colors = node_colors(snap, solution, shade)
        point_size = float(np.clip(self.panel.width / max(layout.leaves, 1) * 0.6,
                                   0.004 * self.panel.width, 0.025 * self.panel.width))
        kids = np.arange(1, len(snap))
        segs = np.stack([pos[snap.parent[kids]], pos[kids]], axis=1).astype(np.float32)
        seg_colors = np.repeat(STATUS_COLORS[snap.status[kids]][:, None, :], 2, axis=1)
        sol = np.asarray(solution, dtype=np.int64)
        sol_segs = np.stack([pos[sol[:-1]], pos[sol[1:]]], axis=1).astype(np.float32)
        sel = pos[[selected]] if selected is not None and 0 <= selected < len(pos) else None
        with self.server.atomic():
            self._set_points("nodes", pos, colors, point_size)
            self._set_lines("edges", segs, seg_colors, self.edge_px)
            self._set_lines("solution", sol_segs, SOLUTION_COLOR, self.solution_px)
            self._set_points("selected", sel, SELECTED_COLOR, 2.5 * point_size, shape="circle")
        with self._lock:
            self._positions, self._point_size = pos, point_size
        self._key = key
        return True

    def remove(self) -> None:
        """Take the tree's scene nodes away."""
        for handle in self._handles.values():
            handle.remove()
        self._handles.clear()
        self._key = None

    # -- drawing helpers ---------------------------------------------------------

    def _set_points(
        self,
        name: str,
        points: np.ndarray | None,
        colors: np.ndarray,
        size: float,
        *,
        shape: str = "circle",
    ) -> None:
        handle = self._handles.get(name)
        if points is None or len(points) == 0:
            if handle is not None:
                handle.visible = False
            return
        pts = np.asarray(points, dtype=np.float32)
        if handle is None:
            self._handles[name] = self.server.scene.add_point_cloud(
                f"{self.root}/{name}", pts, colors, point_size=size, point_shape=shape,
                precision="float32", point_shading="flat",
            )
            return
        assert isinstance(handle, viser.PointCloudHandle)
        handle.points = pts
        handle.colors = np.broadcast_to(np.asarray(colors, dtype=np.uint8), pts.shape).copy()
        handle.point_size = size
        handle.visible = True

    def _set_lines(self, name: str, segs: np.ndarray, colors: np.ndarray, px: float) -> None:
        handle = self._handles.get(name)
        if len(segs) == 0:
            if handle is not None:
                handle.visible = False
            return
        colors = np.broadcast_to(np.asarray(colors, dtype=np.uint8), segs.shape).copy()
        if handle is None:
            self._handles[name] = self.server.scene.add_line_segments(
                f"{self.root}/{name}", segs, colors, thickness=px, thickness_units="screen"
            )
            return
        assert isinstance(handle, viser.LineSegmentsHandle)
        handle.points = segs
        handle.colors = colors
        handle.visible = True
