"""One batched viser scene node per drawing layer, created on first data and updated in place.

Both the tree view and the scene view draw many primitives as a few layers (a
point cloud or a line-segments node each): thousands of separate scene nodes
sputter in the browser. A layer hides itself when it has nothing to draw and
sends its colours only when they change, because the browser rebuilds a
point cloud's material whenever its colours arrive.
"""

from __future__ import annotations

from typing import Literal

import numpy as np
import viser


class Layer:
    """A point cloud (``kind="points"``) or line segments (``kind="lines"``) at scene node ``name``.

    ``style`` is passed to ``add_point_cloud`` / ``add_line_segments`` when the
    node is first created (point shape, thickness, units, ...).
    """

    def __init__(
        self,
        server: viser.ViserServer,
        name: str,
        kind: Literal["points", "lines"],
        **style: object,
    ) -> None:
        self.server, self.name, self.kind, self.style = server, name, kind, style
        self.handle: viser.PointCloudHandle | viser.LineSegmentsHandle | None = None
        self._colors: np.ndarray | None = None

    def set(
        self, points: np.ndarray | None, colors: np.ndarray, *, point_size: float | None = None
    ) -> None:
        """Draw ``points`` ((N, 3) points or (N, 2, 3) segments, metres) in ``colors``
        (uint8, one (3,) colour or one per point); nothing to draw hides the layer."""
        h = self.handle
        if points is None or len(points) == 0:
            if h is not None:
                h.visible = False
            return
        points = np.asarray(points, dtype=np.float32)
        colors = np.asarray(colors, dtype=np.uint8)
        if h is None:
            style = dict(self.style)
            if point_size is not None:
                style["point_size"] = point_size
            add = (self.server.scene.add_point_cloud if self.kind == "points"
                   else self.server.scene.add_line_segments)
            self.handle = add(self.name, points, colors, **style)  # type: ignore[arg-type]
            self._colors = colors
            return
        h.points = points
        if self._colors is None or not np.array_equal(self._colors, colors):
            h.colors = colors
            self._colors = colors
        if point_size is not None and isinstance(h, viser.PointCloudHandle):
            h.point_size = point_size
        h.visible = True

    @property
    def count(self) -> int:
        """Points or segments drawn now (0 when hidden or never drawn)."""
        h = self.handle
        return 0 if h is None or not h.visible else len(h.points)

    def remove(self) -> None:
        if self.handle is not None:
            self.handle.remove()
            self.handle = None
            self._colors = None
