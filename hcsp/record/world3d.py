"""The 3-D scene of a recording: static geometry, the world at each new state, the solution.

:func:`world_logger` picks the logger for a scene's domain. A logger buffers
rows as the planner reaches states (:meth:`add_state`, cheap) and sends them
as columns on :meth:`flush`; every pose is in the world frame (m, quaternions
``xyzw``).

* **gates** (``world/walls``, ``world/openings``, ``world/start``): each new
  node's point goes to ``world/samples`` (green reached, red failed; a 3-D
  view with an accumulating time range shows every sample so far) and
  ``world/state``.
* **manipulation**: the robot's and each body's visual meshes, once, as
  ``Mesh3D`` in their link frames under ``world/robot/<geometry>`` and
  ``world/bodies/<name>/<geometry>``; at each reached state, one
  ``Transform3D`` per robot geometry (forward kinematics of the composed URDF,
  :class:`hcsp.domains.manipulation.urdf_kinematics.UrdfKinematics`) and per movable
  object.

Both log the solution on the ``solution_time`` timeline, frame by frame
(:func:`hcsp.scene.frames.path_frames`).
"""

from __future__ import annotations

from typing import Any

import numpy as np
import rerun as rr

from hcsp.core.state import State
from hcsp.core.tree import Node
from hcsp.domains.manipulation.transforms import matrices_to_quats, quat_to_matrix
from hcsp.record.schema import (
    FAILED_RGB,
    GOAL_RGB,
    ITERATION,
    PLANNING_TIME,
    ROOT_RGB,
    SOLUTION_TIME,
    SUCCEEDED_RGB,
    WORLD,
)
from hcsp.scene.frames import Frame
from hcsp.scene.loader import Scene

WALL_RGB = (120, 120, 130)


def _times(iterations: list[int], times: list[float]) -> list[rr.TimeColumn]:
    nanos = np.round(np.asarray(times, dtype=float) * 1e9).astype("timedelta64[ns]")
    return [
        rr.TimeColumn(ITERATION, sequence=np.asarray(iterations, dtype=np.int64)),
        rr.TimeColumn(PLANNING_TIME, duration=nanos),
    ]


class WorldLogger:
    """No 3-D scene (a domain without geometry)."""

    def log_static(self, rec: rr.RecordingStream) -> None:
        """Log what never moves."""

    def add_state(self, iteration: int, node: Node) -> None:
        """Buffer the world at a node just added (succeeded or failed)."""

    def flush(self, rec: rr.RecordingStream, planning_time: dict[int, float]) -> None:
        """Send the buffered rows; ``planning_time`` maps iteration -> planning time (s)."""

    def log_solution(self, rec: rr.RecordingStream, frames: list[Frame]) -> None:
        """Log the solution's frames on the ``solution_time`` timeline."""


class GateWorldLogger(WorldLogger):
    def __init__(self, scene: Scene) -> None:
        from hcsp.domains.gates import geometry as geo

        self.geo = geo
        self.world = scene.world
        self._its: list[int] = []
        self._xy: list[np.ndarray] = []
        self._rgb: list[tuple[int, int, int]] = []

    def log_static(self, rec: rr.RecordingStream) -> None:
        centres, sizes = self.geo.blocked_boxes(self.world)
        rec.log(f"{WORLD}/walls", rr.Boxes3D(centers=centres, sizes=sizes, colors=WALL_RGB,
                                             fill_mode="solid"), static=True)
        rec.log(f"{WORLD}/openings", rr.LineStrips3D(self.geo.opening_segments(self.world),
                                                     colors=SUCCEEDED_RGB), static=True)
        rec.log(f"{WORLD}/start", rr.LineStrips3D(self.geo.start_segment(), colors=ROOT_RGB),
                static=True)

    def add_state(self, iteration: int, node: Node) -> None:
        xy = self.geo.gate_point(node.state)
        if xy is None:
            return
        self._its.append(iteration)
        self._xy.append(xy)
        rgb = FAILED_RGB if node.failed else GOAL_RGB if node.is_goal else SUCCEEDED_RGB
        self._rgb.append(rgb)

    def flush(self, rec: rr.RecordingStream, planning_time: dict[int, float]) -> None:
        if not self._its:
            return
        xyz = self.geo.gate_xyz(np.array(self._xy))
        times = _times(self._its, [planning_time[i] for i in self._its])
        columns = rr.Points3D.columns(positions=xyz, colors=self._rgb, radii=[0.03] * len(xyz))
        rec.send_columns(f"{WORLD}/samples", indexes=times, columns=columns)
        rec.send_columns(f"{WORLD}/state", indexes=times,
                         columns=rr.Points3D.columns(positions=xyz, radii=[0.07] * len(xyz)))
        self._its, self._xy, self._rgb = [], [], []

    def log_solution(self, rec: rr.RecordingStream, frames: list[Frame]) -> None:
        pts = [self.geo.gate_point(f.state) for f in frames]
        rows = [(f.t, p) for f, p in zip(frames, pts, strict=True) if p is not None]
        if not rows:
            return
        xyz = self.geo.gate_xyz(np.array([p for _, p in rows]))
        rec.send_columns(
            f"{WORLD}/solution/state",
            indexes=[rr.TimeColumn(SOLUTION_TIME, duration=np.array([t for t, _ in rows]))],
            columns=rr.Points3D.columns(positions=xyz, colors=[GOAL_RGB] * len(xyz),
                                        radii=[0.07] * len(xyz)),
        )
        rec.log(f"{WORLD}/solution/path", rr.LineStrips3D([xyz], colors=GOAL_RGB), static=True)


def _mesh_of(geometry: Any) -> rr.Mesh3D:
    """A trimesh geometry as a Mesh3D with per-vertex colours (textures sampled)."""
    visual = geometry.visual
    try:
        colors = visual.to_color().vertex_colors if visual.kind == "texture" else None
        if colors is None:
            colors = visual.vertex_colors
    except Exception:  # a texture trimesh cannot sample: plain grey
        colors = np.full((len(geometry.vertices), 4), 180, dtype=np.uint8)
    return rr.Mesh3D(
        vertex_positions=np.asarray(geometry.vertices, dtype=np.float32),
        triangle_indices=np.asarray(geometry.faces, dtype=np.uint32),
        vertex_normals=np.asarray(geometry.vertex_normals, dtype=np.float32),
        vertex_colors=np.asarray(colors, dtype=np.uint8)[:, :4],
    )


class ManipulationWorldLogger(WorldLogger):
    def __init__(self, scene: Scene) -> None:
        from hcsp.domains.manipulation.solution import joint_values
        from hcsp.domains.manipulation.urdf_kinematics import UrdfKinematics
        from hcsp.domains.manipulation.urdf_models import load_urdf

        self.world = scene.world
        self._joint_values = joint_values
        self.robot = load_urdf(self.world.robot.urdf_path, max_texture_px=64)
        self._kinematics = UrdfKinematics(self.robot)
        self._geometry_nodes = list(self.robot.scene.graph.nodes_geometry)
        self.movable = tuple(self.world.movable)
        self._bodies = {spec.name: spec for spec in self.world.bodies.values()}
        # per entity path: (iterations, translations, rotations)
        self._rows: dict[str, tuple[list[int], list[np.ndarray], list[np.ndarray]]] = {}

    def _entity(self, node_name: str) -> str:
        return f"{WORLD}/robot/{node_name.replace('/', '_')}"

    def log_static(self, rec: rr.RecordingStream) -> None:
        from hcsp.domains.manipulation.transforms import pose_to_matrix
        from hcsp.domains.manipulation.urdf_models import load_urdf

        graph = self.robot.scene.graph
        for node_name in self._geometry_nodes:
            _, geometry_name = graph.get(node_name)
            mesh = _mesh_of(self.robot.scene.geometry[geometry_name])
            rec.log(self._entity(node_name), mesh, static=True)
        for name, spec in self._bodies.items():
            body = load_urdf(spec.urdf, scale=spec.scale, max_texture_px=64)
            root = f"{WORLD}/bodies/{name.replace('/', '_')}"
            if body.scene is not None:
                for node_name in body.scene.graph.nodes_geometry:
                    T, geometry_name = body.scene.graph.get(node_name)
                    path = f"{root}/{node_name.replace('/', '_')}"
                    rec.log(path, rr.Transform3D(translation=T[:3, 3], mat3x3=T[:3, :3]),
                            static=True)
                    rec.log(path, _mesh_of(body.scene.geometry[geometry_name]), static=True)
            if name not in self.movable:
                T = pose_to_matrix(spec.pose)
                rec.log(root, rr.Transform3D(translation=T[:3, 3], mat3x3=T[:3, :3]),
                        static=True)

    def _poses(self, state: State) -> list[tuple[str, np.ndarray, np.ndarray]]:
        """(entity, translation (3,), rotation (3, 3)) of every robot geometry and movable
        object, in the world frame."""
        transforms = self._kinematics.geometry_transforms(self._joint_values(self.world, state))
        out = [(self._entity(node), T[:3, 3], T[:3, :3]) for node, T in transforms.items()]
        for name in self.movable:
            if name in state.parts:
                pose = np.asarray(state[name], dtype=float)
                out.append((f"{WORLD}/bodies/{name.replace('/', '_')}", pose[:3],
                            quat_to_matrix(pose[3:])))
        return out

    def add_state(self, iteration: int, node: Node) -> None:
        if node.failed and node.parent is not None:
            return  # a failed edge's state may be an unreachable sample: not shown
        for path, t, q in self._poses(node.state):
            its, ts, qs = self._rows.setdefault(path, ([], [], []))
            its.append(iteration)
            ts.append(t)
            qs.append(q)

    def flush(self, rec: rr.RecordingStream, planning_time: dict[int, float]) -> None:
        for path, (its, ts, qs) in self._rows.items():
            rec.send_columns(
                path,
                indexes=_times(its, [planning_time[i] for i in its]),
                columns=rr.Transform3D.columns(translation=np.array(ts),
                                               quaternion=matrices_to_quats(np.array(qs))),
            )
        self._rows = {}

    def log_solution(self, rec: rr.RecordingStream, frames: list[Frame]) -> None:
        if not frames:
            return
        index = [rr.TimeColumn(SOLUTION_TIME, duration=np.array([f.t for f in frames]))]
        rows = [self._joint_values(self.world, f.state) for f in frames]
        names = sorted({name for row in rows for name in row})
        values = {name: np.array([row.get(name, 0.0) for row in rows]) for name in names}
        transforms = self._kinematics.geometry_transforms_batch(values, n=len(frames))
        for node, T in transforms.items():
            rec.send_columns(self._entity(node), indexes=index, columns=rr.Transform3D.columns(
                translation=T[:, :3, 3], quaternion=matrices_to_quats(T[:, :3, :3])))
        for name in self.movable:
            poses = [np.asarray(f.state[name], dtype=float) if name in f.state.parts else None
                     for f in frames]
            if any(p is None for p in poses):
                continue
            rec.send_columns(
                f"{WORLD}/bodies/{name.replace('/', '_')}", indexes=index,
                columns=rr.Transform3D.columns(
                    translation=np.array([p[:3] for p in poses]),
                    quaternion=np.array([p[3:] for p in poses])))


def world_logger(scene: Scene) -> WorldLogger:
    """The 3-D logger for ``scene``'s domain."""
    if scene.domain == "gates":
        return GateWorldLogger(scene)
    if scene.domain == "manipulation":
        return ManipulationWorldLogger(scene)
    return WorldLogger()
