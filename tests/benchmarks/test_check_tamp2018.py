"""The independent tamp-2018 checker (``check_tamp2018.py``) on the real benchmark files.

Its PDDL and XML readers on every problem of ``assets/benchmarks/tamp-2018``, its
goal atoms in geometry built by hand from the XML, and :func:`check` end to end on
small solutions written here (a stub one-joint robot, boxes at the XML's poses).
"""

from __future__ import annotations

import importlib.util
import json
import math
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

HERE = Path(__file__).resolve().parent
BENCH = HERE.parents[1] / "assets" / "benchmarks" / "tamp-2018"

_spec = importlib.util.spec_from_file_location("check_tamp2018", HERE / "check_tamp2018.py")
ct = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(ct)

PROBLEMS = sorted(BENCH.glob("problem*/*_pb*.pddl"))
XMLS = sorted(BENCH.glob("problem*/**/*.xml"))
HANOI3 = BENCH / "problem1" / "hanoi_xml" / "hanoi3.xml"
HANOI_NAMES = {"d1": "disc1", "d2": "disc2", "d3": "disc3",
               "peg1": "peg1", "peg2": "peg2", "peg3": "peg3"}


def test_the_folder_holds_every_problem_and_scene() -> None:
    assert [p.name for p in PROBLEMS] == [
        "hanoi_pb_3.pddl", "hanoi_pb_4.pddl", "blocksworld_pb_C.pddl", "blocksworld_pb_D.pddl",
        "blocksworld_pb_E.pddl", "blocksworld_pb_F.pddl", "clutter_pb7.pddl", "nonmono_pb.pddl"]
    assert len(XMLS) == 8


@pytest.mark.parametrize("path", PROBLEMS, ids=lambda p: p.name)
def test_every_goal_parses_into_atoms_of_declared_objects(path: Path) -> None:
    problem = ct.read_problem(path)
    atoms = ct.goal_atoms(problem["goal"])
    assert atoms
    for atom in atoms:
        assert atom[0] in ct.GEOMETRIC
        assert set(atom[1:]) <= set(problem["objects"])
    assert problem["init"] and all(set(a[1:]) <= set(problem["objects"]) for a in problem["init"])


def test_hanoi3_goal_is_the_and_of_three_on_atoms() -> None:
    problem = ct.read_problem(BENCH / "problem1" / "hanoi_pb_3.pddl")
    assert problem["goal"] == ["and", ["on", "d3", "peg3"], ["on", "d2", "d3"], ["on", "d1", "d2"]]
    assert problem["objects"] == ["peg1", "peg2", "peg3", "d1", "d2", "d3"]
    assert ("smaller", "d3", "d2") in problem["init"] and len(problem["init"]) == 18


def test_blocksworld_f_goal_is_an_or_of_three_ands() -> None:
    problem = ct.read_problem(BENCH / "problem2" / "blocksworld_pb_F.pddl")
    goal = problem["goal"]
    assert goal[0] == "or" and len(goal) == 4
    surfaces = []
    for conj in goal[1:]:
        assert conj[0] == "and" and len(conj) == 7
        assert conj[1][:2] == ["on-surface", "a"]
        surfaces.append(conj[1][2])
        assert conj[2:] == [["on", "f", "e"], ["on", "e", "d"], ["on", "d", "c"],
                            ["on", "c", "b"], ["on", "b", "a"]]
    assert surfaces == ["table", "blue-tray", "red-tray"]
    assert problem["objects"] == ["table", "red-tray", "blue-tray", "a", "b", "c", "d", "e", "f"]


def test_an_init_atom_of_an_undeclared_object_is_ignored() -> None:
    problem = ct.read_problem(BENCH / "problem2" / "blocksworld_pb_C.pddl")
    assert problem["ignored_init"] == ["(clear d)"]
    assert ("clear", "a") in problem["init"] and ("clear", "d") not in problem["init"]


def test_the_sexpr_reader() -> None:
    assert ct.read_sexpr("(A (b ;c)\n c)) d") == [["a", ["b", "c"]], "d"]
    assert ct.read_sexpr("(define (x)") == [["define", ["x"]]]  # closed at the end
    with pytest.raises(ValueError):
        ct.read_sexpr("(a))")
    goal = ["or", ["and", ["p"], ["q"]], ["not", ["r"]]]
    assert ct.goal_atoms(goal) == [("p",), ("q",), ("r",)]
    assert ct.goal_value(goal, {("p",): True, ("q",): False, ("r",): False})
    assert not ct.goal_value(goal, {("p",): True, ("q",): False, ("r",): True})
    with pytest.raises(ValueError):
        ct.goal_atoms(["on", ["x"], "y"])


@pytest.mark.parametrize("path", XMLS, ids=lambda p: p.name)
def test_every_xml_reads_with_rotations(path: Path) -> None:
    objects = ct.read_xml(path)
    assert any(o["movable"] for o in objects.values())
    for o in objects.values():
        R = o["pose"][:3, :3]
        assert np.allclose(R @ R.T, np.eye(3), atol=2e-3)
        if o["sssp"] is not None:
            assert np.all(o["sssp"][0] <= o["sssp"][1])


def test_hanoi3_xml() -> None:
    objects = ct.read_xml(HANOI3)
    assert list(objects) == ["disc1", "disc2", "disc3", "table", "peg1", "peg2", "peg3"]
    peg1 = objects["peg1"]
    assert np.allclose(peg1["pose"][:3, 3], [0.75, 0.075, 0.1])
    assert np.allclose(peg1["pose"][:3, :3], np.eye(3))
    assert [v.tolist() for v in peg1["sssp"]] == [[0, 0, 0], [0, 0, 0]]
    assert not peg1["movable"] and objects["disc1"]["movable"]
    assert objects["disc1"]["sssp"] is None
    assert objects["disc2"]["sssp"][1].tolist() == [0, 0, 0.065]
    table = ct.read_xml(BENCH / "problem3" / "clutter.xml")["table1"]["pose"]
    assert np.allclose(table[:3, :3], [[0, -1, 0], [1, 0, 0], [0, 0, 1]])  # row-major
    assert np.allclose(table[:3, 3], [2.2, 0, 0])


def _hanoi3(held: set[str] = frozenset(), **moved: np.ndarray):
    xml = ct.read_xml(HANOI3)
    init = ct.read_problem(BENCH / "problem1" / "hanoi_pb_3.pddl")["init"]
    poses = {n: moved.get(n, o["pose"]) for n, o in xml.items()}

    def holds(*atom: str) -> bool:
        return ct.atom_holds(atom, poses, set(held), xml, HANOI_NAMES, init)
    return holds, xml


def test_atoms_in_hanoi3_initial_geometry() -> None:
    holds, _ = _hanoi3()
    assert holds("on", "d3", "peg1") and holds("on", "d2", "d3") and holds("on", "d1", "d2")
    assert holds("clear", "d1") and holds("clear", "peg2") and holds("clear", "peg3")
    assert not holds("on", "d3", "peg3") and not holds("on", "d1", "d3")
    assert not holds("clear", "d3") and not holds("clear", "peg1")
    assert not holds("on", "d2", "d1")  # disc1 has no sssp
    assert holds("smaller", "peg1", "d1") and not holds("smaller", "d1", "d2")
    assert holds("arm-empty") and not holds("holding", "d1")
    with pytest.raises(ValueError):
        holds("on", "d9", "peg1")


def test_a_held_disc_is_on_nothing() -> None:
    holds, _ = _hanoi3(held={"disc1"})
    assert not holds("on", "d1", "d2") and holds("clear", "d2")
    assert holds("holding", "d1") and not holds("arm-empty")


def _moved(T: np.ndarray, dx=0.0, dy=0.0, dz=0.0, tilt=0.0) -> np.ndarray:
    out = T.copy()
    c, s = math.cos(tilt), math.sin(tilt)
    out[:3, :3] = T[:3, :3] @ np.array([[1, 0, 0], [0, c, -s], [0, s, c]])
    out[:3, 3] += [dx, dy, dz]
    return out


def test_the_hanoi3_goal_holds_with_the_tower_on_peg3() -> None:
    xml = ct.read_xml(HANOI3)
    shift = xml["peg3"]["pose"][:3, 3] - xml["peg1"]["pose"][:3, 3]
    discs = {d: _moved(xml[d]["pose"], *shift) for d in ("disc1", "disc2", "disc3")}
    holds, _ = _hanoi3(**discs)
    goal = ct.read_problem(BENCH / "problem1" / "hanoi_pb_3.pddl")["goal"]
    truth = {a: holds(*a) for a in ct.goal_atoms(goal)}
    assert ct.goal_value(goal, truth) and holds("clear", "peg1")


@pytest.mark.parametrize(("move", "on"), [
    ({"dx": 0.009}, True), ({"dx": 0.011}, False), ({"dy": -0.011}, False),
    ({"dz": 0.006}, True), ({"dz": -0.006}, True), ({"dz": 0.009}, False),
    ({"tilt": 0.09}, True), ({"tilt": 0.11}, False)])
def test_the_on_tolerances(move: dict, on: bool) -> None:
    holds, _ = _hanoi3(disc2=_moved(ct.read_xml(HANOI3)["disc2"]["pose"], **move))
    assert holds("on", "d2", "d3") is on


def _contact(normal: tuple, depth: float) -> tuple:
    return (0, 1, 2, -1, -1, (0, 0, 0), (0, 0, 0), normal, depth)


def test_the_contact_rules() -> None:
    ignore = ct._ignore({"a", "b"})
    up, side = (0, 0, 1), (1, 0, 0)
    assert ignore(_contact(side, -0.0025), "a", "table", set())  # a decomposition's bulge
    assert not ignore(_contact(side, -0.0025), "robot", "table", set())
    assert ignore(_contact(up, -0.01), "a", "b", set())  # b rests on a
    assert ignore(_contact((0.45, 0, -0.89), -0.01), "b", "a", set())  # ~27 degrees
    assert not ignore(_contact((0.6, 0, 0.8), -0.01), "a", "b", set())  # ~37 degrees
    assert not ignore(_contact(side, -0.01), "a", "b", set())
    assert not ignore(_contact(up, -0.01), "a", "b", {"b"})  # a held one is no resting one


ROBOT = (HERE.parent / "data" / "stub_robot.urdf").read_text()  # one revolute arm link
BLOCKS_C = {"a": "block_a", "b": "block_b", "c": "block_c", "table": "table",
            "red-tray": "red_tray", "blue-tray": "blue_tray"}


def _pose(T: np.ndarray, dz: float = 0.0) -> list[float]:
    # the XML's rotations here are identities
    return [*(T[:3, 3] + [0, 0, dz]).tolist(), 0.0, 0.0, 0.0, 1.0]


BLOCKS_C_XML = BENCH / "problem2" / "blocksworld_xml" / "blocksworldC.xml"


def _blocks_c(tmp_path: Path, *, stack=(0.08, 0.16), c_dx=0.0, held=None, j1=0.5,
              xml_path: Path = BLOCKS_C_XML, repairs: tuple[str, ...] = ()) -> tuple:
    xml = ct.read_xml(xml_path)
    tmp_path.mkdir(parents=True, exist_ok=True)
    (tmp_path / "stub.urdf").write_text(ROBOT)
    world = [{"name": n, "pose": _pose(o["pose"]), "movable": o["movable"],
              "shape": {"kind": "box", "size": [0.08] * 3 if o["movable"] else [0.01] * 3,
                        "mass": 0.1, "collision": "primitive"}} for n, o in xml.items()]
    blocks = ["block_a", "block_b", "block_c"]
    start = {n: _pose(xml[n]["pose"]) for n in blocks}
    a = xml["block_a"]["pose"]
    end = {"block_a": _pose(a), "block_b": _pose(a, stack[0]), "block_c": _pose(a, stack[1])}
    end["block_c"][0] += c_dx
    waypoints = [{"t": t, "joints": {"j1": j}, "objects": objects,
                  "attached": {n: (held if n == "block_c" and t else None) for n in blocks}}
                 for t, j, objects in ((0.0, 0.0, start), (1.0, j1, end))]
    solution = {"solution": {"robot_urdf": str(tmp_path / "stub.urdf"), "robot_allowed_pairs": [],
                             "robot_holding_links": ["arm"], "world": world,
                             "waypoints": waypoints, "segments": []}}
    (tmp_path / "solution.json").write_text(json.dumps(solution))
    scene = {"source": {"format": "tamp2018", "scene": str(xml_path),
                        "problem": os.path.relpath(  # relative to the scene's folder
                            BENCH / "problem2" / "blocksworld_pb_C.pddl", tmp_path),
                        "objects": BLOCKS_C, "repairs": list(repairs)}}
    (tmp_path / "scene.yaml").write_text(json.dumps(scene))  # JSON is YAML
    return tmp_path / "solution.json", tmp_path / "scene.yaml"


def test_check_passes_a_tower_on_the_table(tmp_path: Path) -> None:
    out = ct.check(*_blocks_c(tmp_path))
    assert out["passed"], out
    assert out["goal_holds"] and out["atoms"]["(on-surface a table)"]
    assert not out["atoms"]["(on-surface a red-tray)"]
    assert out["collisions"] == out["limit_violations"] == out["scene_mismatches"] == []
    assert out["ignored_init"] == ["(clear d)"] and out["held"] == [] and out["waypoints"] == 2
    assert out["scene_offset"] == {"xyz": [0.0, 0.0, 0.0], "angle_rad": 0.0}
    assert set(out["final"]) == {"block_a", "block_b", "block_c"}


def test_a_block_resting_5_mm_deep_is_no_collision(tmp_path: Path) -> None:
    out = ct.check(*_blocks_c(tmp_path, stack=(0.075, 0.155)))
    assert out["passed"], out


def test_failures(tmp_path: Path) -> None:
    out = ct.check(*_blocks_c(tmp_path / "side", c_dx=0.075, stack=(0.08, 0.08)))
    assert not out["passed"] and not out["goal_holds"]
    assert any("block_b" in c and "block_c" in c for c in out["collisions"])
    out = ct.check(*_blocks_c(tmp_path / "held", held="arm"))
    assert out["held"] == ["block_c"] and not out["atoms"]["(on c b)"] and not out["passed"]
    out = ct.check(*_blocks_c(tmp_path / "limit", j1=1.5))
    assert out["goal_holds"] and out["limit_violations"] and not out["passed"]


def test_scene_mismatches(tmp_path: Path) -> None:
    solution, scene = _blocks_c(tmp_path)
    record = json.loads(solution.read_text())
    world = record["solution"]["world"] = [
        b for b in record["solution"]["world"] if b["name"] != "red_tray"]
    next(b for b in world if b["name"] == "blue_tray")["pose"][0] += 0.05
    solution.write_text(json.dumps(record))
    out = ct.check(solution, scene)
    assert not out["passed"] and out["goal_holds"]
    assert out["scene_mismatches"] == [
        "red_tray: in the XML, not in the solution",
        "blue_tray: initial pose 0.0500 m, 0.0000 rad from the XML's"]


def test_a_declared_repair_of_objects_given_one_place_is_checked_then_accepted(
        tmp_path: Path) -> None:
    """An XML that puts block_b where block_a stands: the scene moved block_b 10 cm and
    says so; accepted only when the XML poses really overlap and the move is declared."""
    text = BLOCKS_C_XML.read_text()
    b_pose = "1.000 0.000 0.000 0.300 0.000 1.000 0.000 0.600 0.000 0.000 1.000 -0.200"
    a_pose = "1.000 0.000 0.000 0.600 0.000 1.000 0.000 -0.100 0.000 0.000 1.000 -0.195"
    assert b_pose in text and a_pose in text
    tmp_path.mkdir(parents=True, exist_ok=True)
    overlapping = tmp_path / "blocksworldC_overlap.xml"
    overlapping.write_text(text.replace(b_pose, a_pose.replace("0.600", "0.620", 1)))
    claim = (f"{overlapping}: obj[block_b]/pose: overlapped block_a at the start (at x 0.620, "
             f"y -0.100): moved 10 cm to x 0.720, y -0.100")

    def run(name: str, xml_path: Path, repairs: tuple[str, ...]) -> dict:
        solution, scene = _blocks_c(tmp_path / name, xml_path=xml_path, repairs=repairs)
        record = json.loads(solution.read_text())
        xml = ct.read_xml(xml_path)
        start = _pose(xml["block_b"]["pose"])
        start[0] += 0.1  # where the scene moved it
        record["solution"]["waypoints"][0]["objects"]["block_b"] = start
        solution.write_text(json.dumps(record))
        return ct.check(solution, scene)

    out = run("declared", overlapping, (claim,))
    assert out["scene_mismatches"] == [], out
    assert len(out["scene_repairs"]) == 1 and "block_b: moved 0.100 m" in out["scene_repairs"][0]
    assert "overlaps block_a by" in out["scene_repairs"][0]
    out = run("undeclared", overlapping, ())
    assert out["scene_repairs"] == [] and not out["passed"]
    assert out["scene_mismatches"] == ["block_b: initial pose 0.1000 m, 0.0000 rad from the XML's"]
    out = run("no_overlap", BLOCKS_C_XML, (claim.replace(str(overlapping), str(BLOCKS_C_XML)),))
    assert out["scene_repairs"] == [] and not out["passed"] and out["scene_mismatches"]


def test_a_scene_moved_as_a_whole_is_no_mismatch(tmp_path: Path) -> None:
    solution, scene = _blocks_c(tmp_path)
    record = json.loads(solution.read_text())
    c, s = math.cos(0.3), math.sin(0.3)

    def move(pose: list[float]) -> list[float]:  # about z by 0.3 rad, then by (1, 0.5, 0.2)
        x, y, z = pose[:3]
        return [c * x - s * y + 1.0, s * x + c * y + 0.5, z + 0.2, 0.0, 0.0,
                math.sin(0.15), math.cos(0.15)]  # the poses' rotations are identities
    for body in record["solution"]["world"]:
        body["pose"] = move(body["pose"])
    for wp in record["solution"]["waypoints"]:
        wp["objects"] = {n: move(p) for n, p in wp["objects"].items()}
    solution.write_text(json.dumps(record))
    out = ct.check(solution, scene)
    assert out["passed"], out
    assert out["scene_offset"]["xyz"] == [1.0, 0.5, 0.2]
    assert out["scene_offset"]["angle_rad"] == pytest.approx(0.3)


def _run(*args: Path | str) -> tuple[int, dict]:
    proc = subprocess.run([sys.executable, str(HERE / "check_tamp2018.py"), *map(str, args)],
                          capture_output=True, text=True, timeout=120)
    lines = proc.stdout.strip().splitlines()
    assert len(lines) == 1, proc.stdout + proc.stderr
    return proc.returncode, json.loads(lines[0])


def test_the_command_line_exit_codes(tmp_path: Path) -> None:
    code, out = _run(*_blocks_c(tmp_path / "ok"))
    assert code == 0 and out["passed"]
    code, out = _run(*_blocks_c(tmp_path / "bad", held="arm"))
    assert code == 1 and not out["passed"]
    solution, scene = _blocks_c(tmp_path / "broken")
    scene.write_text("source: {format: tamp2018, scene: nowhere.xml, problem: x.pddl}")
    code, out = _run(solution, scene)
    assert code == 2 and "nowhere.xml" in out["error"]
    code, out = _run(tmp_path / "missing.json", scene)
    assert code == 2
    assert _run(solution)[0] == 2
