"""Containers: the bin's inside geometry, the above_container sampler, the drop_into action.

Real pybullet (the landing check) on ``scenes/glasses_to_bin.yaml``. A held
glass is put anywhere by choosing its attachment transform, so no IK is needed
to set the cases up.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from hcsp.core.action import ExpansionContext, find_action
from hcsp.core.state import Attachment, State
from hcsp.domains.manipulation import samplers_containers  # noqa: F401 (registers above_container)
from hcsp.domains.manipulation.containers import container, objects_inside
from hcsp.domains.manipulation.samplers import SAMPLERS, SampleFailure
from hcsp.domains.manipulation.transforms import invert, pose_to_matrix, se2_to_matrix
from hcsp.scene import Scene, SceneError, load_scene
from tests.cli_runner import edited_scene

SCENE = Path(__file__).resolve().parents[3] / "scenes" / "glasses_to_bin.yaml"
CTX = ExpansionContext(node_id=1, iteration=1)
# the scene's bin: assets:bin (0.40 x 0.30 x 0.25 m, 0.01 m walls) at scale 0.7 on the table
BIN_XY, BIN_Z, SCALE = np.array([0.30, -0.22]), 0.626, 0.7


@pytest.fixture(scope="module")
def scene() -> Scene:
    return load_scene(SCENE)


def _holding(scene: Scene, name: str, T_world_obj: np.ndarray, state: State | None = None):
    """``state`` (default: the start) with ``name`` held by the tool at ``T_world_obj``."""
    w = scene.world
    state = scene.start_state if state is None else state
    T_tool_obj = invert(w.T_world_tool(state)) @ T_world_obj
    held = state.attach(Attachment(name, w.robot.tool_link, T_tool_obj))
    return w.refresh_attached(held)


def _params(**extra):
    return {"object": "glass_1", "container": "bin", "clearance": 0.02, "margin": 0.01,
            "spacing": 0.01, "spread": 0.6, "reach": 0.85, "tries": 50, **extra}


def test_the_bin_inside_comes_from_its_model_pose_and_scale(scene: Scene) -> None:
    box = container(scene.world, "bin")
    assert box.floor_z == pytest.approx(BIN_Z + 0.01 * SCALE)
    assert box.rim_z == pytest.approx(BIN_Z + 0.25 * SCALE)
    assert (box.half_x, box.half_y) == pytest.approx((0.19 * SCALE, 0.14 * SCALE))
    assert box.holds(BIN_XY) and box.holds(BIN_XY + np.array([0.12, 0.0]))
    assert not box.holds(BIN_XY + np.array([0.12, 0.0]), radius=0.03)
    assert not box.holds(BIN_XY + np.array([0.0, 0.2]))
    with pytest.raises(ValueError, match="not a container"):
        container(scene.world, "table")
    with pytest.raises(ValueError, match="unknown static body 'glass_1'"):
        container(scene.world, "glass_1")


def test_above_container_holds_the_glass_upright_over_a_free_spot(scene: Scene) -> None:
    w, fn = scene.world, SAMPLERS["above_container"].fn
    box = container(w, "bin")
    # glass_2 already stands in the bin, at its centre
    start = scene.start_state.with_parts(glass_2=[*BIN_XY, box.floor_z + 0.001, 0, 0, 0, 1])
    assert objects_inside(w, start, box) == ["glass_2"]
    state = _holding(scene, "glass_1", pose_to_matrix(start["glass_1"]), start)
    T_tool_obj = state.attachments["glass_1"].T_link_obj
    arm = w.T_world_arm(state)[:2, 3]
    rng = np.random.default_rng(0)
    for _ in range(40):
        T_world_obj = fn(w, state, rng, _params()) @ T_tool_obj
        xy = T_world_obj[:2, 3]
        assert T_world_obj[2, 2] == pytest.approx(1.0)  # upright
        assert T_world_obj[2, 3] == pytest.approx(box.rim_z + 0.02)
        assert box.holds(xy, radius=0.03 + 0.01)
        assert np.linalg.norm(xy - BIN_XY) >= 0.06 + 0.01 - 1e-9  # clear of glass_2
        assert np.linalg.norm(xy - arm) <= 0.85
        # the hand approaches along the arm's bearing, within the spread
        tool_z = (T_world_obj @ invert(T_tool_obj))[:3, 2]
        bearing = math.atan2(*(xy - arm)[::-1])
        assert abs(math.remainder(math.atan2(tool_z[1], tool_z[0]) - bearing, 2 * math.pi)) <= 0.6


def test_above_container_fails_with_reasons(scene: Scene) -> None:
    w, fn = scene.world, SAMPLERS["above_container"].fn
    rng = np.random.default_rng(1)
    with pytest.raises(SampleFailure, match="glass_1 is not held"):
        fn(w, scene.start_state, rng, _params())
    box = container(w, "bin")
    # a row of glasses along the bin's long axis leaves no spot 7 cm from all of them
    full = scene.start_state.with_parts(**{
        name: [BIN_XY[0] + dx, BIN_XY[1], box.floor_z + 0.001, 0, 0, 0, 1]
        for name, dx in (("glass_2", -0.07), ("glass_3", 0.07))})
    held = _holding(scene, "glass_1", pose_to_matrix(full["glass_1"]), full)
    with pytest.raises(SampleFailure, match="no free spot over bin beside glass_2, glass_3"):
        fn(w, held, rng, _params(spacing=0.06))
    with pytest.raises(SampleFailure, match="does not fit"):
        fn(w, held, rng, _params(margin=0.2))
    with pytest.raises(SampleFailure, match=r"within 0\.1 m of the arm"):
        fn(w, held, rng, _params(reach=0.1))


def test_drop_into_lands_upright_on_the_floor_straight_below(scene: Scene) -> None:
    drop = find_action(scene.root, "drop_1")
    box = container(scene.world, "bin")
    over = se2_to_matrix(0.35, -0.25, 0.4, z=box.rim_z + 0.03)
    source = _holding(scene, "glass_1", over)
    sample = drop.sample(source, np.random.default_rng(0), CTX)
    target = sample.target
    assert target is not None and "glass_1" not in target.attachments
    landed = pose_to_matrix(target["glass_1"])
    assert landed[:2, 3] == pytest.approx([0.35, -0.25])
    assert landed[2, 3] == pytest.approx(box.floor_z + 0.001)
    assert landed[2, 2] == pytest.approx(1.0)
    assert math.atan2(landed[1, 0], landed[0, 0]) == pytest.approx(0.4)
    for part in ("base", "arm", "gripper", "glass_2", "glass_3"):
        assert np.array_equal(target[part], source[part])
    result = drop.plan(source, target, np.random.default_rng(0), CTX)
    assert result.ok and result.trajectory.virtual and result.trajectory.group == "drop"
    assert scene.world.collision.collision(target) is None


def test_drop_into_fails_with_reasons(scene: Scene) -> None:
    drop = find_action(scene.root, "drop_1")
    box = container(scene.world, "bin")
    rng = np.random.default_rng(0)
    assert drop.sample(scene.start_state, rng, CTX).reason == "glass_1 is not held"
    over_table = _holding(scene, "glass_1", se2_to_matrix(-0.3, 0.0, 0.0, z=0.9))
    assert drop.sample(over_table, rng, CTX).reason == "glass_1 is not over the opening of bin"
    # hanging with its side over the rim: not over the opening either
    edge = _holding(scene, "glass_1", se2_to_matrix(BIN_XY[0] + box.half_x - 0.01, BIN_XY[1],
                                                     0.0, z=box.rim_z + 0.03))
    assert "not over the opening" in drop.sample(edge, rng, CTX).reason
    tilted = se2_to_matrix(*BIN_XY, 0.0, z=box.rim_z + 0.03)
    c, s = math.cos(0.5), math.sin(0.5)
    tilted[:3, :3] = np.array([[1, 0, 0], [0, c, -s], [0, s, c]])
    reason = drop.sample(_holding(scene, "glass_1", tilted), rng, CTX).reason
    assert "tilted 0.50 rad" in reason
    # glass_2 already stands where glass_1 would land: the real contact query says so
    occupied = scene.start_state.with_parts(glass_2=[0.33, -0.22, box.floor_z + 0.001, 0, 0, 0, 1])
    source = _holding(scene, "glass_1", se2_to_matrix(0.30, -0.22, 0.0, z=box.rim_z + 0.03),
                      occupied)
    sample = drop.sample(source, rng, CTX)
    assert sample.target is not None  # the landing pose exists ...
    result = drop.plan(source, sample.target, rng, CTX)
    assert not result.ok and result.reason.startswith("glass_1 would land in glass_2")
    assert "penetration" in result.reason


def test_drop_into_failing_in_search_is_a_failed_edge(scene: Scene) -> None:
    """Straight after the start, drop_1 would drop a glass nobody holds: a red node."""
    import yaml

    from hcsp.scene import scene_from_dict

    data = yaml.safe_load(SCENE.read_text())
    data["hierarchy"] = {"type": "drop_into", "name": "drop",
                         "params": {"object": "glass_1", "container": "bin"}}
    small = scene_from_dict(data, source="drop.yaml")
    planner = small.planner(seed=0)
    planner.run(budget=3, until_solved=True)
    assert not planner.tree.solved
    assert [n.reason for n in planner.tree.nodes[1:]] == ["glass_1 is not held"] * 3
    small.world.close()


@pytest.mark.parametrize(
    ("edit", "needle"),
    [
        (lambda d: d["hierarchy"]["children"][0]["children"][6]["params"].update(
            container="table"),
         "glasses_to_bin.yaml: hierarchy.children[0].children[6].params.container: "
         "'table' is not a container"),
        (lambda d: d["hierarchy"]["children"][1]["children"][4]["params"]["args"].update(
            container="shelf"),
         "hierarchy.children[1].children[4].params.args.container: unknown static body "
         "'shelf'"),
        (lambda d: d["hierarchy"]["children"][2]["children"][6]["params"].update(
            object="mug"),
         "hierarchy.children[2].children[6].params.object: unknown movable object 'mug'"),
    ],
)
def test_bad_container_references_are_one_line_scene_errors(tmp_path: Path, edit,
                                                            needle: str) -> None:
    path = edited_scene(SCENE, tmp_path, edit)
    path = path.rename(tmp_path / "glasses_to_bin.yaml")
    with pytest.raises(SceneError) as err:
        load_scene(path)
    message = str(err.value)
    assert "\n" not in message and needle in message
