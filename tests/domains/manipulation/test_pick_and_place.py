"""scenes/pick_and_place.yaml end to end: plan, export, replay independently, determinism."""

from __future__ import annotations

import itertools
import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from hcsp.scene import load_scene
from tests.cli_runner import edited_scene, run_hcsp

REPO = Path(__file__).resolve().parents[3]
SCENE = REPO / "scenes" / "pick_and_place.yaml"
REPLAY = Path(__file__).with_name("replay_solution.py")


@pytest.fixture(scope="module")
def planned(tmp_path_factory) -> tuple[dict, dict]:
    """``hcsp plan`` on the scene (seed 1), then the independent replay of its JSON."""
    out = tmp_path_factory.mktemp("pp") / "result.json"
    proc = run_hcsp("plan", SCENE, "--seed", "1", "--json", out)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    replay = subprocess.run(
        [sys.executable, str(REPLAY), str(out)], capture_output=True, text=True, timeout=300
    )
    assert replay.returncode == 0, replay.stderr
    return json.loads(out.read_text()), json.loads(replay.stdout.strip().splitlines()[-1])


@pytest.mark.slow
def test_the_replay_finds_no_collision_and_no_limit_violation(planned) -> None:
    _, replay = planned
    assert replay["waypoints"] > 50
    assert replay["collisions"] == []
    assert replay["limit_violations"] == []
    assert replay["max_step"] <= 0.05 + 1e-9


@pytest.mark.slow
def test_the_glass_ends_upright_on_the_second_table(planned) -> None:
    result, replay = planned
    glass = replay["final"]["glass"]
    top = replay["tops"]["table_2"]
    x, y, z = glass["pose"][:3]
    assert glass["attached"] is None
    assert top["x"][0] < x < top["x"][1] and top["y"][0] < y < top["y"][1]
    # the AABB top carries pybullet's 1 mm margin: the slab's top is 0.625
    assert 0.0 <= z - (top["top"] - 0.001) <= 0.01
    assert glass["tilt_rad"] < 0.05
    first = result["solution"]["waypoints"][0]["objects"]["glass"]
    assert np.allclose(first[:3], [0.5, 0.25, 0.626])


@pytest.mark.slow
def test_the_record_names_urdfs_poses_and_segments(planned) -> None:
    result, _ = planned
    sol = result["solution"]
    assert Path(sol["robot_urdf"]).is_absolute() and Path(sol["robot_urdf"]).exists()
    names = [b["name"] for b in sol["world"]]
    assert names == ["table_1", "table_2", "glass"]
    glass = next(b for b in sol["world"] if b["name"] == "glass")
    assert glass["movable"] and glass["urdf"] == "assets/objects/glass/glass.urdf"
    assert len(glass["pose"]) == 7
    joints = sol["waypoints"][0]["joints"]
    assert {"base_x", "base_y", "base_theta", "panda_joint1", "panda_finger_joint2"} <= set(joints)
    actions = [s["action"] for s in sol["segments"]]
    assert actions == [
        "drive_to_glass", "reach_glass", "close_hand", "grasp_glass", "tuck_arm",
        "drive_to_table", "place_glass", "open_hand", "release_glass",
    ]
    ends = [(s["start"], s["end"]) for s in sol["segments"]]
    assert ends[0][0] == 0 and ends[-1][1] == len(sol["waypoints"]) - 1
    assert all(a[1] == b[0] for a, b in itertools.pairwise(ends))
    held = [wp["attached"]["glass"] for wp in sol["waypoints"]]
    grasp = sol["segments"][3]
    assert held[grasp["start"]] is None and held[grasp["end"]] == "hcsp_tool"
    times = [wp["t"] for wp in sol["waypoints"]]
    assert times == sorted(times)
    assert result["solved"] and result["solution_nodes"][0]["node"] == 0


def test_same_seed_same_tree_different_seed_different_tree() -> None:
    scene = load_scene(SCENE)

    def run(seed: int):
        planner = scene.planner(seed=seed)
        planner.run(budget=60, until_solved=True)
        return planner.tree.signature()

    a, b, c = run(4), run(4), run(5)
    assert a == b
    assert a != c


def _edited(tmp_path: Path, edit) -> Path:
    return edited_scene(SCENE, tmp_path, edit)


def _children(d):
    return d["hierarchy"]["children"]


def _unknown_sampler(d):
    _children(d)[0]["params"]["sampler"] = "levitate"


def _unknown_planner(d):
    d["domain"]["params"]["motion"]["planner"] = "teleport"


def _negative_range(d):
    d["domain"]["params"]["motion"]["range"] = -0.5


def _unknown_object(d):
    _children(d)[1]["children"][0]["params"]["args"]["object"] = "mug"


def _missing_mesh(d):
    d["domain"]["params"]["bodies"][2]["urdf"] = "assets:teapot"


def _bad_sampler_arg(d):
    _children(d)[1]["children"][0]["params"]["args"]["height_min"] = "low"


def _short_pose(d):
    d["domain"]["params"]["bodies"][0]["pose"] = [0, 0, 0]


def _start_in_collision(d):
    d["domain"]["params"]["robot"]["base"] = [0.0, 0.0, 0.0]


def _action_planner(d):
    _children(d)[0]["params"]["planner"] = "nope"


@pytest.mark.parametrize(
    ("edit", "where", "message"),
    [
        (_unknown_sampler, "hierarchy.children[0].params.sampler",
         "unknown pose sampler 'levitate'"),
        (_unknown_planner, "domain.params.motion.planner", "unknown planner 'teleport'"),
        (_negative_range, "domain.params.motion.range", "must be > 0"),
        (_action_planner, "hierarchy.children[0].params.planner", "unknown planner 'nope'"),
        (_unknown_object, "hierarchy.children[1].children[0].params.args.object",
         "unknown movable object 'mug'"),
        (_missing_mesh, "domain.params.bodies[2].urdf", "teapot"),
        (_bad_sampler_arg, "hierarchy.children[1].children[0].params.args.height_min",
         "expected a number"),
        (_short_pose, "domain.params.bodies[0].pose", "6 (x y z roll pitch yaw) or 7"),
        (_start_in_collision, "domain.params.robot", "start configuration is in collision"),
    ],
    ids=["sampler", "planner", "range", "action planner", "object", "mesh", "sampler arg", "pose",
         "start"],
)
def test_bad_scene_is_one_line_with_the_key_path(tmp_path, edit, where, message) -> None:
    proc = run_hcsp("plan", _edited(tmp_path, edit))
    assert proc.returncode == 2, proc.stdout + proc.stderr
    assert "Traceback" not in proc.stderr
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1, proc.stderr
    assert f": {where}: " in lines[0] and message in lines[0], lines[0]


@pytest.mark.slow
def test_an_unreachable_goal_fails_edges_not_the_search(tmp_path) -> None:
    # the base may not leave x, y < 1.2: table_2 (x from 1.85) is out of reach
    def fence(d):
        d["domain"]["params"]["workspace"] = [-3.0, 1.2, -3.0, 1.2]

    out = tmp_path / "r.json"
    proc = run_hcsp("plan", _edited(tmp_path, fence), "--budget", "40", "--json", out)
    assert proc.returncode == 1, proc.stdout + proc.stderr
    assert "Traceback" not in proc.stderr
    result = json.loads(out.read_text())
    assert not result["solved"] and result["solution"] is None
    assert result["iterations"] == 40 and result["failed"] > 0


def test_a_missing_mesh_is_one_line_naming_it(tmp_path) -> None:
    urdf = tmp_path / "vase.urdf"
    urdf.write_text(
        '<robot name="vase"><link name="base_link"><inertial><mass value="0.1"/>'
        '<inertia ixx="1e-4" ixy="0" ixz="0" iyy="1e-4" iyz="0" izz="1e-4"/></inertial>'
        '<collision><geometry><mesh filename="vase.obj"/></geometry></collision>'
        "</link></robot>"
    )

    def vase(d):
        d["domain"]["params"]["bodies"][2]["urdf"] = str(urdf)

    proc = run_hcsp("plan", _edited(tmp_path, vase))
    assert proc.returncode == 2 and "Traceback" not in proc.stderr
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1, proc.stderr
    assert ": domain.params.bodies[2].urdf: " in lines[0] and "vase.obj" in lines[0], lines[0]
