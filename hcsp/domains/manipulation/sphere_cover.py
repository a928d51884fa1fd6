"""Conservative sphere covers of convex collision shapes (for the broad phase).

A cover of a shape is a set of balls whose union contains every point of the
shape. :func:`cover_convex` covers the convex hull of a point set: it cuts the
hull into cells of a grid along the points' principal axes, clips the hull to
each cell exactly (a convex polytope clipped by a half-space is the convex
hull of its vertices inside plus its edges' crossings of the plane), and
returns the smallest-radius ball about each clipped piece's box centre that
holds all of the piece's vertices. A ball is convex, so it holds the whole
piece; the pieces together are the hull. Nothing is sampled.

Units are the points' (m); frames are the caller's (the points' frame).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import trimesh


@dataclass(frozen=True)
class Spheres:
    """Balls in one frame: ``centers`` ``(k, 3)`` (m) and ``radii`` ``(k,)`` (m)."""

    centers: np.ndarray
    radii: np.ndarray

    def __post_init__(self) -> None:
        c = np.asarray(self.centers, dtype=float).reshape(-1, 3)
        r = np.asarray(self.radii, dtype=float).reshape(-1)
        if len(c) != len(r):
            raise ValueError(f"{len(c)} centres but {len(r)} radii")
        object.__setattr__(self, "centers", c)
        object.__setattr__(self, "radii", r)

    def __len__(self) -> int:
        return len(self.radii)

    def transformed(self, T: np.ndarray) -> Spheres:
        """The same balls with centres mapped by the 4x4 rigid transform ``T``."""
        return Spheres(self.centers @ T[:3, :3].T + T[:3, 3], self.radii)

    def padded(self, pad: float) -> Spheres:
        """Every radius grown by ``pad`` (m)."""
        return Spheres(self.centers, self.radii + pad)

    def bounding(self) -> tuple[np.ndarray, float]:
        """A ball ``(centre (3,), radius)`` holding all of these balls (m)."""
        lo = (self.centers - self.radii[:, None]).min(axis=0)
        hi = (self.centers + self.radii[:, None]).max(axis=0)
        c = 0.5 * (lo + hi)
        r = float(np.max(np.linalg.norm(self.centers - c, axis=1) + self.radii))
        return c, r

    @staticmethod
    def concat(parts: list[Spheres]) -> Spheres:
        """All balls of ``parts`` in one set (they must share a frame)."""
        if not parts:
            return Spheres(np.zeros((0, 3)), np.zeros(0))
        return Spheres(np.concatenate([p.centers for p in parts]),
                       np.concatenate([p.radii for p in parts]))


def _hull_edges(points: np.ndarray) -> np.ndarray:
    """Index pairs ``(m, 2)`` that include every edge of the points' convex hull.

    Falls back to all pairs when the hull is degenerate (flat or tiny): the
    crossings of all pairs with a plane still span exactly the clipped hull.
    """
    if len(points) >= 4:
        try:
            hull = trimesh.convex.convex_hull(points, qhull_options="Qt")
            if len(hull.vertices) >= 4:
                # hull vertices are a subset of points; map back by nearest index
                idx = _match(points, np.asarray(hull.vertices))
                return idx[np.asarray(hull.edges_unique)]
        except Exception:  # qhull's degenerate-input errors: use all pairs
            pass
    i, j = np.triu_indices(len(points), k=1)
    return np.stack([i, j], axis=1)


def _match(points: np.ndarray, subset: np.ndarray) -> np.ndarray:
    d = np.linalg.norm(points[None, :, :] - subset[:, None, :], axis=2)
    return np.argmin(d, axis=1)


def _prune(points: np.ndarray) -> np.ndarray:
    """The hull's vertices of ``points`` (all of them when the hull is degenerate)."""
    points = np.unique(np.round(points, 12), axis=0)
    if len(points) > 8:
        try:
            hull = trimesh.convex.convex_hull(points, qhull_options="Qt")
            if len(hull.vertices) >= 4:
                return np.asarray(hull.vertices, dtype=float)
        except Exception:  # degenerate: keep every point
            pass
    return points


def clip(points: np.ndarray, axis: int, bound: float, keep_below: bool) -> np.ndarray:
    """Vertices spanning ``conv(points) ∩ {x[axis] <= bound}`` (``>=`` if not ``keep_below``).

    Returns an empty ``(0, 3)`` array when the intersection is empty.
    """
    s = points[:, axis] - bound
    if not keep_below:
        s = -s
    inside = s <= 0.0
    if inside.all():
        return points
    if not inside.any():
        return np.zeros((0, 3))
    edges = _hull_edges(points)
    a, b = edges[:, 0], edges[:, 1]
    cross = inside[a] != inside[b]
    a, b = a[cross], b[cross]
    t = s[a] / (s[a] - s[b])
    new = points[a] + (points[b] - points[a]) * t[:, None]
    new[:, axis] = bound
    return _prune(np.concatenate([points[inside], new]))


def cover_convex(points: np.ndarray, *, cell: float = 0.06, max_spheres: int = 12) -> Spheres:
    """Balls covering the convex hull of ``points`` ``(m, 3)``.

    ``cell``: target edge (m) of the grid cells along the principal axes; the
    grid is coarsened until it has at most ``max_spheres`` cells.
    """
    pts = np.unique(np.asarray(points, dtype=float).reshape(-1, 3), axis=0)
    if len(pts) == 0:
        raise ValueError("cannot cover an empty point set")
    mean = pts.mean(axis=0)
    _, _, vt = np.linalg.svd(pts - mean, full_matrices=False)
    R = vt.T if vt.shape == (3, 3) else np.eye(3)
    U = (pts - mean) @ R
    lo, hi = U.min(axis=0), U.max(axis=0)
    ext = hi - lo
    h = max(float(cell), 1e-9)
    while True:
        counts = np.maximum(1, np.ceil(ext / h - 1e-9)).astype(int)
        if int(np.prod(counts)) <= max_spheres:
            break
        h *= 1.15
    centers, radii = [], []
    U = _prune(U)
    edges_x, edges_y, edges_z = (np.linspace(lo[k], hi[k], counts[k] + 1) for k in range(3))
    for ix in range(counts[0]):
        px = U
        if counts[0] > 1:
            px = clip(clip(px, 0, edges_x[ix], False), 0, edges_x[ix + 1], True)
        for iy in range(counts[1]):
            py = px
            if counts[1] > 1 and len(py):
                py = clip(clip(py, 1, edges_y[iy], False), 1, edges_y[iy + 1], True)
            for iz in range(counts[2]):
                pz = py
                if counts[2] > 1 and len(pz):
                    pz = clip(clip(pz, 2, edges_z[iz], False), 2, edges_z[iz + 1], True)
                if not len(pz):
                    continue
                c, r = enclosing_ball(pz)
                centers.append(mean + R @ c)
                radii.append(r)
    return Spheres(np.array(centers), np.array(radii) + 1e-9)


def enclosing_ball(points: np.ndarray, *, iterations: int = 200) -> tuple[np.ndarray, float]:
    """A small ball ``(centre (3,), radius)`` holding every point of ``points`` ``(m, 3)``.

    The centre is Badoiu and Clarkson's iteration towards the smallest enclosing
    ball (from the box centre, each step a shrinking move towards the farthest
    point); whatever centre it ends at, the radius is the largest distance to a
    point, so the ball holds them all.
    """
    pts = np.asarray(points, dtype=float).reshape(-1, 3)
    c = 0.5 * (pts.min(axis=0) + pts.max(axis=0))
    best_c, best_r = c, float(np.max(np.linalg.norm(pts - c, axis=1)))
    if len(pts) > 1:
        for i in range(1, iterations + 1):
            d = np.linalg.norm(pts - c, axis=1)
            k = int(np.argmax(d))
            if d[k] < best_r:
                best_c, best_r = c, float(d[k])
            c = c + (pts[k] - c) / (i + 1)
    return best_c, float(np.max(np.linalg.norm(pts - best_c, axis=1)))


def box_points(half: np.ndarray) -> np.ndarray:
    """The 8 corners ``(8, 3)`` of a box of half extents ``half`` about its centre."""
    sx, sy, sz = np.meshgrid([-1, 1], [-1, 1], [-1, 1], indexing="ij")
    return np.stack([sx.ravel(), sy.ravel(), sz.ravel()], axis=1) * np.asarray(half, dtype=float)


def cylinder_points(radius: float, length: float, *, sides: int = 16) -> np.ndarray:
    """Vertices of a prism about z holding a cylinder (``radius``, ``length``; m)."""
    a = np.arange(sides) * (2 * math.pi / sides)
    r = radius / math.cos(math.pi / sides)  # the polygon circumscribes the circle
    ring = np.stack([r * np.cos(a), r * np.sin(a)], axis=1)
    z = np.full((sides, 1), 0.5 * length)
    return np.concatenate([np.hstack([ring, z]), np.hstack([ring, -z])])


def capsule_spheres(radius: float, length: float) -> Spheres:
    """Balls covering a capsule about z (segment ``length`` between its ball centres; m)."""
    k = max(1, math.ceil(length / max(radius, 1e-6)))
    z = np.linspace(-0.5 * length, 0.5 * length, k + 1)
    step = length / k
    return Spheres(np.stack([np.zeros_like(z), np.zeros_like(z), z], axis=1),
                   np.full(len(z), radius + 0.5 * step))


def _clip_polygon(poly: np.ndarray, axis: int, bound: float, keep_below: bool) -> np.ndarray:
    """A convex polygon ``(m, 3)`` (vertices in order) clipped to one side of a plane."""
    if not len(poly):
        return poly
    s = poly[:, axis] - bound
    if not keep_below:
        s = -s
    out = []
    for i in range(len(poly)):
        a, b, sa, sb = poly[i], poly[(i + 1) % len(poly)], s[i], s[(i + 1) % len(poly)]
        if sa <= 0.0:
            out.append(a)
        if (sa <= 0.0) != (sb <= 0.0):
            p = a + (b - a) * (sa / (sa - sb))
            p[axis] = bound
            out.append(p)
    return np.array(out).reshape(-1, 3)


def cover_triangles(vertices: np.ndarray, faces: np.ndarray, *, cell: float = 0.05,
                    max_spheres: int = 400) -> Spheres:
    """Balls covering a triangle soup (``vertices`` ``(v, 3)``, ``faces`` ``(f, 3)`` indices).

    For a concave mesh (its surface, not its hull): the mesh's box is cut into
    a grid of cells of edge ``cell`` (m; coarsened to at most ``max_spheres``
    cells); each triangle is clipped exactly to each cell its box overlaps, and
    each cell gets the least ball about its pieces' box centre holding all
    their vertices (so their convex hull, so the pieces).
    """
    v = np.asarray(vertices, dtype=float).reshape(-1, 3)
    f = np.asarray(faces, dtype=int).reshape(-1, 3)
    if not len(f):
        raise ValueError("cannot cover a mesh without triangles")
    lo, hi = v[f].reshape(-1, 3).min(axis=0), v[f].reshape(-1, 3).max(axis=0)
    ext = hi - lo
    h = max(float(cell), 1e-9)
    while True:
        counts = np.maximum(1, np.ceil(ext / h - 1e-9)).astype(int)
        if int(np.prod(counts)) <= max_spheres:
            break
        h *= 1.15
    step = np.where(ext > 0, ext / counts, 1.0)
    pieces: dict[tuple[int, int, int], list[np.ndarray]] = {}
    for tri in v[f]:
        c0 = np.clip(np.floor((tri.min(axis=0) - lo) / step).astype(int), 0, counts - 1)
        c1 = np.clip(np.floor((tri.max(axis=0) - lo) / step).astype(int), 0, counts - 1)
        for ix in range(c0[0], c1[0] + 1):
            for iy in range(c0[1], c1[1] + 1):
                for iz in range(c0[2], c1[2] + 1):
                    poly = tri
                    for axis, k in enumerate((ix, iy, iz)):
                        a = lo[axis] + k * step[axis]
                        if k > 0:  # the outer faces are not cut (no rounding losses)
                            poly = _clip_polygon(poly, axis, a, False)
                        if k < counts[axis] - 1:
                            poly = _clip_polygon(poly, axis, a + step[axis], True)
                    if len(poly):
                        pieces.setdefault((ix, iy, iz), []).append(poly)
    centers, radii = [], []
    for key in sorted(pieces):
        c, r = enclosing_ball(np.concatenate(pieces[key]))
        centers.append(c)
        radii.append(r)
    return Spheres(np.array(centers), np.array(radii) + 1e-9)
