"""The 3-D world of a scene in viser: the robot and bodies, or the gate walls.

:class:`SceneView` draws a loaded :class:`~hcsp.scene.Scene` under one root
node (``/world`` by default) and shows states of it:

* **manipulation**: the composed robot URDF and every body's URDF, each
  through yourdfpy and :class:`viser.extras.ViserUrdf`, on a ground grid.
  :meth:`SceneView.show_state` sets the robot's joints (the base's x, y,
  theta are joints of the composed URDF) and each movable object's pose.
  :meth:`SceneView.set_samples` draws every node's base position on the floor
  as one point cloud and the solution's base path as one line-segments node.
* **gates**: wall ``i`` stands at world ``x = i`` along ``y = p · WALL_LENGTH``
  (p ∈ [0, 1]), its blocked parts as boxes and its openings as green
  floor lines; the start set is the blue line at ``x = 0``. The state's point
  is a sphere; :meth:`SceneView.set_samples` draws every sampled point as one
  point cloud (green reached, red failed), the reached edges as one
  line-segments node and the solution path as another.

Everything lives under the root node, which the view owns: :meth:`SceneView.remove`
deletes it and all its children. Every layer is one scene node whatever the
tree's size (viser sputters with thousands of nodes).
"""

from __future__ import annotations

import threading

import numpy as np
import trimesh
import viser
from viser.extras import ViserUrdf

from hcsp.core.state import State
from hcsp.core.tree import EdgeStatus, Node, TrajectoryTree
from hcsp.domains.gates.geometry import (
    WALL_HEIGHT,
    WALL_LENGTH,
    blocked_boxes,
    gate_point,
    gate_xyz,
    opening_segments,
    start_segment,
)
from hcsp.domains.manipulation.solution import joint_values
from hcsp.domains.manipulation.transforms import pose_to_matrix
from hcsp.domains.manipulation.urdf_models import load_urdf
from hcsp.scene import Scene
from hcsp.scene.frames import Frame
from hcsp_app.layers import Layer

#: colours (RGB 0..255) of reached samples, failed samples and the solution path.
SUCCEEDED_RGB = (46, 160, 67)
FAILED_RGB = (214, 39, 40)
SOLUTION_RGB = (255, 140, 0)
EDGE_RGB = (150, 170, 150)
START_RGB = (31, 119, 220)
WALL_RGB = (120, 120, 130)
POINT_RGB = (255, 140, 0)
#: diameter of a sample's dot (m).
SAMPLE_SIZE = 0.035

_Bounds = tuple[np.ndarray, np.ndarray]


def _wxyz(pose: np.ndarray) -> np.ndarray:
    """viser's (w, x, y, z) quaternion of our (x, y, z, qx, qy, qz, qw) pose."""
    return np.array([pose[6], pose[3], pose[4], pose[5]], dtype=float)


def _transformed_bounds(bounds: np.ndarray, T: np.ndarray) -> _Bounds:
    """World AABB of the box ``bounds`` (2, 3) moved by the 4x4 ``T``."""
    corners = np.array([[x, y, z] for x in bounds[:, 0] for y in bounds[:, 1]
                        for z in bounds[:, 2]])
    world = corners @ T[:3, :3].T + T[:3, 3]
    return world.min(axis=0), world.max(axis=0)


def _union(boxes: list[_Bounds]) -> _Bounds:
    return (np.min([b[0] for b in boxes], axis=0), np.max([b[1] for b in boxes], axis=0))


def fresh_in_cells(points: np.ndarray, occupied: set[tuple[int, ...]], cell: float) -> np.ndarray:
    """Indices of the ``points`` (k, 3) (m) to draw: the first of each cubic cell of
    side ``cell`` (m) not in ``occupied`` yet; their cells are added to ``occupied``.
    Every point left out lies within ``cell * sqrt(3)`` of a point drawn now or before.
    """
    keep = []
    for i, key in enumerate(map(tuple, np.floor(np.asarray(points) / cell).astype(np.int64))):
        if key not in occupied:
            occupied.add(key)
            keep.append(i)
    return np.array(keep, dtype=np.int64)


class _Samples:
    """Per-node drawing data of a tree, grown incrementally (tree nodes are append-only).

    Attributes:
        points: (N, 3) world points of the reached samples (m), at most one per
            cubic cell of side ``cell``.
        failed: (K, 3) world points of the failed samples (m), likewise.
        edges: (M, 2, 3) world segments of the reached edges (gates only).
        seen: how many tree nodes have been gathered.

    A sample whose cell already holds one of its colour is not drawn again: it
    lies within ``cell * sqrt(3)`` of a drawn dot (``cell`` is half a dot's
    width), and the browser pays for every dot on every frame.

    Reached and failed samples are separate uniform-colour layers: a browser
    rebuilds a point cloud's material whenever its per-point colours change,
    which made every update of a mixed-colour layer expensive.
    """

    def __init__(self, *, cell: float) -> None:
        self.cell = cell
        self.tree: TrajectoryTree | None = None
        self.reset_for(None)

    def reset_for(self, tree: TrajectoryTree | None) -> None:
        """Start over when the tree is another one (a reset) or shrank."""
        if tree is None or tree is not self.tree or len(tree) < self.seen:
            self.tree = tree
            self.points = np.zeros((0, 3), dtype=np.float32)
            self.failed = np.zeros((0, 3), dtype=np.float32)
            self.edges = np.zeros((0, 2, 3), dtype=np.float32)
            self.seen = 0
            self._cells: tuple[set[tuple[int, ...]], set[tuple[int, ...]]] = (set(), set())

    def _fresh(self, points: np.ndarray, cells: set[tuple[int, ...]]) -> np.ndarray:
        """The points (k, 3) whose cell holds no drawn point yet (marked drawn now)."""
        return points[fresh_in_cells(points, cells, self.cell)].astype(np.float32)

    def extend(self, points: np.ndarray, failed: np.ndarray, edges: np.ndarray) -> None:
        self.points = np.concatenate([self.points, self._fresh(points, self._cells[0])])
        self.failed = np.concatenate([self.failed, self._fresh(failed, self._cells[1])])
        self.edges = np.concatenate([self.edges, edges.astype(np.float32)])


class SceneView:
    """The world of ``scene`` drawn under the viser node ``root``.

    Args:
        server: the viser server (every client sees the view).
        scene: the loaded scene ("manipulation" or "gates"; other domains get
            the ground grid only).
        root: the view's root node; it and its children belong to the view.
        sample_cell: side (m) of the cubic cells in which at most one sample dot
            of each colour is drawn (:func:`fresh_in_cells`); half a dot's width
            by default.

    The methods may be called from any thread; they serialise on a lock.
    """

    def __init__(self, server: viser.ViserServer, scene: Scene, *, root: str = "/world",
                 sample_cell: float = SAMPLE_SIZE / 2) -> None:
        self.server = server
        self.scene = scene
        self.root = root.rstrip("/") or "/world"
        self._lock = threading.Lock()
        self._removed = False
        self._samples = _Samples(cell=sample_cell)
        self._root_frame = server.scene.add_frame(self.root, show_axes=False)
        self._point_layer = Layer(server, f"{self.root}/samples/points", "points",
                                   point_size=SAMPLE_SIZE, point_shape="circle",
                                   precision="float32")
        self._failed_layer = Layer(server, f"{self.root}/samples/failed", "points",
                                    point_size=SAMPLE_SIZE, point_shape="circle",
                                    precision="float32")
        self._edge_layer = Layer(server, f"{self.root}/samples/edges", "lines", thickness=0.004)
        self._path_layer = Layer(server, f"{self.root}/samples/solution", "lines",
                                  thickness=0.015)
        self._robot: ViserUrdf | None = None
        self._bodies: dict[str, viser.FrameHandle] = {}
        self._point: viser.IcosphereHandle | None = None
        if scene.domain == "manipulation":
            self._bounds = self._build_manipulation()
        elif scene.domain == "gates":
            self._bounds = self._build_gates()
        else:
            self._bounds = (np.array([-1.0, -1.0, 0.0]), np.array([1.0, 1.0, 0.0]))
        self._add_ground()
        self.show_state(scene.start_state)

    # -- building ---------------------------------------------------------------------

    def _build_manipulation(self) -> _Bounds:
        world, scene = self.scene.world, self.server.scene
        urdf = load_urdf(world.robot.urdf_path)
        scene.add_frame(f"{self.root}/robot", show_axes=False)
        self._robot = ViserUrdf(self.server, urdf, root_node_name=f"{self.root}/robot")
        self._joint_names = self._robot.get_actuated_joint_names()
        self._cfg: np.ndarray | None = None
        boxes: list[_Bounds] = []
        for spec in world.bodies.values():
            body = load_urdf(spec.urdf, scale=spec.scale)
            name = f"{self.root}/bodies/{spec.name.replace('/', '_')}"
            pose = np.asarray(spec.pose, dtype=float)
            self._bodies[spec.name] = scene.add_frame(
                name, show_axes=False, position=pose[:3], wxyz=_wxyz(pose)
            )
            ViserUrdf(self.server, body, root_node_name=name)
            if body.scene is not None and len(body.scene.geometry):
                boxes.append(_transformed_bounds(body.scene.bounds, pose_to_matrix(spec.pose)))
        self._show_robot(self.scene.start_state)
        if urdf.scene is not None:
            boxes.append(tuple(np.asarray(b) for b in urdf.scene.bounds))  # type: ignore[arg-type]
        return _union(boxes)

    def _build_gates(self) -> _Bounds:
        world, scene = self.scene.world, self.server.scene
        centres, sizes = blocked_boxes(world)
        walls = trimesh.util.concatenate(
            [trimesh.creation.box(size).apply_translation(c) for c, size in zip(centres, sizes,
                                                                                 strict=True)]
        )
        scene.add_mesh_simple(f"{self.root}/walls", walls.vertices, walls.faces,
                              color=WALL_RGB, flat_shading=True)
        scene.add_line_segments(f"{self.root}/openings", opening_segments(world), SUCCEEDED_RGB,
                                thickness=0.02)
        scene.add_line_segments(f"{self.root}/start", start_segment(), START_RGB, thickness=0.04)
        self._point = scene.add_icosphere(f"{self.root}/point", radius=0.07, color=POINT_RGB,
                                          visible=False)
        return np.array([0.0, 0.0, 0.0]), np.array([float(world.n_walls), WALL_LENGTH,
                                                    WALL_HEIGHT])

    def _add_ground(self) -> None:
        lo, hi = self._bounds
        size = np.ceil(hi[:2] - lo[:2] + 2.0)
        centre = np.round((lo[:2] + hi[:2]) / 2)  # grid lines on whole metres
        self.server.scene.add_grid(
            f"{self.root}/ground", width=float(size[0]), height=float(size[1]),
            cell_size=0.25, section_size=1.0, position=(float(centre[0]), float(centre[1]), 0.0),
        )

    # -- showing ----------------------------------------------------------------------

    def show_state(self, state: State) -> None:
        """Show ``state``: the robot's joints and object poses, or the gate point.

        Held objects are drawn at their state part, which the world keeps equal
        to where the hand carries them (``world.object_pose`` would redo the
        FK on the pybullet client the planner thread uses).
        """
        with self._lock:
            if self._removed:
                return
            if self._robot is not None:
                self._show_robot(state)
                for name, frame in self._bodies.items():
                    if name in state.parts:
                        pose = np.asarray(state[name], dtype=float)
                        frame.position = pose[:3]
                        frame.wxyz = _wxyz(pose)
            elif self._point is not None:
                xy = self._sample_xy(state)
                if xy is not None:
                    self._point.position = self._floor_xyz(xy[None, :])[0]
                self._point.visible = xy is not None

    def _show_robot(self, state: State) -> None:
        assert self._robot is not None
        values = joint_values(self.scene.world, state)
        cfg = np.array([values.get(n, 0.0) for n in self._joint_names])
        if self._cfg is None or not np.array_equal(cfg, self._cfg):
            self._robot.update_cfg(cfg)
            self._cfg = cfg

    def show_frame(self, frame: Frame) -> None:
        """Show a scrub frame (:func:`hcsp.scene.frames.path_frames`)."""
        self.show_state(frame.state)

    def set_samples(self, tree: TrajectoryTree) -> None:
        """Draw the tree's samples (new nodes since the last call are added) and its solution.

        Manipulation: each node's base position on the floor; gates: each
        sampled point and the reached edges. Green reached, red failed; the
        solution path in orange. Another tree (after a reset) starts over.
        Call it where the tree cannot grow meanwhile (under the session's lock).
        """
        with self._lock:
            if self._removed or self.scene.domain not in ("manipulation", "gates"):
                return
            s = self._samples
            s.reset_for(tree)
            if len(tree) > s.seen:
                xy, failed, edges = [], [], []
                for node in tree.nodes[s.seen:]:
                    self._gather(node, xy, failed, edges)
                s.seen = len(tree)
                s.extend(self._floor_xyz(np.reshape(xy, (-1, 2))),
                         self._floor_xyz(np.reshape(failed, (-1, 2))),
                         self._floor_xyz(np.reshape(edges, (-1, 2))).reshape(-1, 2, 3))
                self._point_layer.set(s.points, np.array(SUCCEEDED_RGB, dtype=np.uint8))
                self._failed_layer.set(s.failed, np.array(FAILED_RGB, dtype=np.uint8))
                self._edge_layer.set(s.edges, np.array(EDGE_RGB, dtype=np.uint8))
            path = self._solution_segments(tree)
            self._path_layer.set(path, np.array(SOLUTION_RGB, dtype=np.uint8))

    def _sample_xy(self, state: State) -> np.ndarray | None:
        """The domain's 2-D point of a state: the base's (x, y) (a fixed-base robot's: the
        tool's), the gate point's (x, p)."""
        if self.scene.domain == "manipulation":
            world = self.scene.world
            if world.robot.fixed_base:
                return np.asarray(world.T_world_tool(state)[:2, 3], dtype=float)
            return np.asarray(state["base"][:2], dtype=float)
        return gate_point(state)

    def _floor_xyz(self, xy: np.ndarray) -> np.ndarray:
        """World points (k, 3) of domain points (k, 2) (see :meth:`_sample_xy`)."""
        xy = np.asarray(xy, dtype=float)
        if self.scene.domain == "manipulation":
            return np.column_stack([xy, np.full(len(xy), 0.012)])
        return gate_xyz(xy)

    def _gather(self, node: Node, xy: list, failed: list, edges: list) -> None:
        """Append a node's domain point (to ``failed`` for a failed edge) and (gates) edge."""
        point = self._sample_xy(node.state) if node.parent is not None else None
        if point is None:
            return
        (failed if node.status is EdgeStatus.FAILED else xy).append(point)
        traj = node.trajectory
        if self.scene.domain == "gates" and traj is not None and len(traj.waypoints) >= 2:
            edges.append(traj.waypoints[[0, -1], :2])

    def _solution_segments(self, tree: TrajectoryTree) -> np.ndarray:
        """(N, 2, 3) segments of the solution: the base path or the gate point's path."""
        group = "base" if self.scene.domain == "manipulation" else "p"
        segments = []
        for node_id in tree.solution()[1:]:
            traj = tree[node_id].trajectory
            if traj is None or traj.virtual or traj.group != group or len(traj.waypoints) < 2:
                continue
            pts = self._floor_xyz(traj.waypoints[:, :2])
            segments.append(np.stack([pts[:-1], pts[1:]], axis=1))
        return np.concatenate(segments) if segments else np.zeros((0, 2, 3))

    # -- layout -----------------------------------------------------------------------

    def bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """World-frame AABB ``(lo, hi)`` (3,) of the drawn bodies and walls (m).

        Manipulation: every body and the robot at the start state; gates: the
        walls and the start line. The ground grid reaches 1 m further.
        """
        lo, hi = self._bounds
        return lo.copy(), hi.copy()

    def default_camera(self) -> tuple[np.ndarray, np.ndarray]:
        """A camera ``(position, look_at)`` (world frame, m) that frames the whole view.

        It looks at the centre of :meth:`bounds` from 35° above the floor (60°
        for the gates, to see the walls' plan),
        across the long horizontal axis of the drawn things (for a
        manipulation scene, the line through its bodies and the robot's start).
        """
        lo, hi = self._bounds
        look_at = np.array([(lo[0] + hi[0]) / 2, (lo[1] + hi[1]) / 2, 0.3 * hi[2]])
        along = self._long_axis()
        side = np.array([along[1], -along[0]])  # the long axis turned clockwise
        if side[1] > 0 or (side[1] == 0 and side[0] < 0):
            side = -side  # look from the -y side, as plots do
        span = float(np.abs((hi[:2] - lo[:2]) @ along)) + 1.0
        distance = 0.55 * span
        elevation = np.radians(60.0 if self.scene.domain == "gates" else 35.0)
        offset = np.array([*(side * np.cos(elevation)), np.sin(elevation)]) * distance
        return look_at + offset, look_at

    def _long_axis(self) -> np.ndarray:
        """Unit horizontal direction along which the drawn things spread most."""
        if self.scene.domain == "manipulation":
            pts = [np.asarray(b.pose[:2], dtype=float) for b in self.scene.world.bodies.values()]
            start, world = self.scene.start_state, self.scene.world
            xy = world.T_world_arm(start)[:2, 3] if world.robot.fixed_base else start["base"][:2]
            pts.append(np.asarray(xy, dtype=float))
            xy = np.array(pts) - np.mean(pts, axis=0)
            if len(xy) >= 2 and np.abs(xy).max() > 1e-9:
                _, _, vt = np.linalg.svd(xy, full_matrices=False)
                return vt[0] / np.linalg.norm(vt[0])
        lo, hi = self._bounds
        return np.array([1.0, 0.0]) if hi[0] - lo[0] >= hi[1] - lo[1] else np.array([0.0, 1.0])

    def remove(self) -> None:
        """Remove every node the view added (its root and all children)."""
        with self._lock:
            if not self._removed:
                self._removed = True
                self._root_frame.remove()
