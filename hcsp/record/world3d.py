"""The 3-D scene of a recording: static geometry, the world at each new state, the solution.

:func:`world_logger` picks the logger for a scene's domain. At each of the
recorder's flushes a logger gets the block's new nodes (:meth:`WorldLogger.add_block`,
buffered); :meth:`WorldLogger.flush`, which the recorder calls less often (a
manipulation world is one entity per robot geometry), sends the rows as columns,
one ``send_columns`` per entity. Every pose is in the world frame (m,
quaternions ``xyzw``).

* **gates** (``world/walls``, ``world/openings``, ``world/start``): each new
  node's point goes to ``world/samples`` (green reached, red failed; a 3-D
  view with an accumulating time range shows every sample so far) and
  ``world/state``.
* **manipulation**: the robot's and each body's visual meshes, once, as
  ``Mesh3D`` with their static pose in their link's frame, under
  ``world/robot/<link>/<geometry>`` and ``world/bodies/<name>/<geometry>``; at
  each reached state, one ``Transform3D`` per robot link that carries a mesh
  (``world/robot/<link>``: forward kinematics of the composed URDF,
  :class:`hcsp.domains.manipulation.urdf_kinematics.UrdfKinematics`, of the
  block's states in one batch) and per movable object. A link's meshes follow
  it through Rerun's entity hierarchy, so a link of many meshes moves with one
  column.

Both log the solution on the ``solution_time`` timeline, frame by frame
(:func:`hcsp.scene.frames.path_frames`).
"""

from __future__ import annotations

from typing import Any

import numpy as np
import rerun as rr

from hcsp.core.state import State
from hcsp.domains.manipulation.transforms import matrices_to_quats
from hcsp.record.columns import POINTS, TRANSFORM, duration_index, index, rgb_u32, unit_offsets
from hcsp.record.node_columns import NodeBlock
from hcsp.record.schema import (
    FAILED_RGB,
    GOAL_RGB,
    ROOT_RGB,
    SOLUTION_TIME,
    SUCCEEDED_RGB,
    WORLD,
)
from hcsp.scene.frames import Frame
from hcsp.scene.loader import Scene

WALL_RGB = (120, 120, 130)


def _points(xyz: np.ndarray, radius: float, rgb: np.ndarray | None = None) -> list[Any]:
    """``Points3D`` columns of one point per row."""
    offsets = unit_offsets(len(xyz))
    columns = [POINTS.column("positions", xyz, offsets),
               POINTS.column("radii", np.full(len(xyz), radius), offsets)]
    if rgb is not None:
        columns.append(POINTS.column("colors", rgb_u32(rgb), offsets))
    return columns


def _transforms(translations: np.ndarray, quaternions: np.ndarray) -> list[Any]:
    """``Transform3D`` columns ``(n, 3)`` translations, ``(n, 4)`` quaternions ``xyzw``."""
    offsets = unit_offsets(len(translations))
    return [TRANSFORM.column("translation", translations, offsets),
            TRANSFORM.column("quaternion", quaternions, offsets)]


class WorldLogger:
    """No 3-D scene (a domain without geometry)."""

    def log_static(self, rec: rr.RecordingStream) -> None:
        """Log what never moves."""

    def add_block(self, block: NodeBlock, planning_time: np.ndarray) -> None:
        """Buffer the world at a flush's new nodes (``block``; succeeded or failed), each
        at its iteration and ``planning_time`` (s, one per node)."""

    def flush(self, rec: rr.RecordingStream) -> None:
        """Send the buffered rows (one ``send_columns`` per entity)."""

    def log_solution(self, rec: rr.RecordingStream, frames: list[Frame]) -> None:
        """Log the solution's frames on the ``solution_time`` timeline."""


class GateWorldLogger(WorldLogger):
    def __init__(self, scene: Scene) -> None:
        from hcsp.domains.gates import geometry as geo

        self.geo = geo
        self.world = scene.world
        # buffered rows: (iterations, planning times, xyz (k, 3), rgb (k, 3)) per block
        self._rows: list[tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]] = []

    def log_static(self, rec: rr.RecordingStream) -> None:
        centres, sizes = self.geo.blocked_boxes(self.world)
        rec.log(f"{WORLD}/walls", rr.Boxes3D(centers=centres, sizes=sizes, colors=WALL_RGB,
                                             fill_mode="solid"), static=True)
        rec.log(f"{WORLD}/openings", rr.LineStrips3D(self.geo.opening_segments(self.world),
                                                     colors=SUCCEEDED_RGB), static=True)
        rec.log(f"{WORLD}/start", rr.LineStrips3D(self.geo.start_segment(), colors=ROOT_RGB),
                static=True)

    def add_block(self, block: NodeBlock, planning_time: np.ndarray) -> None:
        keep, xy = self.geo.gate_points(block.states)  # not the root
        if not keep.any():
            return
        rgb = np.where(block.failed[keep, None], FAILED_RGB,
                       np.where(block.goal[keep, None], GOAL_RGB, SUCCEEDED_RGB))
        self._rows.append((block.iterations[keep], planning_time[keep], self.geo.gate_xyz(xy),
                           rgb))

    def flush(self, rec: rr.RecordingStream) -> None:
        if not self._rows:
            return
        its, seconds, xyz, rgb = (np.concatenate(c) for c in zip(*self._rows, strict=True))
        self._rows = []
        times = index(its, seconds)
        rec.send_columns(f"{WORLD}/samples", indexes=times, columns=_points(xyz, 0.03, rgb))
        rec.send_columns(f"{WORLD}/state", indexes=times, columns=_points(xyz, 0.07))

    def log_solution(self, rec: rr.RecordingStream, frames: list[Frame]) -> None:
        keep, xy = self.geo.gate_points([f.state for f in frames])
        if not keep.any():
            return
        xyz = self.geo.gate_xyz(xy)
        rec.send_columns(
            f"{WORLD}/solution/state",
            indexes=duration_index(SOLUTION_TIME, [f.t for f, k in zip(frames, keep.tolist(),
                                                                       strict=True) if k]),
            columns=_points(xyz, 0.07, np.tile(GOAL_RGB, (len(xyz), 1))),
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
        from hcsp.domains.manipulation.solution import joint_value_columns
        from hcsp.domains.manipulation.urdf_kinematics import UrdfKinematics
        from hcsp.domains.manipulation.urdf_models import load_urdf

        self.world = scene.world
        self._joint_value_columns = joint_value_columns
        self.robot = load_urdf(self.world.robot.urdf_path, max_texture_px=64)
        self._kinematics = UrdfKinematics(self.robot)
        # the links that carry a mesh, in the URDF's order, and each mesh's pose in its link
        self._geometry = self._kinematics.geometry
        self._links = list(dict.fromkeys(link for link, _ in self._geometry.values()))
        self.movable = tuple(self.world.movable)
        self._bodies = {spec.name: spec for spec in self.world.bodies.values()}
        # buffered rows: the states shown, their iterations and planning times (s)
        self._states: list[State] = []
        self._its: list[np.ndarray] = []
        self._seconds: list[np.ndarray] = []

    def _entity(self, link: str, geometry: str | None = None) -> str:
        """``world/robot/<link>``, or with ``geometry`` the entity of one of its meshes."""
        entity = f"{WORLD}/robot/{link.replace('/', '_')}"
        return entity if geometry is None else f"{entity}/{geometry.replace('/', '_')}"

    def log_static(self, rec: rr.RecordingStream) -> None:
        from hcsp.domains.manipulation.transforms import pose_to_matrix
        from hcsp.domains.manipulation.urdf_models import load_urdf

        graph = self.robot.scene.graph
        for node_name, (link, T_link_geom) in self._geometry.items():
            _, geometry_name = graph.get(node_name)
            entity = self._entity(link, node_name)
            rec.log(entity, rr.Transform3D(translation=T_link_geom[:3, 3],
                                           mat3x3=T_link_geom[:3, :3]), static=True)
            rec.log(entity, _mesh_of(self.robot.scene.geometry[geometry_name]), static=True)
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

    def _transforms(self, states: list[State]) -> list[tuple[str, np.ndarray, np.ndarray]]:
        """(entity, translations ``(n, 3)``, quaternions ``(n, 4)`` xyzw) of every robot
        link that carries a mesh and of each movable object that all ``states`` hold, in the
        world frame: forward kinematics of all states at once, one quaternion conversion for
        all. (Every state of a manipulation world holds every movable object's pose.)"""
        n = len(states)
        out: list[tuple[str, np.ndarray, np.ndarray]] = []
        if self._links:
            values = self._joint_value_columns(self.world, states)
            transforms = self._kinematics.link_transforms_batch(values, n=n)
            T = np.stack([transforms[link] for link in self._links])  # (links, n, 4, 4)
            quats = matrices_to_quats(T[:, :, :3, :3].reshape(-1, 3, 3)).reshape(
                len(self._links), n, 4)
            out = [(self._entity(link), T[k, :, :3, 3], quats[k])
                   for k, link in enumerate(self._links)]
        for name in self.movable:
            if all(name in s.parts for s in states):
                poses = np.array([s[name] for s in states], dtype=float)
                out.append((f"{WORLD}/bodies/{name.replace('/', '_')}", poses[:, :3],
                            poses[:, 3:]))
        return out

    def add_block(self, block: NodeBlock, planning_time: np.ndarray) -> None:
        # a failed edge's state may be an unreachable sample: not shown
        keep = np.flatnonzero(~block.failed | (block.parents < 0))
        self._states += [block.states[k] for k in keep.tolist()]
        self._its.append(block.iterations[keep])
        self._seconds.append(planning_time[keep])

    def flush(self, rec: rr.RecordingStream) -> None:
        if not self._states:
            return
        times = index(np.concatenate(self._its), np.concatenate(self._seconds))
        states, self._states, self._its, self._seconds = self._states, [], [], []
        for path, t, q in self._transforms(states):
            rec.send_columns(path, indexes=times, columns=_transforms(t, q))

    def log_solution(self, rec: rr.RecordingStream, frames: list[Frame]) -> None:
        if not frames:
            return
        times = duration_index(SOLUTION_TIME, [f.t for f in frames])
        for path, t, q in self._transforms([f.state for f in frames]):
            rec.send_columns(path, indexes=times, columns=_transforms(t, q))


def world_logger(scene: Scene) -> WorldLogger:
    """The 3-D logger for ``scene``'s domain."""
    if scene.domain == "gates":
        return GateWorldLogger(scene)
    if scene.domain == "manipulation":
        return ManipulationWorldLogger(scene)
    return WorldLogger()
