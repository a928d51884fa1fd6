"""Our numpy forward kinematics agrees with yourdfpy's scene graph."""

from __future__ import annotations

import numpy as np

from hcsp.domains.manipulation.robot import RobotModel
from hcsp.domains.manipulation.urdf_kinematics import UrdfKinematics
from hcsp.domains.manipulation.urdf_models import load_urdf


def test_geometry_poses_match_yourdfpy(robot: RobotModel) -> None:
    urdf = load_urdf(robot.urdf_path, max_texture_px=16)
    kin = UrdfKinematics(urdf)
    names = list(urdf.actuated_joint_names)
    rng = np.random.default_rng(7)
    for _ in range(10):
        q = rng.uniform(-1.5, 1.5, len(names))
        q[names.index("panda_finger_joint1")] = rng.uniform(0.0, 0.04)
        urdf.update_cfg(q)
        ours = kin.geometry_transforms(dict(zip(names, q, strict=True)))
        assert set(ours) == set(urdf.scene.graph.nodes_geometry)
        for node, T in ours.items():
            np.testing.assert_allclose(T, urdf.scene.graph.get(node)[0], atol=1e-12)


def test_mimic_finger_follows_its_driver(robot: RobotModel) -> None:
    kin = UrdfKinematics(load_urdf(robot.urdf_path, max_texture_px=16))
    closed = kin.link_transforms({"panda_finger_joint1": 0.0})
    opened = kin.link_transforms({"panda_finger_joint1": 0.04})
    gap_closed = np.linalg.norm(closed["panda_leftfinger"][:3, 3]
                                - closed["panda_rightfinger"][:3, 3])
    gap_open = np.linalg.norm(opened["panda_leftfinger"][:3, 3]
                              - opened["panda_rightfinger"][:3, 3])
    assert abs((gap_open - gap_closed) - 0.08) < 1e-9
