"""Geometry of the tree view: the tree as arrays, a tidy layout, the panel, picking.

Pure numpy, no viser scene calls, so a 10,000-node tree is laid out in about a
millisecond and the pieces are easy to test:

* :class:`TreeArrays` keeps an append-only numpy copy of the tree's structure
  (parent, depth, status, goal), topped up with only the nodes added since the
  last frame (tree nodes never change status once added);
* :func:`tidy_layout` places every node with a handful of vectorised passes,
  one per depth: ``depth`` downwards, ``order`` the centre of the node's span
  of leaves (leaves in depth-first order, children in creation order);
* :class:`Panel` maps a layout onto a plane in the world that faces the
  camera, left of the scene's bounding box as the camera sees it (root at the
  top, leaves spread to the right, depth going down);
* :func:`pick_nearest` finds the node nearest a click's ray and
  :func:`project_to_screen` where a node appears on a client's canvas.

All lengths are metres in the world frame.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from itertools import pairwise

import numpy as np
import viser.transforms as vtf

from hcsp.core.tree import EdgeStatus, TrajectoryTree

SUCCEEDED, FAILED, PENDING = 0, 1, 2
#: Status code of a placeholder child: an expansion on a worker (parallel search).
IN_FLIGHT = 3
_STATUS_CODE = {
    EdgeStatus.SUCCEEDED: SUCCEEDED,
    EdgeStatus.FAILED: FAILED,
    EdgeStatus.PENDING: PENDING,
}

#: Default direction from the scene towards the camera (world frame, +z up).
VIEW_DIRECTION = np.array([0.0, -0.92, 0.4])


class TreeArrays:
    """Append-only numpy mirror of a :class:`TrajectoryTree`'s structure.

    Call :meth:`sync` with the session lock held; it copies only new nodes
    (and starts over when handed a different tree, e.g. after a reset, or the
    tree was rewound: a refuted speculation of the shortening schedule).
    """

    def __init__(self, *, capacity: int = 1024) -> None:
        self._tree: TrajectoryTree | None = None
        self._rewinds = 0
        self.n = 0
        self._parent = np.zeros(capacity, dtype=np.int64)
        self._depth = np.zeros(capacity, dtype=np.int64)
        self._status = np.zeros(capacity, dtype=np.int8)
        self._goal = np.zeros(capacity, dtype=bool)

    def sync(self, tree: TrajectoryTree) -> bool:
        """Catch up with ``tree``; True when anything changed."""
        if tree is not self._tree or tree.rewinds != self._rewinds:
            self._tree, self.n, self._rewinds = tree, 0, tree.rewinds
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

    def with_in_flight(self, sources: Sequence[int]) -> TreeSnapshot:
        """This tree plus one placeholder child (status :data:`IN_FLIGHT`) of each
        source node in ``sources`` (an expansion on a worker), ids following the
        tree's own in the given order."""
        src = np.asarray(sources, dtype=np.int64)
        if not len(src):
            return self
        return TreeSnapshot(
            np.concatenate([self.parent, src]),
            np.concatenate([self.depth, self.depth[src] + 1]),
            np.concatenate([self.status, np.full(len(src), IN_FLIGHT, dtype=self.status.dtype)]),
            np.concatenate([self.goal, np.zeros(len(src), dtype=bool)]),
        )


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


@dataclass(frozen=True, eq=False)
class Panel:
    """The plane the tree is drawn on, facing the camera (world frame, metres).

    Attributes:
        origin: world position of the panel's top-left corner (the root's row).
        right: unit vector along which the leaves are spread (screen right).
        down: unit vector along which depth grows (screen down).
        width: extent along ``right``.
        height: extent along ``down``.
    """

    origin: np.ndarray
    right: np.ndarray
    down: np.ndarray
    width: float
    height: float

    @staticmethod
    def beside(
        lo: np.ndarray,
        hi: np.ndarray,
        *,
        view: np.ndarray = VIEW_DIRECTION,
        gap: float = 0.12,
    ) -> Panel:
        """A panel left of the box ``[lo, hi]`` as seen along ``view``, facing the viewer.

        ``view`` points from the scene towards the camera. The panel is as
        tall as the box looks (at least 1 m and half its apparent width),
        1.6 times as wide, ``gap`` (a fraction of both widths) to its left,
        and centred on it vertically.
        """
        right, up = screen_axes(view)
        lo, hi = np.asarray(lo, dtype=float), np.asarray(hi, dtype=float)
        corners = np.array([[x, y, z] for x in (lo[0], hi[0]) for y in (lo[1], hi[1])
                            for z in (lo[2], hi[2])])
        centre = (lo + hi) / 2
        r, u = (corners - centre) @ right, (corners - centre) @ up
        r_ext, u_ext = float(r.max() - r.min()), float(u.max() - u.min())
        height = max(u_ext, 0.5 * r_ext, 1.0)
        width = 1.6 * height
        left = float(r.min()) - gap * (r_ext + width) - width
        origin = centre + left * right + 0.5 * height * up
        return Panel(origin, right, -up, width, height)

    def plane(self, layout: TreeLayout) -> tuple[np.ndarray, np.ndarray]:
        """Panel coordinates ``(across, down)`` (m) of a layout's nodes."""
        across = layout.order / max(layout.leaves, 1) * self.width
        down = layout.depth / max(layout.max_depth, 1) * self.height
        return across, down

    def world(self, across: np.ndarray, down: np.ndarray) -> np.ndarray:
        """World points (..., 3) of panel coordinates (m)."""
        a, d = np.asarray(across, dtype=float), np.asarray(down, dtype=float)
        return self.origin + a[..., None] * self.right + d[..., None] * self.down

    def positions(self, layout: TreeLayout) -> np.ndarray:
        """World positions (N, 3) of a layout's nodes."""
        return self.world(*self.plane(layout))

    def corners(self) -> np.ndarray:
        """The panel's four corners (4, 3), top-left first, clockwise."""
        w, h = self.width * self.right, self.height * self.down
        return self.origin + np.array([np.zeros(3), w, w + h, h])


@dataclass(frozen=True)
class Edges:
    """A tree's edges drawn orthogonally, as world points (frame: the world, metres).

    Each parent has a *bar* just above its children's row, spanning them, and a
    vertical *connector* from where it leaves its own parent's bar (its *top*)
    down through it to its bar (its *foot*); a leaf's connector ends at the
    leaf. One segment per node and one per parent, however wide the tree:
    a software renderer pays per segment, so failed samples, which have no
    children, can go without any (:meth:`connectors` of the nodes you pick).

    Attributes:
        tops: (N, 3) where each node's connector starts (the root: itself).
        feet: (N, 3) the foot of each node's connector (a leaf: itself).
        bars: (K, 2, 3) one horizontal segment per parent.
        positions: (N, 3) the nodes.
    """

    tops: np.ndarray
    feet: np.ndarray
    bars: np.ndarray
    positions: np.ndarray

    @staticmethod
    def of(layout: TreeLayout, parent: np.ndarray, panel: Panel, *, drop: float = 0.06) -> Edges:
        """Edges for ``layout``; bars ``drop`` of the panel's height above their children
        (at most half a level)."""
        across, down = panel.plane(layout)
        n = len(parent)
        pos = panel.world(across, down)
        tops, feet = pos.copy(), pos.copy()
        if n < 2:
            return Edges(tops, feet, np.zeros((0, 2, 3)), pos)
        d = min(drop * panel.height, 0.5 * panel.height / max(layout.max_depth, 1))
        kids = np.arange(1, n)
        order = np.argsort(parent[kids], kind="stable")
        p_sorted = parent[kids][order]
        first = np.flatnonzero(np.r_[True, p_sorted[1:] != p_sorted[:-1]])
        parents = p_sorted[first]
        bar_down = down[kids][order][first] - d  # children of one parent share a depth
        x_kids = across[kids][order]
        lo = np.minimum(np.minimum.reduceat(x_kids, first), across[parents])
        hi = np.maximum(np.maximum.reduceat(x_kids, first), across[parents])
        feet[parents] = panel.world(across[parents], bar_down)
        bar_of = np.zeros(n)
        bar_of[parents] = bar_down
        tops[kids] = panel.world(across[kids], bar_of[parent[kids]])
        bars = np.stack([panel.world(lo, bar_down), panel.world(hi, bar_down)], axis=1)
        return Edges(tops, feet, bars, pos)

    def connectors(self, ids: np.ndarray) -> np.ndarray:
        """The vertical segments (M, 2, 3) of the nodes ``ids`` (the root's is its stem)."""
        ids = np.asarray(ids, dtype=np.int64)
        segs = np.stack([self.tops[ids], self.feet[ids]], axis=1)
        keep = np.any(segs[:, 0] != segs[:, 1], axis=1)  # a childless root has none
        return segs[keep]

    def path(self, ids: Sequence[int]) -> np.ndarray:
        """Segments along the node path ``ids`` (root first): per edge, the parent's
        stem to its bar, the bar to the child's top, the child's drop."""
        ids = np.asarray(ids, dtype=np.int64)
        if len(ids) < 2:
            return np.zeros((0, 2, 3))
        par, kid = ids[:-1], ids[1:]
        pts = [self.positions[par], self.feet[par], self.tops[kid], self.positions[kid]]
        segs = np.stack([np.stack([a, b], axis=1) for a, b in pairwise(pts)],
                        axis=1)
        return segs.reshape(-1, 2, 3)


def screen_axes(view: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Unit (right, up) vectors of a camera looking along ``-view`` with +z up."""
    v = np.asarray(view, dtype=float)
    v = v / np.linalg.norm(v)
    right = np.cross(-v, [0.0, 0.0, 1.0])
    if np.linalg.norm(right) < 1e-9:  # looking straight down
        right = np.array([1.0, 0.0, 0.0])
    right /= np.linalg.norm(right)
    return right, np.cross(right, -v)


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
