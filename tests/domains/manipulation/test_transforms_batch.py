"""The vectorized rotation -> quaternion conversion agrees with the scalar one."""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from hcsp.domains.manipulation.transforms import matrices_to_quats, matrix_to_quat, quat_to_matrix


@settings(max_examples=50, deadline=None)
@given(st.lists(st.lists(st.floats(-1, 1), min_size=4, max_size=4), min_size=1, max_size=20))
def test_matrices_to_quats_matches_matrix_to_quat(raw) -> None:
    q = np.array(raw, dtype=float) + np.array([0.0, 0.0, 0.0, 1e-3])
    q /= np.linalg.norm(q, axis=1, keepdims=True)
    R = np.array([quat_to_matrix(x) for x in q])
    ours = matrices_to_quats(R)
    for k in range(len(R)):
        np.testing.assert_allclose(ours[k], matrix_to_quat(R[k]), atol=1e-12)
        np.testing.assert_allclose(quat_to_matrix(ours[k]), R[k], atol=1e-12)


def test_each_branch() -> None:
    # trace > 0, and the three 180-degree turns (x, y, z largest)
    R = np.array([np.eye(3), np.diag([1.0, -1.0, -1.0]), np.diag([-1.0, 1.0, -1.0]),
                  np.diag([-1.0, -1.0, 1.0])])
    np.testing.assert_allclose(matrices_to_quats(R),
                               [[0, 0, 0, 1], [1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0]],
                               atol=1e-12)
