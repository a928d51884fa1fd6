"""The trajectory tree drawn beside the world, one scene node per colour layer.

Every node belongs to exactly one *layer* (:func:`assign_layers`): succeeded,
failed (red, as in the thesis's Fig. 5.1), pending, in flight (orange: an
expansion on a worker in parallel search, drawn as a placeholder child of its
source with a dashed orange edge), the solution path (green),
or, with **Shading** on, one of :data:`SHADE_BINS` bins of the policy's μ or
σ. Each layer is one point cloud of one colour, each edge status one line
segments node of one colour, plus a thicker line for the solution path, a
ring on the node inspected and magenta rings on the nodes a Failures row
selected — about a dozen scene nodes whatever the tree's
size. Beyond ``thin_above`` nodes, each layer draws one point per cell half a
point wide (:func:`thinned`): points drawn on top of each other show nothing
more, and the browser pays for every one of them on every frame (picking still
uses every node). Edges are drawn orthogonally (:class:`hcsp_app.tree_layout.Edges`: a bar
per parent, one vertical connector per node), and failed samples lose their
connectors beyond ``failed_edges`` of them: a software renderer (headless
chromium) pays per segment. A redraw sends only new point
arrays: layer colours never change, so the browser never rebuilds a material
(viser's client makes a new one when a point cloud's colours change, which
costs more than the points in a software renderer).

The geometry (layout, panel, picking, projection) is :mod:`hcsp_app.tree_layout`.
"""

from __future__ import annotations

import threading
from collections.abc import Sequence
from typing import Literal

import numpy as np
import viser

from hcsp.core.policy import Policy
from hcsp_app.layers import Layer
from hcsp_app.tree_layout import (
    FAILED,
    IN_FLIGHT,
    PENDING,
    SUCCEEDED,
    VIEW_DIRECTION,
    Edges,
    Panel,
    TreeSnapshot,
    pick_nearest,
    tidy_layout,
)

SHADINGS: tuple[str, ...] = ("none", "MCTS mean", "MCTS uncertainty")
#: How many colours shading uses (each is one point cloud).
SHADE_BINS = 8

#: RGB colours (uint8) by status code: succeeded, failed (red, Fig. 5.1), pending,
#: in flight (orange: on a worker, parallel search).
STATUS_COLORS = np.array([(45, 45, 45), (220, 40, 40), (165, 165, 165), (250, 140, 0)],
                         dtype=np.uint8)
SOLUTION_COLOR = np.array((20, 170, 70), dtype=np.uint8)
SELECTED_COLOR = np.array((30, 110, 255), dtype=np.uint8)
#: the nodes a Failures row selected (a ring each, under the inspected node's)
HIGHLIGHT_COLOR = np.array((255, 0, 200), dtype=np.uint8)
SOLUTION_LAYER = 4
#: Dashes per in-flight edge (each connector is cut into this many segments).
DASHES = 5


def colormap(values: np.ndarray) -> np.ndarray:
    """Values in [0, 1] to RGB uint8 on a viridis-like ramp."""
    stops = np.array([0.0, 0.35, 0.7, 1.0])
    rgb = np.array([(68, 1, 84), (49, 104, 142), (53, 183, 121), (253, 231, 37)], dtype=float)
    v = np.clip(np.asarray(values, dtype=float), 0.0, 1.0)
    return np.stack([np.interp(v, stops, rgb[:, c]) for c in range(3)], axis=-1).astype(np.uint8)


#: Colour of each layer: the four statuses, the solution, then the shading bins.
LAYER_COLORS = np.vstack(
    [STATUS_COLORS, SOLUTION_COLOR, colormap((np.arange(SHADE_BINS) + 0.5) / SHADE_BINS)]
)


def policy_shading(policy: Policy, n: int, mode: str) -> np.ndarray | None:
    """Per-node values in [0, 1] to shade by (call under the session lock).

    ``"MCTS mean"`` is the posterior mean μ, ``"MCTS uncertainty"`` the
    standard deviation σ scaled by its maximum; NaN for nodes without one.
    None when ``mode`` is ``"none"`` or the policy keeps no such statistics.
    """
    if mode not in SHADINGS:
        raise ValueError(f"unknown shading {mode!r} (known: {', '.join(SHADINGS)})")
    arrays = policy.value_arrays() if mode != "none" else None
    if arrays is None:
        return None
    mu, sigma = arrays
    size = min(len(mu), n)
    values = np.full(n, np.nan)
    if mode == SHADINGS[1]:
        values[:size] = mu[:size]
    else:
        sig = np.asarray(sigma[:size], dtype=float)
        top = float(sig.max()) if size else 0.0
        values[:size] = sig / top if top > 0 else sig
    return values


def assign_layers(
    snap: TreeSnapshot, solution: Sequence[int], shade: np.ndarray | None = None
) -> np.ndarray:
    """Layer index of every node (see :data:`LAYER_COLORS`).

    By status; with ``shade`` (one value per node of the tree; placeholders
    beyond it keep their status), non-failed nodes with a value go to a
    shading bin instead; goal nodes and the solution path always to the
    solution layer.
    """
    layers = snap.status.astype(np.int64)
    if shade is not None:
        if len(shade) < len(snap):
            shade = np.concatenate([shade, np.full(len(snap) - len(shade), np.nan)])
        ok = (snap.status != FAILED) & (snap.status != IN_FLIGHT) & np.isfinite(shade)
        bins = np.clip((np.nan_to_num(shade) * SHADE_BINS).astype(np.int64), 0, SHADE_BINS - 1)
        layers[ok] = SOLUTION_LAYER + 1 + bins[ok]
    layers[snap.goal] = SOLUTION_LAYER
    if len(solution):
        layers[np.asarray(solution, dtype=np.int64)] = SOLUTION_LAYER
    return layers


def node_colors(
    snap: TreeSnapshot, solution: Sequence[int], shade: np.ndarray | None = None
) -> np.ndarray:
    """RGB (N, 3) uint8 of every node as drawn."""
    return LAYER_COLORS[assign_layers(snap, solution, shade)]


def thinned(across: np.ndarray, down: np.ndarray, group: np.ndarray, cell: float) -> np.ndarray:
    """Mask of the nodes to draw: the first of each ``group`` in each square cell.

    ``across``, ``down``: (N,) panel coordinates (m); ``group``: (N,) int layer
    or status of each node; ``cell``: the cell's side (m, > 0). Every node left
    out lies within ``cell * sqrt(2)`` of a drawn node of its group.
    """
    a = np.floor(np.asarray(across, dtype=float) / cell).astype(np.int64)
    d = np.floor(np.asarray(down, dtype=float) / cell).astype(np.int64)
    g = np.asarray(group, dtype=np.int64)
    keys = np.stack([g, d, a], axis=1)
    _, first = np.unique(keys, axis=0, return_index=True)
    keep = np.zeros(len(g), dtype=bool)
    keep[first] = True
    return keep


def dashed(segments: np.ndarray, dashes: int) -> np.ndarray:
    """Each segment of ``segments`` (M, 2, 3) cut into ``dashes`` dashes with gaps
    between them: (M * dashes, 2, 3), every dash 60 % of its share of the length."""
    segs = np.asarray(segments, dtype=float).reshape(-1, 2, 3)
    if not len(segs) or dashes <= 1:
        return segs
    a, d = segs[:, None, 0, :], (segs[:, 1, :] - segs[:, 0, :])[:, None, :]
    t0 = (np.arange(dashes) / dashes)[None, :, None]
    t1 = t0 + 0.6 / dashes
    return np.stack([a + t0 * d, a + t1 * d], axis=2).reshape(-1, 2, 3)


class TreeView:
    """Draws a tree snapshot under ``root`` with batched primitives.

    Args:
        server: the viser server (the drawing is shared by every client).
        root: scene node name of the tree's layers.

    Keyword Args:
        edge_px: edge thickness in screen pixels.
        solution_px: thickness of the solution path's edges.
        failed_edges: failed samples get a red connector while there are at most
            this many; beyond, they are red points under their parent's bar
            only (a software renderer pays for each segment about ten times
            what it pays for a point).
        thin_above: trees with more nodes draw one point per layer and half-point
            cell (:func:`thinned`), and one connector per status and cell.
    """

    def __init__(
        self,
        server: viser.ViserServer,
        *,
        root: str = "/tree",
        edge_px: float = 1.2,
        solution_px: float = 4.0,
        failed_edges: int = 2000,
        thin_above: int = 4000,
    ) -> None:
        self.server = server
        self.root = root
        self.edge_px = edge_px
        self.solution_px = solution_px
        self.failed_edges = failed_edges
        self.thin_above = thin_above
        self.panel = Panel.beside(np.array([-1.0, -1.0, 0.0]), np.array([1.0, 1.0, 1.0]))
        self._lock = threading.Lock()
        self._positions = np.zeros((0, 3))
        self._edges: Edges | None = None
        self._point_size = 0.02
        self._real = 0  # drawn nodes that are the tree's (the rest are in flight)
        self._handles: dict[str, Layer] = {}
        self._key: tuple | None = None

    def place(self, lo: np.ndarray, hi: np.ndarray, *, view: np.ndarray = VIEW_DIRECTION) -> None:
        """Move the panel beside the world box ``[lo, hi]`` seen along ``view`` (see
        :meth:`Panel.beside`); it is redrawn on the next update."""
        self.panel = Panel.beside(lo, hi, view=view)
        self._key = None

    def node_position(self, node_id: int) -> np.ndarray:
        """World position (metres) of a drawn node; KeyError if not drawn."""
        pos = self._positions
        if not 0 <= node_id < len(pos):
            raise KeyError(f"node {node_id} is not drawn")
        return pos[node_id].copy()

    def edge_points(self, parent: int, child: int) -> np.ndarray:
        """World points (4, 3) (metres) of the drawn edge ``parent`` → ``child``: the
        parent, the foot of its connector on its bar, the child's top on that bar, the
        child. KeyError if not drawn."""
        with self._lock:
            edges = self._edges
        if edges is None or not (0 <= parent < len(edges.positions)
                                 and 0 <= child < len(edges.positions)):
            raise KeyError(f"edge {parent} → {child} is not drawn")
        return np.stack([edges.positions[parent], edges.feet[parent], edges.tops[child],
                         edges.positions[child]])

    @property
    def point_size(self) -> float:
        """Diameter of a drawn node (metres)."""
        return self._point_size

    @property
    def size(self) -> int:
        """Number of the tree's nodes drawn (in-flight placeholders not counted)."""
        return self._real

    @property
    def in_flight(self) -> int:
        """Number of in-flight placeholders drawn (ids from :attr:`size` on)."""
        return len(self._positions) - self._real

    def pick(self, origin: np.ndarray, direction: np.ndarray) -> int | None:
        """The tree node nearest the ray, within a few pixels' angle or a point's size
        (placeholders of expansions in flight are not nodes yet: never picked)."""
        with self._lock:
            pos, radius, real = self._positions, self._point_size, self._real
        return pick_nearest(pos[:real], origin, direction, radius=radius)

    def update(
        self,
        snap: TreeSnapshot,
        *,
        solution: Sequence[int] = (),
        selected: int | None = None,
        shade: np.ndarray | None = None,
        shade_key: object = None,
        in_flight: Sequence[int] = (),
        highlighted: Sequence[int] = (),
    ) -> bool:
        """Redraw when anything differs from the last call; True when it sent something.

        ``shade_key`` identifies the shading values (e.g. the session version)
        so equal keys skip the redraw. ``in_flight`` holds the source node of each
        expansion on a worker: each is drawn as an orange placeholder child with
        a dashed orange edge (ids ``len(snap)``, ``len(snap) + 1``, ... in order).
        """
        key = (len(snap), tuple(solution), selected,
               shade_key if shade is not None else None, self.panel, tuple(in_flight),
               tuple(highlighted))
        if key == self._key:
            return False
        real = len(snap)
        snap = snap.with_in_flight(in_flight)
        layout = tidy_layout(snap.parent, snap.depth)
        pos = self.panel.positions(layout)
        layers = assign_layers(snap, solution, shade)
        size = float(np.clip(self.panel.width / max(layout.leaves, 1) * 0.6,
                             0.0008 * self.panel.width, 0.015 * self.panel.width))
        edges = Edges.of(layout, snap.parent, self.panel)
        ids = np.arange(len(snap))
        drawn = connected = np.ones(len(snap), dtype=bool)
        if len(snap) > self.thin_above:
            across, down = self.panel.plane(layout)
            drawn = thinned(across, down, layers, size / 2)
            connected = thinned(across, down, snap.status, size / 2)
        failed = snap.status == FAILED
        with self.server.atomic():
            self._lines("edges_links", np.concatenate(
                [edges.bars, edges.connectors(ids[(snap.status == SUCCEEDED) & connected])]),
                STATUS_COLORS[SUCCEEDED], self.edge_px)
            self._lines("edges_pending",
                        edges.connectors(ids[(snap.status == PENDING) & connected]),
                        STATUS_COLORS[PENDING], self.edge_px)
            self._lines("edges_in_flight",
                        dashed(edges.connectors(ids[snap.status == IN_FLIGHT]), DASHES),
                        STATUS_COLORS[IN_FLIGHT], 1.5 * self.edge_px)
            n_failed = int(failed.sum())
            self._lines("edges_failed",
                        edges.connectors(ids[failed & connected]) if n_failed <= self.failed_edges
                        else np.zeros((0, 2, 3)), STATUS_COLORS[FAILED], self.edge_px)
            self._lines("edges_solution", edges.path(solution), SOLUTION_COLOR,
                        self.solution_px)
            for layer, color in enumerate(LAYER_COLORS):
                self._points(f"nodes_{layer}", pos[(layers == layer) & drawn], color, size)
            ring = pos[[selected]] if selected is not None and 0 <= selected < len(pos) else None
            self._points("selected", ring, SELECTED_COLOR, 2.5 * size)
            marked = np.array([i for i in highlighted if 0 <= i < real], dtype=int)
            self._points("highlighted", pos[marked] if len(marked) else None,
                         HIGHLIGHT_COLOR, 1.8 * size)
        with self._lock:
            self._positions, self._point_size, self._edges = pos, size, edges
            self._real = real
        self._key = key
        return True

    def remove(self) -> None:
        """Take the tree's scene nodes away."""
        for handle in self._handles.values():
            handle.remove()
        self._handles.clear()
        self._key = None

    # -- one layer each -------------------------------------------------------------------

    def _layer(self, name: str, kind: Literal["points", "lines"], **style: object) -> Layer:
        layer = self._handles.get(name)
        if layer is None:
            layer = self._handles[name] = Layer(self.server, f"{self.root}/{name}", kind, **style)
        return layer

    def _points(self, name: str, points: np.ndarray | None, color: np.ndarray,
                size: float) -> None:
        layer = self._layer(name, "points", point_shape="circle", precision="float32",
                            point_shading="flat")
        layer.set(points, np.array([int(c) for c in color], dtype=np.uint8), point_size=size)

    def _lines(self, name: str, segs: np.ndarray, color: np.ndarray, px: float) -> None:
        layer = self._layer(name, "lines", thickness=px, thickness_units="screen")
        layer.set(segs, np.array([int(c) for c in color], dtype=np.uint8))
