"""The numpy arm chain the IK's Newton steps use agrees with pybullet and with itself."""

from __future__ import annotations

import numpy as np
import pybullet as pb
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from hcsp.domains.manipulation.kinematics import ArmIK
from hcsp.domains.manipulation.robot import RobotModel, mobile_panda
from hcsp.domains.manipulation.serial_chain import SerialChain
from hcsp.domains.manipulation.transforms import pose_to_matrix


@pytest.fixture(scope="module")
def robot() -> RobotModel:
    return mobile_panda()


@pytest.fixture(scope="module")
def ik(robot: RobotModel) -> ArmIK:
    lo = np.array([robot.joint_limits[j][0] for j in robot.arm_joints])
    hi = np.array([robot.joint_limits[j][1] for j in robot.arm_joints])
    solver = ArmIK(robot.arm_urdf, robot.arm_joints, robot.hand_link, robot.T_hand_tool, lo, hi)
    yield solver
    solver.close()


def _pybullet_hand(ik: ArmIK, q: np.ndarray) -> np.ndarray:
    ik._set(q)
    link = pb.getLinkState(ik._body, ik._hand, computeForwardKinematics=True,
                           physicsClientId=ik._client)
    return pose_to_matrix([*link[4], *link[5]])


def _unit(ik: ArmIK) -> st.SearchStrategy[np.ndarray]:
    return st.lists(st.floats(0.0, 1.0), min_size=7, max_size=7).map(
        lambda u: ik.lower + np.asarray(u) * (ik.upper - ik.lower))


def test_hand_pose_matches_pybullet_over_random_configurations(ik: ArmIK) -> None:
    rng = np.random.default_rng(7)
    worst = 0.0
    for _ in range(200):
        q = rng.uniform(ik.lower, ik.upper)
        worst = max(worst, float(np.abs(ik._chain.fk(q) - _pybullet_hand(ik, q)).max()))
    # pybullet composes its link frames in lower precision: a micrometre is far
    # below the IK's 2 mm / 0.02 rad tolerances, a wrong joint would be centimetres
    assert worst < 1e-6


def test_jacobian_matches_pybullet_at_the_hands_centre_of_mass(ik: ArmIK) -> None:
    rng = np.random.default_rng(8)
    n = len(ik._movable)
    for _ in range(20):
        q = rng.uniform(ik.lower, ik.upper)
        ik._set(q)
        link = pb.getLinkState(ik._body, ik._hand, computeForwardKinematics=True,
                               physicsClientId=ik._client)
        joints = [0.0] * n
        for k, v in zip(ik._arm_pos, q, strict=True):
            joints[k] = float(v)
        jl, ja = pb.calculateJacobian(ik._body, ik._hand, list(link[2]), joints, [0.0] * n,
                                      [0.0] * n, physicsClientId=ik._client)
        J_pb = np.vstack([np.asarray(jl)[:, ik._arm_pos], np.asarray(ja)[:, ik._arm_pos]])
        _, J = ik._chain.fk_jacobian(q, ik._jacobian_point)
        np.testing.assert_allclose(J, J_pb, atol=1e-6)
        _, J_origin = ik._chain.fk_jacobian(q)
        assert np.abs(J_origin[:3] - J_pb[:3]).max() > 1e-3  # the point does matter


@settings(max_examples=40, deadline=None)
@given(data=st.data())
def test_jacobian_is_the_derivative_of_fk(ik: ArmIK, data: st.DataObject) -> None:
    q = data.draw(_unit(ik))
    point = np.array([0.01, -0.02, 0.1])
    T, J = ik._chain.fk_jacobian(q, point)
    np.testing.assert_allclose(T, ik._chain.fk(q), atol=1e-12)
    eps = 1e-6
    for k in range(7):
        dq = np.zeros(7)
        dq[k] = eps
        Tp, Tm = ik._chain.fk(q + dq), ik._chain.fk(q - dq)
        v = ((Tp[:3, :3] @ point + Tp[:3, 3]) - (Tm[:3, :3] @ point + Tm[:3, 3])) / (2 * eps)
        np.testing.assert_allclose(J[:3, k], v, atol=1e-7)
        # angular: the skew part of dR Rᵀ
        W = (Tp[:3, :3] - Tm[:3, :3]) / (2 * eps) @ T[:3, :3].T
        np.testing.assert_allclose(J[3:, k], [W[2, 1], W[0, 2], W[1, 0]], atol=1e-7)


def test_newton_converges_to_a_reachable_pose(ik: ArmIK) -> None:
    rng = np.random.default_rng(9)
    for _ in range(30):
        q_goal = rng.uniform(ik.lower, ik.upper)
        T_goal_hand = ik._chain.fk(q_goal)
        q0 = np.clip(q_goal + rng.normal(0.0, 0.05, 7), ik.lower, ik.upper)
        q, T = ik._newton(q0, T_goal_hand, steps=30)
        assert T is not None  # stopped converged
        assert np.linalg.norm(T[:3, 3] - T_goal_hand[:3, 3]) < 1e-5
        np.testing.assert_allclose(T, ik._chain.fk(q), atol=1e-12)  # the pose at q
        assert np.all(q >= ik.lower) and np.all(q <= ik.upper)


def test_a_chain_that_is_not_the_named_joints_is_refused(robot: RobotModel) -> None:
    with pytest.raises(ValueError, match="expected the revolute or prismatic joints"):
        SerialChain(robot.arm_urdf, "panda_link0", robot.hand_link, robot.arm_joints[:6])
    with pytest.raises(ValueError, match="no link 'nowhere'"):
        SerialChain(robot.arm_urdf, "panda_link0", "nowhere", robot.arm_joints)
    with pytest.raises(ValueError, match="does not descend"):
        SerialChain(robot.arm_urdf, robot.hand_link, "panda_link0", ())
