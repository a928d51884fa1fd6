"""Bad primitive and mesh bodies: one-line scene errors naming the file and key path."""

from __future__ import annotations

import copy
from pathlib import Path

import pytest

from hcsp.core.errors import SceneError
from hcsp.scene import scene_from_dict
from tests.cli.test_plan_errors import assert_one_line_error
from tests.cli_runner import edited_scene, run_hcsp

REPO = Path(__file__).resolve().parents[3]
SCENE = REPO / "scenes" / "pick_and_place_primitives.yaml"

GLASS = {"name": "glass", "cylinder": {"radius": 0.03, "length": 0.12},
         "pose": [0.5, 0.25, 0.626, 0, 0, 0], "movable": True}
DATA = {
    "name": "bodies",
    "domain": {"type": "manipulation", "params": {
        "robot": {"base": [1.3, 0.25, 3.14159]},
        "bodies": [{"name": "table", "box": [1.5, 1.0, 0.625], "pose": [0, 0, 0, 0, 0, 0]},
                   GLASS],
    }},
    "hierarchy": {"type": "hand", "name": "noop", "params": {"opening": 0.04}},
}


def _load(body: dict, source: str = "bodies.yaml") -> None:
    data = copy.deepcopy(DATA)
    data["domain"]["params"]["bodies"][1] = body
    scene = scene_from_dict(data, source=source)
    scene.world.close()


CASES = [
    ("urdf and box", {**GLASS, "urdf": "assets:glass"}, "domain.params.bodies[1]",
     "give exactly one of urdf, box, cylinder, sphere, mesh (got: urdf, cylinder)"),
    ("nothing", {k: v for k, v in GLASS.items() if k != "cylinder"}, "domain.params.bodies[1]",
     "(got: none)"),
    ("negative box", {**GLASS, "cylinder": None, "box": [0.1, -0.1, 0.1]},
     "domain.params.bodies[1].box", "entry 1: must be > 0, got -0.1"),
    ("zero radius", {**GLASS, "cylinder": {"radius": 0, "length": 0.1}},
     "domain.params.bodies[1].cylinder.radius", "must be > 0"),
    ("colour out of range", {**GLASS, "color": [1, 0, 2, 1]},
     "domain.params.bodies[1].color", "entry 2: must be <= 1, got 2.0"),
    ("movable without mass", {**GLASS, "mass": 0.0}, "domain.params.bodies[1].mass",
     "a movable body needs a mass > 0"),
    ("scaled primitive", {**GLASS, "scale": 2.0}, "domain.params.bodies[1].scale",
     "a cylinder is not scaled"),
    ("primitive collision", {**GLASS, "collision": "hull"}, "domain.params.bodies[1].collision",
     "collision applies to mesh bodies"),
    ("movable concave mesh", {**GLASS, "cylinder": None, "mesh": "assets:plate",
                              "collision": "mesh"},
     "domain.params.bodies[1].collision", "a movable body needs a convex collision shape"),
    ("unknown collision", {**GLASS, "cylinder": None, "mesh": "assets:plate",
                           "collision": "boxes"},
     "domain.params.bodies[1].collision", "unknown collision 'boxes'"),
    ("missing mesh", {**GLASS, "cylinder": None, "mesh": "meshes/nothing.obj"},
     "domain.params.bodies[1].mesh", "cannot read mesh 'meshes/nothing.obj': no such file"),
    ("wrong extension", {**GLASS, "cylinder": None, "mesh": "README.md"},
     "domain.params.bodies[1].mesh", "unsupported mesh format '.md'"),
    ("non-uniform URDF scale", {**GLASS, "cylinder": None, "urdf": "assets:glass",
                                "scale": [1, 1, 2]},
     "domain.params.bodies[1].scale", "a URDF body is scaled uniformly"),
    ("URDF with a colour", {**GLASS, "cylinder": None, "urdf": "assets:glass",
                            "color": [1, 0, 0, 1]},
     "domain.params.bodies[1].color", "applies to primitive and mesh bodies"),
    ("mesh scale of 2", {**GLASS, "cylinder": None, "mesh": "assets:plate", "scale": [1, 2]},
     "domain.params.bodies[1].scale", "expected 3 numbers, got 2"),
]


@pytest.mark.parametrize(("body", "key_path", "message"), [c[1:] for c in CASES],
                         ids=[c[0] for c in CASES])
def test_bad_bodies_are_one_line_errors(body: dict, key_path: str, message: str) -> None:
    with pytest.raises(SceneError) as info:
        _load(body)
    assert info.value.source == "bodies.yaml"
    assert info.value.key_path == key_path
    assert message in info.value.message
    assert "\n" not in str(info.value)


@pytest.mark.parametrize(
    ("content", "message"),
    [("v 0 0 0\nv 1 0 0\nf 1 2 3 4\nnot obj at all\n", "not a readable mesh file"),
     ("# nothing but a comment\n", "the file holds no triangles")],
    ids=["corrupt", "empty"],
)
def test_an_unreadable_obj_is_named_with_its_key_path(tmp_path: Path, content: str,
                                                      message: str) -> None:
    (tmp_path / "bad.obj").write_text(content)
    source = tmp_path / "scene.yaml"
    source.write_text("name: placeholder\n")  # relative meshes resolve beside it
    with pytest.raises(SceneError) as info:
        _load({**GLASS, "cylinder": None, "mesh": "bad.obj"}, source=str(source))
    assert str(info.value).startswith(
        f"{source}: domain.params.bodies[1].mesh: cannot read mesh 'bad.obj': {message}")


def _corrupt_plate(tmp_path: Path):
    (tmp_path / "foo.obj").write_text("v 0 0 0\nf 1 1\x00\x00\n")

    def edit(data: dict) -> None:
        data["domain"]["params"]["bodies"][3]["mesh"] = "foo.obj"
    return edit


def test_hcsp_plan_exits_2_with_one_line_on_a_corrupt_mesh(tmp_path: Path) -> None:
    path = edited_scene(SCENE, tmp_path, _corrupt_plate(tmp_path))
    line = assert_one_line_error(run_hcsp("plan", path),
                                 f"{path}: domain.params.bodies[3].mesh: ")
    assert "cannot read mesh 'foo.obj': " in line


def test_hcsp_plan_exits_2_with_one_line_on_a_body_with_urdf_and_box(tmp_path: Path) -> None:
    def edit(data: dict) -> None:
        data["domain"]["params"]["bodies"][0]["urdf"] = "pybullet_data:table/table.urdf"

    path = edited_scene(SCENE, tmp_path, edit)
    line = assert_one_line_error(run_hcsp("plan", path), f"{path}: domain.params.bodies[0]: ")
    assert "give exactly one of urdf, box, cylinder, sphere, mesh (got: urdf, box)" in line
