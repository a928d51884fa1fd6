"""Trajectories: the edges of the trajectory graph (thesis §2.1, the τ_i)."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from hcsp.core.state import same_bits


@dataclass(frozen=True, eq=False)
class Trajectory:
    """A path of one joint group between two states, or a virtual step.

    Attributes:
        group: the part of the state that moves (e.g. ``"arm"``, ``"base"``,
            ``"p"`` for the gate domain); for a virtual step, what it changes
            (``"grasp"``, ``"release"``).
        waypoints: array of shape ``(k, dof)`` in the group's own units
            (radians / metres); empty ``(0, 0)`` for a virtual trajectory.
        virtual: True for steps that are not motions (grasp, release, a
            mechanism switching, §2.2 item 4).
        duration_s: execution time of the trajectory in seconds.
    """

    group: str
    waypoints: np.ndarray = field(default_factory=lambda: np.zeros((0, 0)))
    virtual: bool = False
    duration_s: float = 0.0

    def __post_init__(self) -> None:
        wp = np.array(self.waypoints, dtype=np.float64, copy=True)
        if wp.ndim == 1:
            wp = wp.reshape(-1, 1)
        wp.setflags(write=False)
        object.__setattr__(self, "waypoints", wp)

    @classmethod
    def virtual_step(cls, group: str, *, duration_s: float = 0.0) -> Trajectory:
        """A trajectory that changes discrete state only."""
        return cls(group=group, virtual=True, duration_s=duration_s)

    @property
    def length(self) -> float:
        """Sum of Euclidean distances between consecutive waypoints."""
        if len(self.waypoints) < 2:
            return 0.0
        return float(np.linalg.norm(np.diff(self.waypoints, axis=0), axis=1).sum())

    def reversed(self) -> Trajectory:
        """The same path traversed backwards (trajectories are reversible, ch. 6)."""
        return Trajectory(self.group, self.waypoints[::-1], self.virtual, self.duration_s)

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, Trajectory):
            return NotImplemented
        return (
            self.group == other.group
            and self.virtual == other.virtual
            and self.duration_s == other.duration_s
            and same_bits(self.waypoints, other.waypoints)
        )

    def __hash__(self) -> int:
        return hash((self.group, self.virtual, self.waypoints.tobytes()))

    def to_dict(self) -> dict:
        return {
            "group": self.group,
            "waypoints": self.waypoints.tolist(),
            "virtual": self.virtual,
            "duration_s": self.duration_s,
        }
