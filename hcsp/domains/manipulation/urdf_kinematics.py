"""Forward kinematics of a yourdfpy URDF model in numpy, without its scene graph.

yourdfpy's ``update_cfg`` rebuilds trimesh scene-graph caches on every call
(about 7 ms for the mobile Panda); a recording of a solution needs the pose of
every visual geometry at hundreds of frames. :class:`UrdfKinematics` walks the
joint tree once per configuration instead (about 0.1 ms), or once for a whole
batch of configurations.
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np
import yourdfpy


def _axis_angle(axis: np.ndarray, angle: np.ndarray) -> np.ndarray:
    """Rotations ``(n, 3, 3)`` about the unit ``axis`` by ``angle`` ``(n,)`` (rad)."""
    x, y, z = axis / np.linalg.norm(axis)
    c, s = np.cos(angle), np.sin(angle)
    C = 1.0 - c
    return np.stack([
        np.stack([c + x * x * C, x * y * C - z * s, x * z * C + y * s], axis=-1),
        np.stack([y * x * C + z * s, c + y * y * C, y * z * C - x * s], axis=-1),
        np.stack([z * x * C - y * s, z * y * C + x * s, c + z * z * C], axis=-1),
    ], axis=-2)


class UrdfKinematics:
    """World transforms of a URDF's links and visual geometries for joint values.

    Args:
        urdf: a model loaded with its scene (``yourdfpy.URDF``, e.g. from
            :func:`hcsp.domains.manipulation.urdf_models.load_urdf`); its base link
            is the world frame.
    """

    def __init__(self, urdf: yourdfpy.URDF) -> None:
        self.base = urdf.base_link
        joints = {j.child: j for j in urdf.robot.joints}
        order, seen = [], {self.base}
        pending = list(urdf.robot.joints)
        while pending:  # parents before children
            ready = [j for j in pending if j.parent in seen]
            if not ready:
                raise ValueError("the URDF's joints do not form a tree from its base link")
            for j in ready:
                order.append(j)
                seen.add(j.child)
            pending = [j for j in pending if j.child not in seen]
        self.joints = order
        self._by_child = joints
        # each visual geometry: its link and its pose in that link (from the zero configuration)
        graph = urdf.scene.graph
        zero = self.link_transforms({})
        self.geometry: dict[str, tuple[str, np.ndarray]] = {}
        urdf.update_cfg(np.zeros(len(urdf.actuated_joint_names)))
        for node in graph.nodes_geometry:
            link = graph.transforms.parents[node]
            T_world_geom = graph.get(node)[0]
            self.geometry[node] = (link, np.linalg.inv(zero[link]) @ T_world_geom)

    def link_transforms(self, values: Mapping[str, float]) -> dict[str, np.ndarray]:
        """Link name -> 4×4 world transform for joint ``values`` (missing joints at 0;
        mimic joints follow their driver)."""
        batch = self.link_transforms_batch({k: np.array([v], dtype=float)
                                            for k, v in values.items()}, n=1)
        return {link: T[0] for link, T in batch.items()}

    def link_transforms_batch(self, values: Mapping[str, np.ndarray], *,
                              n: int) -> dict[str, np.ndarray]:
        """Link name -> ``(n, 4, 4)`` world transforms for ``n`` configurations
        (``values``: joint name -> ``(n,)``; missing joints at 0)."""
        zero = np.zeros(n)
        out = {self.base: np.broadcast_to(np.eye(4), (n, 4, 4))}
        for j in self.joints:
            if j.mimic is not None:
                q = j.mimic.multiplier * values.get(j.mimic.joint, zero) + j.mimic.offset
            else:
                q = values.get(j.name, zero)
            origin = j.origin if j.origin is not None else np.eye(4)
            T = out[j.parent] @ origin
            if j.type in ("revolute", "continuous", "prismatic"):
                M = np.broadcast_to(np.eye(4), (n, 4, 4)).copy()
                axis = np.asarray(j.axis, dtype=float)
                if j.type == "prismatic":
                    M[:, :3, 3] = axis[None, :] * np.asarray(q, dtype=float)[:, None]
                else:
                    M[:, :3, :3] = _axis_angle(axis, np.asarray(q, dtype=float))
                T = T @ M
            out[j.child] = T
        return out

    def geometry_transforms(self, values: Mapping[str, float]) -> dict[str, np.ndarray]:
        """Visual geometry node -> 4×4 world transform for joint ``values``."""
        links = self.link_transforms(values)
        return {node: links[link] @ T for node, (link, T) in self.geometry.items()}
