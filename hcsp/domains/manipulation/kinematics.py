"""Inverse kinematics of the arm: pybullet's solver with seeded random restarts.

The solver runs in its own pybullet client holding only the fixed-base arm
(``franka_panda/panda.urdf`` from ``pybullet_data``), so it never disturbs the
collision world. Targets are tool poses in the arm's base frame
(``T_arm_tool``: the tool frame in ``panda_link0``); the caller converts from
the world frame with the base pose. Every returned solution is verified by
forward kinematics (:class:`~hcsp.domains.manipulation.serial_chain.SerialChain`, from
the same URDF) and lies within the joint limits; collision checking is the
caller's job.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from hcsp.domains.manipulation.serial_chain import SerialChain
from hcsp.domains.manipulation.transforms import invert, matrix_to_pose, rotation_angle


@dataclass(frozen=True)
class IKResult:
    """Outcome of one IK query.

    Attributes:
        q: arm joint values (rad), shape ``(dof,)``, or None when none was found.
        reason: why not (one line), "" on success.
        attempts: restarts used.
        position_error_m, rotation_error_rad: residual of the returned solution
            (of the best attempt when none was accepted).
    """

    q: np.ndarray | None
    reason: str = ""
    attempts: int = 0
    position_error_m: float = float("inf")
    rotation_error_rad: float = float("inf")


class ArmIK:
    """IK for the arm's tool frame.

    Args:
        arm_urdf: absolute path of the arm-only URDF (fixed base).
        arm_joints: names of the arm's revolute joints, in order.
        hand_link: the link whose pose pybullet solves for.
        T_hand_tool: 4x4 pose of the tool frame in ``hand_link``.
        lower, upper: joint limits (rad), shape ``(dof,)``.
    """

    def __init__(
        self,
        arm_urdf: str,
        arm_joints: tuple[str, ...],
        hand_link: str,
        T_hand_tool: np.ndarray,
        lower: np.ndarray,
        upper: np.ndarray,
    ) -> None:
        from hcsp.domains.manipulation.quiet_pybullet import pb

        self._pb = pb
        self._client = pb.connect(pb.DIRECT)
        self._body = pb.loadURDF(arm_urdf, useFixedBase=True, physicsClientId=self._client)
        names: dict[str, int] = {}
        links: dict[str, int] = {}
        movable: list[int] = []
        for i in range(pb.getNumJoints(self._body, physicsClientId=self._client)):
            info = pb.getJointInfo(self._body, i, physicsClientId=self._client)
            names[info[1].decode()] = i
            links[info[12].decode()] = i
            if info[2] != pb.JOINT_FIXED:
                movable.append(i)
        missing = [j for j in arm_joints if j not in names]
        if missing:
            raise ValueError(f"{arm_urdf}: no joints {missing}")
        if hand_link not in links:
            raise ValueError(f"{arm_urdf}: no link {hand_link!r}")
        self.arm_joints = arm_joints
        self._arm_idx = [names[j] for j in arm_joints]
        self._movable = movable  # pybullet's IK works over every movable joint
        self._arm_pos = [movable.index(i) for i in self._arm_idx]
        self._hand = links[hand_link]
        self.T_hand_tool = np.asarray(T_hand_tool, dtype=float)
        self.T_tool_hand = invert(self.T_hand_tool)
        self.lower = np.asarray(lower, dtype=float)
        self.upper = np.asarray(upper, dtype=float)
        lo, hi = [], []
        for i in movable:
            info = pb.getJointInfo(self._body, i, physicsClientId=self._client)
            lo.append(float(info[8]))
            hi.append(float(info[9]))
        self._lo_all = lo
        self._hi_all = hi
        self._ranges = [h - lo_ for lo_, h in zip(lo, hi, strict=True)]
        base = pb.getBodyInfo(self._body, physicsClientId=self._client)[0].decode()
        self._chain = SerialChain(arm_urdf, base, hand_link, tuple(arm_joints))
        # Newton's linear rows are those of the hand's centre of mass (4 cm along its z
        # for the Panda): where pybullet's calculateJacobian, called with the link
        # state's local inertial position, put them when the search was tuned and
        # measured; the hand's origin converges to other solutions (other trees)
        self._jacobian_point = np.asarray(
            pb.getDynamicsInfo(self._body, self._hand, physicsClientId=self._client)[3],
            dtype=float)

    def close(self) -> None:
        if self._client is not None:
            self._pb.disconnect(physicsClientId=self._client)
            self._client = None  # type: ignore[assignment]

    def _set(self, q: np.ndarray) -> None:
        self._pb.resetJointStatesMultiDof(self._body, self._arm_idx,
                                          targetValues=[[float(v)] for v in q],
                                          physicsClientId=self._client)

    def fk(self, q: np.ndarray) -> np.ndarray:
        """4x4 tool pose in the arm's base frame for arm joints ``q`` (rad)."""
        return self._chain.fk(q) @ self.T_hand_tool

    def fk_batch(self, q: np.ndarray) -> np.ndarray:
        """``(n, 4, 4)`` tool poses in the arm's base frame for the rows of ``q``
        ``(n, dof)`` (rad)."""
        return self._chain.fk_batch(q) @ self.T_hand_tool

    def _errors(self, q: np.ndarray, T_target: np.ndarray,
                T_arm_hand: np.ndarray | None = None) -> tuple[float, float]:
        """Position (m) and rotation (rad) error of the tool at ``q`` from ``T_target``
        (``T_arm_hand``: the hand's pose at ``q`` when already known)."""
        T = self.fk(q) if T_arm_hand is None else T_arm_hand @ self.T_hand_tool
        return (
            float(np.linalg.norm(T[:3, 3] - T_target[:3, 3])),
            rotation_angle(T[:3, :3], T_target[:3, :3]),
        )

    def _newton(
        self, q: np.ndarray, T_target_hand: np.ndarray, *, steps: int = 8, damping: float = 1e-3
    ) -> tuple[np.ndarray, np.ndarray | None]:
        """Damped least-squares refinement of ``q`` towards the hand pose (pybullet's
        solver stalls a few millimetres short; this converges quadratically). The hand's
        pose and Jacobian come from :class:`~hcsp.domains.manipulation.serial_chain.SerialChain`.

        Returns the joints and, when it stopped converged, the hand's pose there
        (None after the last step: that pose is not computed)."""
        regularizer = damping**2 * np.eye(6)
        for _ in range(steps):
            T, J = self._chain.fk_jacobian(q, self._jacobian_point)
            e_pos = T_target_hand[:3, 3] - T[:3, 3]
            R_err = T_target_hand[:3, :3] @ T[:3, :3].T
            angle = rotation_angle(np.eye(3), R_err)
            if angle < 1e-9:
                e_rot = np.zeros(3)
            else:
                axis = np.array([R_err[2, 1] - R_err[1, 2], R_err[0, 2] - R_err[2, 0],
                                 R_err[1, 0] - R_err[0, 1]]) / (2 * np.sin(angle))
                e_rot = axis * angle
            if np.linalg.norm(e_pos) < 1e-5 and angle < 1e-4:
                return q, T
            e = np.concatenate([e_pos, e_rot])
            dq = J.T @ np.linalg.solve(J @ J.T + regularizer, e)
            q = np.clip(q + dq, self.lower, self.upper)  # projected onto the limits
        return q, None

    def solve(
        self,
        T_arm_tool: np.ndarray,
        rng: np.random.Generator,
        *,
        restarts: int = 8,
        refinements: int = 6,
        position_tolerance_m: float = 2e-3,
        rotation_tolerance_rad: float = 2e-2,
        q_seed: np.ndarray | None = None,
        accept: Callable[[np.ndarray], str | None] | None = None,
        conclusive: Callable[[float, float], bool] | None = None,
    ) -> IKResult:
        """A joint configuration putting the tool at ``T_arm_tool`` (4x4, arm base frame).

        Each restart starts from a configuration drawn uniformly within the
        limits (the first from ``q_seed`` when given) and uses it as the rest
        pose of pybullet's null-space solver, so restarts find different
        solutions; a solution is refined by re-solving from itself
        ``refinements`` times and accepted when within tolerances and limits.

        ``accept(q)`` returns None or why ``q`` is rejected. After a rejection
        ``conclusive(slack_m, slack_rad)`` (when given) says whether it holds for
        every solution of this target, whose tool poses differ from the rejected
        one's by at most ``slack_m`` (m) and ``slack_rad`` (rad), twice the
        tolerances (see :mod:`hcsp.domains.manipulation.tool_contacts`); if so the
        remaining restarts are skipped. Their random starts are still drawn, so
        ``rng`` advances as it does when every restart runs and fails.
        """
        T_target_hand = np.asarray(T_arm_tool, dtype=float) @ self.T_tool_hand
        T_target_tool = T_target_hand @ self.T_hand_tool
        pose = matrix_to_pose(T_target_hand)
        pos, orn = pose[:3].tolist(), pose[3:].tolist()
        best = (float("inf"), float("inf"))
        rejected = ""
        n_mov = len(self._movable)
        for attempt in range(1, restarts + 1):
            if attempt == 1 and q_seed is not None:
                q0 = np.clip(np.asarray(q_seed, dtype=float), self.lower, self.upper)
            else:
                q0 = rng.uniform(self.lower, self.upper)
            rest = [0.0] * n_mov
            for k, v in zip(self._arm_pos, q0, strict=True):
                rest[k] = float(v)
            q = q0
            for _ in range(refinements):
                self._set(q)
                sol = self._pb.calculateInverseKinematics(
                    self._body,
                    self._hand,
                    pos,
                    orn,
                    lowerLimits=self._lo_all,
                    upperLimits=self._hi_all,
                    jointRanges=self._ranges,
                    restPoses=rest,
                    maxNumIterations=100,
                    residualThreshold=1e-6,
                    physicsClientId=self._client,
                )
                q = np.array([sol[k] for k in self._arm_pos], dtype=float)
                q, T_arm_hand = self._newton(q, T_target_hand)
                pe, re = self._errors(q, T_target_tool, T_arm_hand)
                if pe < position_tolerance_m and re < rotation_tolerance_rad:
                    break
            if (pe, re) < best:
                best = (pe, re)
            inside = bool(np.all(q >= self.lower - 1e-9) and np.all(q <= self.upper + 1e-9))
            if pe < position_tolerance_m and re < rotation_tolerance_rad and inside:
                q = np.clip(q, self.lower, self.upper)
                why = None if accept is None else accept(q)
                if why is None:
                    return IKResult(q, "", attempt, pe, re)
                rejected = why
                if conclusive is not None and conclusive(2 * position_tolerance_m,
                                                         2 * rotation_tolerance_rad):
                    rng.uniform(self.lower, self.upper, size=(restarts - attempt, self.lower.size))
                    return IKResult(
                        None, f"IK: every solution is invalid, the tool pose itself collides "
                        f"(seen at restart {attempt} of {restarts}): {rejected}", attempt, pe, re,
                    )
        if rejected:
            return IKResult(
                None, f"IK solutions in {restarts} restarts all invalid, e.g. {rejected}",
                restarts, *best,
            )
        return IKResult(
            None,
            f"IK found no solution within the joint limits in {restarts} restarts "
            f"(best residual {best[0] * 1000:.1f} mm, {best[1]:.3f} rad)",
            restarts,
            *best,
        )
