"""Task Space Regions (Berenson, Srinivasa, Kuffner 2011), as used by the TSR action (§3.2.4).

A TSR is three things:

* ``T0_w``: the TSR's frame ``w`` in the world (4x4);
* ``Tw_e``: the end-effector (tool) offset within ``w`` (4x4);
* ``Bw``: a 6x2 array of bounds ``[[xmin, xmax], [ymin, ymax], [zmin, zmax],
  [rollmin, rollmax], [pitchmin, pitchmax], [yawmin, yawmax]]`` (metres,
  radians) on the displacement of ``w`` allowed by the region.

A tool pose ``T0_e`` is in the region when ``T0_e = T0_w @ D(d) @ Tw_e`` for
some displacement ``d`` (x, y, z, roll, pitch, yaw) within ``Bw``.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from hcsp.domains.manipulation.transforms import invert, matrix_to_xyzrpy, xyzrpy_to_matrix


@dataclass(frozen=True)
class TSR:
    """One Task Space Region (see the module docstring for the frames)."""

    T0_w: np.ndarray = field(default_factory=lambda: np.eye(4))
    Tw_e: np.ndarray = field(default_factory=lambda: np.eye(4))
    Bw: np.ndarray = field(default_factory=lambda: np.zeros((6, 2)))

    def __post_init__(self) -> None:
        for name, shape in (("T0_w", (4, 4)), ("Tw_e", (4, 4)), ("Bw", (6, 2))):
            value = np.array(getattr(self, name), dtype=float)
            if value.shape != shape:
                raise ValueError(f"TSR {name} must have shape {shape}, got {value.shape}")
            if not np.all(np.isfinite(value)):
                raise ValueError(f"TSR {name} must be finite")
            value.setflags(write=False)
            object.__setattr__(self, name, value)
        if np.any(self.Bw[:, 0] > self.Bw[:, 1]):
            raise ValueError("TSR Bw: every lower bound must be <= its upper bound")
        if np.any(self.Bw[3:, 1] - self.Bw[3:, 0] > 2 * math.pi + 1e-9):
            raise ValueError("TSR Bw: an angle range wider than 2 pi")

    @classmethod
    def from_lists(
        cls,
        *,
        T0_w: Sequence[float],
        Tw_e: Sequence[float] = (0, 0, 0, 0, 0, 0),
        Bw: Sequence[Sequence[float]],
    ) -> TSR:
        """A TSR from ``(x, y, z, roll, pitch, yaw)`` frames and a 6x2 bound list."""
        return cls(xyzrpy_to_matrix(T0_w), xyzrpy_to_matrix(Tw_e), np.asarray(Bw, dtype=float))

    def sample_displacement(self, rng: np.random.Generator) -> np.ndarray:
        """A displacement ``(x, y, z, roll, pitch, yaw)`` uniform within ``Bw``."""
        return rng.uniform(self.Bw[:, 0], self.Bw[:, 1])

    def sample(self, rng: np.random.Generator) -> np.ndarray:
        """A tool pose ``T0_e`` (4x4, world) drawn uniformly from the region's displacements."""
        return self.T0_w @ xyzrpy_to_matrix(self.sample_displacement(rng)) @ self.Tw_e

    def displacement_error(self, T0_e: np.ndarray) -> np.ndarray:
        """How far ``T0_e`` lies outside ``Bw``, per coordinate (6,), 0 inside.

        The displacement is ``inv(T0_w) @ T0_e @ inv(Tw_e)`` as (x, y, z, roll,
        pitch, yaw); each angle is compared with its bounds modulo 2 pi.
        """
        d = matrix_to_xyzrpy(invert(self.T0_w) @ np.asarray(T0_e, dtype=float) @ invert(self.Tw_e))
        err = np.zeros(6)
        for i in range(6):
            lo, hi = self.Bw[i]
            v = d[i]
            if i >= 3:  # pick the 2 pi-equivalent of the angle nearest the interval
                mid = 0.5 * (lo + hi)
                v = mid + (v - mid + math.pi) % (2 * math.pi) - math.pi
            err[i] = lo - v if v < lo else (v - hi if v > hi else 0.0)
        return err

    def distance(self, T0_e: np.ndarray) -> float:
        """Euclidean norm of :meth:`displacement_error` (metres and radians mixed, 0 inside)."""
        return float(np.linalg.norm(self.displacement_error(T0_e)))

    def contains(self, T0_e: np.ndarray, *, tolerance: float = 1e-6) -> bool:
        return self.distance(T0_e) <= tolerance
