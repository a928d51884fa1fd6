"""The manipulation domain's geometric predicates on hand-made states, tolerance edges included."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from hcsp.core.registry import GEOMETRIC_PREDICATES, geometric_predicate
from hcsp.core.state import Attachment, State
from hcsp.domains.manipulation.predicates import (
    NEXT_TO_MAX_M,
    ON_HEIGHT_TOL_M,
    ON_TILT_RAD,
    graspable,
    near,
    near_origin,
    next_to,
    on,
    robot_is_grasping,
    same,
)
from hcsp.domains.manipulation.transforms import matrix_to_quat, rpy_to_matrix
from hcsp.scene import load_scene

SCENE = Path(__file__).resolve().parents[3] / "scenes" / "table_rearrangement.yaml"
TABLE_TOP = 0.626  # the table's bounding-box top (the slab's 0.625 plus pybullet's 1 mm margin)
BLOCK = 0.05


@pytest.fixture(scope="module")
def scene():
    return load_scene(SCENE)


def _pose(x: float, y: float, z: float, *, roll: float = 0.0, yaw: float = 0.0) -> list[float]:
    return [x, y, z, *matrix_to_quat(rpy_to_matrix(roll, 0.0, yaw))]


def _with(scene, **poses) -> State:
    return scene.start_state.with_parts(**{k: np.array(v) for k, v in poses.items()})


def test_the_registry_names_the_thesis_predicates() -> None:
    names = {p.name for (d, _), p in GEOMETRIC_PREDICATES.items() if d == "manipulation"}
    assert {"On", "NextTo", "RobotIsGrasping", "Graspable"} <= names
    assert geometric_predicate("manipulation", "nextto").fn is next_to  # case-insensitive
    with pytest.raises(KeyError, match="no geometric definition in domain 'gates'"):
        geometric_predicate("gates", "On")


def test_the_start_of_the_scene(scene) -> None:
    w, s = scene.world, scene.start_state
    assert on(w, s, "A", "T") and on(w, s, "B", "T") and on(w, s, "C", "A")
    assert not on(w, s, "C", "T") and not on(w, s, "A", "C") and not on(w, s, "T", "A")
    assert next_to(w, s, "A", "B") and next_to(w, s, "B", "A")
    assert not next_to(w, s, "A", "C")  # C is on A, not beside it on one support
    assert near(w, s, "A", "C") and near(w, s, "A", "B")  # Near: any supports
    assert not near(w, s, "A", "A") and not near(w, s, "A", "T")  # T is not movable
    assert not any(robot_is_grasping(w, s, b) for b in "ABC")
    assert all(graspable(w, s, b) for b in "ABC") and not graspable(w, s, "T")


@pytest.mark.parametrize(
    ("dz", "expected"),
    [(0.0, True), (ON_HEIGHT_TOL_M - 1e-4, True), (-(ON_HEIGHT_TOL_M - 1e-4), True),
     (ON_HEIGHT_TOL_M + 1e-4, False), (0.02, False)],
)
def test_on_the_table_height_tolerance(scene, dz: float, expected: bool) -> None:
    s = _with(scene, B=_pose(0.3, -0.2, TABLE_TOP + dz))
    assert on(scene.world, s, "B", "T") is expected


@pytest.mark.parametrize(
    ("dz", "expected"), [(0.001, True), (ON_HEIGHT_TOL_M - 1e-4, True),
                         (ON_HEIGHT_TOL_M + 1e-4, False)],
)
def test_on_a_block_height_tolerance(scene, dz: float, expected: bool) -> None:
    a = scene.start_state["A"]
    s = _with(scene, C=_pose(a[0], a[1], a[2] + BLOCK + dz))
    assert on(scene.world, s, "C", "A") is expected


@pytest.mark.parametrize(
    ("dx", "expected"),
    [(0.0, True), (BLOCK / 2 - 1e-4, True), (BLOCK / 2 + 1e-4, False), (0.04, False)],
)
def test_on_a_block_needs_the_centre_over_its_top(scene, dx: float, expected: bool) -> None:
    a = scene.start_state["A"]
    s = _with(scene, C=_pose(a[0] + dx, a[1], a[2] + BLOCK + 0.001))
    assert on(scene.world, s, "C", "A") is expected


def test_on_a_rotated_block_uses_its_own_frame(scene) -> None:
    # A turned 45°: a point 0.024 m out along world x is inside its square; along its
    # diagonal 0.034 m is inside too (half diagonal 0.035), 0.036 is not
    a = scene.start_state["A"]
    base = dict(A=_pose(a[0], a[1], a[2], yaw=math.pi / 4))
    for d, expected in ((0.034, True), (0.036, False)):
        s = _with(scene, **base, C=_pose(a[0] + d, a[1], a[2] + BLOCK + 0.001))
        assert on(scene.world, s, "C", "A") is expected, d


def test_on_the_table_edge(scene) -> None:
    top = scene.world.surface("T")
    inside = _with(scene, B=_pose(top.half_x - 0.001, 0.0, TABLE_TOP))
    outside = _with(scene, B=_pose(top.half_x + 0.001, 0.0, TABLE_TOP))
    assert on(scene.world, inside, "B", "T") and not on(scene.world, outside, "B", "T")


@pytest.mark.parametrize(("tilt", "expected"),
                         [(ON_TILT_RAD - 0.01, True), (ON_TILT_RAD + 0.01, False)])
def test_on_needs_the_block_upright(scene, tilt: float, expected: bool) -> None:
    s = _with(scene, B=_pose(0.3, -0.2, TABLE_TOP, roll=tilt))
    assert on(scene.world, s, "B", "T") is expected


def test_a_held_block_is_on_nothing_and_supports_nothing(scene) -> None:
    w, s = scene.world, scene.start_state
    held = s.attach(Attachment("C", w.robot.tool_link, np.eye(4)))
    assert robot_is_grasping(w, held, "C") and not robot_is_grasping(w, held, "A")
    held_a = s.attach(Attachment("A", w.robot.tool_link, np.eye(4)))
    # C's pose part is unchanged, but A (its support) is held now: A is wherever the hand is
    assert not on(w, held, "C", "A")
    assert not on(w, held_a, "A", "T") and not on(w, held_a, "C", "A")
    assert not next_to(w, held_a, "A", "B")


@pytest.mark.parametrize(
    ("d", "expected"),
    [(0.06, True), (NEXT_TO_MAX_M - 1e-3, True), (NEXT_TO_MAX_M + 1e-3, False), (0.4, False)],
)
def test_next_to_distance_band(scene, d: float, expected: bool) -> None:
    a = scene.start_state["A"]
    s = _with(scene, C=_pose(a[0] - d, a[1], TABLE_TOP))
    assert next_to(scene.world, s, "C", "A") is expected
    assert next_to(scene.world, s, "A", "C") is expected  # symmetric


def test_next_to_needs_one_common_support(scene) -> None:
    # B lifted onto nothing (hovering 3 cm above the table) is close to A but on no support
    a = scene.start_state["A"]
    s = _with(scene, B=_pose(a[0] + 0.09, a[1], TABLE_TOP + 0.03))
    assert not next_to(scene.world, s, "A", "B")
    # C stacked on B while A stands on the table: different supports
    b = scene.start_state["B"]
    s = _with(scene, C=_pose(b[0], b[1], b[2] + BLOCK + 0.001))
    assert not next_to(scene.world, s, "C", "A")


def test_near_is_the_horizontal_distance_wherever_the_objects_rest(scene) -> None:
    a = scene.start_state["A"]
    lifted = _with(scene, B=_pose(a[0] + NEXT_TO_MAX_M - 1e-3, a[1], a[2] + 0.3))
    assert near(scene.world, lifted, "A", "B") and not next_to(scene.world, lifted, "A", "B")
    far = _with(scene, B=_pose(a[0] + NEXT_TO_MAX_M + 1e-3, a[1], a[2]))
    assert not near(scene.world, far, "A", "B")


def test_near_origin_measures_to_a_static_bodys_frame_origin(scene) -> None:
    """``NearOrigin(a, T)``: a's centre within NEXT_TO_MAX_M of the table's frame origin
    (the world origin here) horizontally; a static ``a`` is never near anything."""
    w = scene.world
    inside = _with(scene, A=_pose(NEXT_TO_MAX_M - 1e-3, 0.0, TABLE_TOP))
    outside = _with(scene, A=_pose(0.0, -(NEXT_TO_MAX_M + 1e-3), TABLE_TOP))
    assert near_origin(w, inside, "A", "T") and not near_origin(w, outside, "A", "T")
    assert not near_origin(w, inside, "T", "A") and not near_origin(w, inside, "A", "A")
    # to a movable body: its frame where it stands in the state
    assert near_origin(w, scene.start_state, "A", "B")  # 9 cm apart
    far = _with(scene, B=_pose(0.3, -0.25, TABLE_TOP))
    assert not near_origin(w, far, "A", "B")


def test_same_names_one_body_whatever_the_state(scene) -> None:
    assert same(scene.world, scene.start_state, "A", "A")
    assert not same(scene.world, scene.start_state, "A", "B")
