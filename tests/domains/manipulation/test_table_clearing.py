"""Table clearing (§4.3) pieces: the slide, the plate's edge grasp, the goal predicate, placements.

The actions are the ones the scenes configure (found by name in the loaded
hierarchies), run on the real pybullet world and IK: the slide on a clear
table (``table_clearing_blocked_0.yaml``) and with glass_1 in the plate's way
(``table_clearing_blocked_1.yaml``).
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from hcsp.core.action import ExpansionContext, find_action
from hcsp.core.state import Attachment, State
from hcsp.domains.manipulation.samplers import SAMPLERS, SampleFailure
from hcsp.domains.manipulation.tabletop import blocks_slide, edge, edge_status, support, tilt
from hcsp.domains.manipulation.transforms import matrix_to_pose
from hcsp.scene import load_scene

SCENES = Path(__file__).resolve().parents[3] / "scenes"
CTX = ExpansionContext(node_id=1, iteration=1)


@pytest.fixture(scope="module")
def clear():
    return load_scene(SCENES / "table_clearing_blocked_0.yaml")


@pytest.fixture(scope="module")
def blocked():
    return load_scene(SCENES / "table_clearing_blocked_1.yaml")


def _run(scene, name: str, state: State, *, seeds=range(8)):
    """Sample and plan action ``name`` from ``state``: the first seed that works."""
    action = find_action(scene.root, name)
    reasons = []
    for seed in seeds:
        rng = np.random.default_rng([seed, 7])
        sample = action.sample(state, rng, CTX)
        if sample.target is None:
            reasons.append(sample.reason)
            continue
        result = action.plan(state, sample.target, rng, CTX)
        if result.ok:
            return result.reached if result.reached is not None else sample.target, result
        reasons.append(result.reason)
    return None, reasons


def _attached(scene) -> State:
    """The start state with the hand on the plate's top and the plate attached."""
    state, _ = _run(scene, "reach_plate_top", scene.start_state)
    assert state is not None
    state, _ = _run(scene, "attach_plate", state)
    assert state is not None and "plate" in state.attachments
    return state


def test_the_slide_keeps_the_plate_on_the_table_plane_and_ends_at_the_edge(clear) -> None:
    w = clear.world
    start = _attached(clear)
    z0 = w.object_pose(start, "plate")[2]
    end, result = _run(clear, "slide_to_edge", start)
    assert end is not None, result
    path = result.trajectory.waypoints
    assert path.shape[1] == 7 and len(path) > 10
    assert np.abs(np.diff(path, axis=0)).max() <= w.motion.max_step + 1e-9
    for q in path:  # every waypoint: the held plate level, upright, on the table
        pose = w.object_pose(w.with_group(start, "arm", q), "plate")
        assert abs(pose[2] - z0) < 1e-3
        assert tilt(pose) < 3e-3
        assert w.collision.collision(w.with_group(start, "arm", q)) is None
    status = edge_status(w, end, "plate")
    assert status.edge is not None and status.edge.name == "+x"
    assert 0.06 - 1e-3 <= status.overhang <= 0.08 + 1e-3
    assert status.held and not status.at_edge()
    released, _ = _run(clear, "detach_plate", end)
    assert edge_status(w, released, "plate").at_edge()


def test_a_glass_in_the_way_fails_the_slide_naming_it(blocked) -> None:
    start = _attached(blocked)
    end, reasons = _run(blocked, "slide_to_edge", start, seeds=range(3))
    assert end is None
    assert all("collides with glass_1" in r for r in reasons), reasons
    assert any("straight line: collision after" in r for r in reasons), reasons


def test_the_edge_grasp_needs_the_plate_at_the_edge(clear) -> None:
    w = clear.world
    grasp = SAMPLERS["plate_edge_grasp"]
    params = {"object": "plate", "min_overhang": 0.04, "depth_min": 0.012, "depth_max": 0.025,
              "finger_clearance": 0.018, "tries": 20}
    rng = np.random.default_rng(0)
    with pytest.raises(SampleFailure, match=r"plate is not at the edge: it overhangs "
                                            r"table_1's \S+ edge by 0\.000 m"):
        grasp.fn(w, clear.start_state, rng, params)

    at_edge = clear.start_state.with_parts(plate=[0.70, -0.15, 0.626, 0, 0, 0, 1])
    top = w.surface("table_1")
    e = edge(top, "+x")
    info = w.object_info("plate")
    for _ in range(200):
        T = grasp.fn(w, at_edge, rng, params)
        p = T[:3, 3]
        n, _ = e.coords(p)
        assert n >= 0.018 - 1e-9  # the tool is beyond the table's edge, over the overhang
        assert np.linalg.norm(p[:2] - [0.70, -0.15]) <= info.radius - 0.012 + 1e-9
        assert abs(p[2] - (0.626 + info.height / 2)) < 1e-9
        assert abs(T[2, 2]) < 1e-9 and abs(abs(T[2, 1]) - 1) < 1e-9  # horizontal, fingers vertical
        towards_axis = np.array([0.70, -0.15]) - p[:2]
        assert T[:2, 2] @ towards_axis / np.linalg.norm(towards_axis) > 0.999

    with pytest.raises(SampleFailure, match="is already held"):
        held = at_edge.attach(Attachment("plate", w.robot.tool_link, np.eye(4)))
        grasp.fn(w, held, rng, params)


@pytest.mark.parametrize(
    ("pose", "expected"),
    [
        ([0.28, -0.15, 0.626, 0, 0, 0, 1], False),  # the start: in the middle of the table
        ([0.70, -0.15, 0.626, 0, 0, 0, 1], True),  # 0.062 m over the +x edge
        ([0.66, -0.15, 0.626, 0, 0, 0, 1], False),  # 0.022 m: not enough
        ([0.10, -0.45, 0.626, 0, 0, 0, 1], True),  # over the -y edge counts too
        ([0.80, -0.15, 0.626, 0, 0, 0, 1], False),  # its centre is off the table: it falls
        ([0.70, -0.15, 0.700, 0, 0, 0, 1], False),  # not resting on the top
        ([0.70, -0.15, 0.626, math.sin(0.05), 0, 0, math.cos(0.05)], False),  # tilted 0.1 rad
    ],
    ids=["start", "edge", "short", "other edge", "off", "above", "tilted"],
)
def test_plate_at_edge(clear, pose, expected) -> None:
    until = clear.root.children()[0].until
    assert until.name == "plate_at_edge"
    state = clear.start_state.with_parts(plate=np.asarray(pose, dtype=float))
    assert until(state) is expected
    if expected:  # held, it is not at rest at the edge
        assert not until(state.attach(Attachment("plate", "hcsp_tool", np.eye(4))))


def test_placements_keep_out_of_the_slide_corridor(blocked) -> None:
    w = blocked.world
    place = find_action(blocked.root, "place_glass_3")
    assert place.sampler.name == "place_clear_of_slide"
    # glass_3 held from the side, its bottom 6 cm below the tool (as a side grasp does)
    T_tool_glass = np.eye(4)
    T_tool_glass[:3, :3] = [[0, 0, 1], [0, -1, 0], [1, 0, 0]]  # the glass's axis along tool x
    T_tool_glass[:3, 3] = (-0.06, 0.0, 0.0)
    state = blocked.start_state.attach(Attachment("glass_3", w.robot.tool_link, T_tool_glass))
    e = edge(support(w, state, "plate"), "+x")
    rng = np.random.default_rng(3)
    spots = []
    for _ in range(60):
        try:
            T = place.sampler.fn(w, state, rng, place.params)
        except SampleFailure:
            continue
        T_glass = T @ T_tool_glass
        assert abs(T_glass[2, 3] - 0.628) < 1e-6 and tilt(matrix_to_pose(T_glass)) < 1e-6
        xy = T_glass[:2, 3]
        assert not blocks_slide(e, [0.28, -0.15], 0.113, xy, 0.032, overhang=0.08)
        for other in ("glass_1", "glass_2", "glass_4"):
            assert np.linalg.norm(xy - w.object_pose(state, other)[:2]) >= 0.064 + 0.08 - 1e-9
        # the hand approaches within 1.2 rad of the bearing from the arm's base
        bearing = xy - w.T_world_arm(state)[:2, 3]
        approach = T[:2, 2] / np.linalg.norm(T[:2, 2])
        assert approach @ bearing / np.linalg.norm(bearing) >= math.cos(1.2) - 1e-9
        spots.append(xy)
    assert len(spots) >= 30
    assert np.ptp(np.asarray(spots), axis=0).min() > 0.05  # spread out, not one spot


def test_the_tool_frame_retreat_backs_out_along_the_approach(clear) -> None:
    w = clear.world
    assert find_action(clear.root, "retreat_from_glass_3").frame == "tool"
    state, _ = _run(clear, "reach_plate_top", clear.start_state)  # the tool points down
    T0 = w.T_world_tool(state)
    end, result = _run(clear, "retreat_from_glass_3", state)
    assert end is not None, result
    T1 = w.T_world_tool(end)
    assert np.allclose(T1[:3, 3], T0[:3, 3] + [0.0, 0.0, 0.08], atol=5e-4)  # straight up
    assert np.allclose(T1[:3, :3], T0[:3, :3], atol=5e-3)
    for q in result.trajectory.waypoints:  # on the line at every waypoint
        p = w.T_world_tool(w.with_group(state, "arm", q))[:3, 3]
        assert np.linalg.norm(p[:2] - T0[:2, 3]) < 1e-3
