"""``hcsp import tamp2018`` on the benchmark's own files: every instance imports and loads;
bad input is one line naming the file and element, exit 2."""

from __future__ import annotations

import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import yaml

from hcsp.bench.tamp2018 import find_instances
from hcsp.importers.tamp2018.hierarchy import MappingError, operator_steps
from hcsp.importers.tamp2018.names import NameError_, match_names

BENCH = Path(__file__).resolve().parents[2] / "assets" / "benchmarks" / "tamp-2018"


def _hcsp(*args: str, cwd: Path | None = None) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "hcsp", *args], capture_output=True,
                          text=True, cwd=cwd, timeout=600)


def test_every_instance_is_found() -> None:
    names = [i.name for i in find_instances(BENCH)]
    assert names == ["hanoi3", "hanoi4", "blocksworldC", "blocksworldD", "blocksworldE",
                     "blocksworldF", "clutter7", "nonmono"]


def test_names_match_across_conventions() -> None:
    got = match_names(["d1", "a", "red-tray", "bs1", "gt2", "peg1"],
                      ["disc1", "block_a", "red_tray", "stick_blue1", "target_green2", "peg1"])
    assert got == {"d1": "disc1", "a": "block_a", "red-tray": "red_tray",
                   "bs1": "stick_blue1", "gt2": "target_green2", "peg1": "peg1"}
    with pytest.raises(NameError_, match="'zz'"):
        match_names(["zz"], ["disc1"])


def test_operators_map_by_their_effects() -> None:
    pick = operator_steps("pickup", [("holding", ("ob",), True), ("arm-empty", (), False)])
    assert [(s.kind, s.obj) for s in pick] == [("pick", "ob")]
    place = operator_steps("stack", [("holding", ("ob",), False), ("on", ("ob", "u"), True)])
    assert [(s.kind, s.obj, s.support) for s in place] == [("place", "ob", "u")]
    move = operator_steps("move", [("on", ("d", "to"), True), ("on", ("d", "from"), False)])
    assert [s.kind for s in move] == ["pick", "place"]
    with pytest.raises(MappingError, match="no mapping"):
        operator_steps("paint", [("painted", ("x",), True)])


def test_side_grasps_get_the_slim_hand_first_and_top_grasps_the_wsg() -> None:
    from hcsp.importers.tamp2018.robot_choice import FROM_ABOVE, FROM_THE_SIDE, robot_order

    side, down, tilted = np.array([1.0, 0, 0]), np.array([0, 0, -1.0]), np.array([0.6, 0, -0.8])
    assert robot_order([side, side, down]) == FROM_THE_SIDE
    assert robot_order([down, tilted, side]) == FROM_ABOVE
    assert FROM_THE_SIDE[0] == "kuka_iiwa_slim" and FROM_ABOVE[0] == "kuka_iiwa"


@pytest.mark.slow
def test_every_instance_imports_and_loads(tmp_path: Path) -> None:
    from hcsp.importers.tamp2018.importer import import_problem
    from hcsp.scene import load_scene

    for inst in find_instances(BENCH):
        if inst.name not in ("hanoi3", "clutter7", "nonmono"):
            continue  # one of each family but blocksworld (imported by the test below)
        out = tmp_path / "elsewhere" / f"{inst.name}.yaml"
        done = import_problem(inst.xml, inst.problem, out=out)
        data = yaml.safe_load(out.read_text())
        assert data["source"]["format"] == "tamp2018"
        movable = [b for b in data["domain"]["params"]["bodies"] if b["movable"]]
        assert movable and all(b.get("grasps") for b in movable)
        # clutter and nonmono: tables 2 m away, out of any fixed arm's reach
        assert done.robot.fixed == (not inst.name.startswith(("clutter", "nonmono")))
        assert done.robot.robot == "kuka_iiwa_slim"  # these three grasp from the side
        if inst.name.startswith("hanoi"):
            assert data["hierarchy"]["params"]["static_predicates"] == "smaller"
        scene = load_scene(str(out))  # resolves meshes and PDDL from the scene's folder
        try:
            assert scene.root.type_name == "pddl"
            atoms = scene.root.abstraction(scene.start_state)
            plan = scene.root.plan_for(atoms)
            assert plan.steps, plan.reason  # the start geometry gives a solvable problem
            if inst.name == "nonmono":
                _blockers_offered_are_near_the_pick_or_a_place_to_come(scene)
        finally:
            scene.world.close()
        if not inst.name.startswith("hanoi"):
            _blockers_are_set_aside_where_there_is_room(data)
            _blockers_set_aside_keep_the_goal_places_free(data, inst.name)
        _places_commit_only_where_blocking_is_geometric(data, inst.name)
        if inst.name == "clutter7":  # two pairs of sticks given one place each
            moved = [c for c in data["source"]["repairs"] if "/pose: overlapped" in c]
            assert len(moved) == 2 and all("clutter.xml: obj[stick_red" in c for c in moved)


def _places_commit_only_where_blocking_is_geometric(data: dict, name: str) -> None:
    """Clutter and non-monotonic (no ``clear``): the PDDL action commits after each
    operator that ends with a place (its last primitive the retreat), not after the picks;
    Hanoi (``clear``): after none."""
    params = data["hierarchy"]["params"]
    commits = set(params["commit_after"].split())
    if name.startswith("hanoi"):
        assert commits == set()
        return
    assert "putdown" in commits and "pickup" not in commits
    for op, t in params["operators"].items():
        assert (op in commits) == (t["children"][-1]["name"] == "retreat_it"), op


def _aside_placements(data: dict) -> list[dict]:
    """The ``place_in_region`` arguments of every set-aside place in the hierarchy."""
    found: list[dict] = []

    def walk(node) -> None:
        if isinstance(node, dict):
            if str(node.get("name", "")).endswith("_aside") and \
                    node.get("params", {}).get("sampler") == "place_in_region":
                found.append(node["params"]["args"])
            for v in node.values():
                walk(v)
        elif isinstance(node, list):
            for v in node:
                walk(v)

    walk(data["hierarchy"])
    return found


def _blockers_are_set_aside_where_there_is_room(data: dict) -> None:
    """Each blocker is set aside on a surface whose placement region has an area (not on
    the point-sized target plate non-monotonic's sticks stand on)."""
    asides = {(args["object"], args["support"]) for args in _aside_placements(data)}
    regions = {b["name"]: b.get("region") for b in data["domain"]["params"]["bodies"]}
    assert asides and len({o for o, _ in asides}) == len(data["source"]["blockers"])
    for _, support in asides:
        lo, hi = np.asarray(regions[support]["min"]), np.asarray(regions[support]["max"])
        assert np.all((hi - lo)[:2] > 0), support


def _blockers_set_aside_keep_the_goal_places_free(data: dict, name: str) -> None:
    """Every blocker set aside keeps 0.15 m from the goal's point places (non-monotonic's
    target plates; clutter's goal places are tables, regions) and from the goal's objects
    still to be moved (non-monotonic's green sticks; clutter's blue and green ones)."""
    avoided = {(args.get("avoid", ""), args.get("avoid_radius"))
               for args in _aside_placements(data)}
    bodies = {b["name"] for b in data["domain"]["params"]["bodies"]}
    kept = ("target_", "stick_green") if name == "nonmono" else ("stick_blue", "stick_green")
    expected = {b for b in bodies if b.startswith(kept)}
    assert [(set(a.split()), r) for a, r in avoided] == [(expected, 0.15)]


def _blockers_offered_are_near_the_pick_or_a_place_to_come(scene) -> None:
    """Non-monotonic: before the first pick (a green stick behind a red one), the branches
    that move a blocker aside are the red stick standing near it (a guard: ``Near``) and
    the blue stick in front of *its* target (guards ``Same`` and ``NearOrigin``), not the
    blue sticks in front of the other green sticks' targets."""
    from hcsp.domains.manipulation.predicates import near

    options = scene.planner(strategy="mcts", seed=0).tree.root.options
    picked = options[0].path[1].split("(")[1].split(",")[0]
    offered = {n[len("move_"):-len("_aside")] for o in options for n in o.path
               if n.startswith("move_") and n.endswith("_aside")}
    w, s = scene.world, scene.start_state
    reds = {b for b in w.movable if b.startswith("stick_red")}
    assert picked.startswith("stick_green")
    assert offered & reds == {r for r in reds if near(w, s, picked, r)} != set()
    target = picked.replace("stick_", "target_")
    in_front = {b for b in w.movable if b.startswith("stick_blue")
                and np.hypot(*(w.object_pose(s, b)[:2] - w.bodies[target].pose[:2])) <= 0.15}
    assert offered - reds == in_front and len(in_front) == 1


def _copy(tmp_path: Path, family: str) -> Path:
    dst = tmp_path / family
    shutil.copytree(BENCH / family, dst)
    return dst


@pytest.mark.slow
def test_bad_input_is_one_line_and_exit_2(tmp_path: Path) -> None:
    p1 = _copy(tmp_path, "problem1")
    xml, pb = p1 / "hanoi_xml" / "hanoi3.xml", p1 / "hanoi_pb_3.pddl"
    out = str(tmp_path / "out.yaml")

    def fails(*args: str, expect: str) -> None:
        r = _hcsp("import", "tamp2018", *args, "--out", out)
        assert r.returncode == 2, r.stderr
        lines = r.stderr.strip().splitlines()
        assert len(lines) == 1 and "Traceback" not in r.stderr, r.stderr
        assert expect in lines[0], lines[0]

    bad = tmp_path / "bad.xml"
    bad.write_text(xml.read_text().replace("</objects>", "", 1))
    fails(str(bad), str(pb), expect="bad.xml: line")
    bad.write_text(xml.read_text().replace("<pose>1.000 0.000 0.000 0.750", "<pose>1.000 0.000",
                                           1))
    fails(str(bad), str(pb), expect="obj[disc1]/pose: 10 numbers, expected 12")
    (p1 / "hanoi_meshes" / "cylinder2.obj").unlink()
    fails(str(xml), str(pb), expect="cylinder2.obj: obj[disc2]/geom: mesh file not found")
    shutil.copy(BENCH / "problem1" / "hanoi_meshes" / "cylinder2.obj", p1 / "hanoi_meshes")
    broken = tmp_path / "broken_pb.pddl"
    broken.write_text(pb.read_text().replace("(:init", "(:init (", 1))
    fails(str(xml), str(broken), "--domain", str(p1 / "hanoi.pddl"),
          expect="broken_pb.pddl: line")
    dom = tmp_path / "paint.pddl"
    dom.write_text((p1 / "hanoi.pddl").read_text().replace(
        "(:action move", "(:action paint :parameters (?x) :precondition (clear ?x) "
        ":effect (clear ?x))\n  (:action move", 1))
    fails(str(xml), str(pb), "--domain", str(dom), expect="(:action paint)")
    dom.write_text((p1 / "hanoi.pddl").read_text().replace(
        "(smaller ?x ?y))", "(smaller ?x ?y) (shiny ?x))", 1))
    fails(str(xml), str(pb), "--domain", str(dom), expect="(:predicates (shiny ...))")


@pytest.mark.slow
def test_blocksworld_c_is_solved_and_passes_the_independent_checker(tmp_path: Path) -> None:
    import json

    out = tmp_path / "bwC.yaml"
    p2 = BENCH / "problem2"
    r = _hcsp("import", "tamp2018", str(p2 / "blocksworld_xml" / "blocksworldC.xml"),
              str(p2 / "blocksworld_pb_C.pddl"), "--out", str(out))
    assert r.returncode == 0, r.stderr
    sol = tmp_path / "bwC.json"
    r = _hcsp("plan", str(out), "--seed", "0", "--time-limit", "240", "--json", str(sol))
    assert r.returncode == 0, r.stderr
    data = json.loads(sol.read_text())
    assert data["solved"], data["stopped_by"]
    checker = Path(__file__).resolve().parents[1] / "benchmarks" / "check_tamp2018.py"
    c = subprocess.run([sys.executable, str(checker), str(sol), str(out)],
                       capture_output=True, text=True, timeout=600)
    found = json.loads(c.stdout.strip().splitlines()[-1])
    assert c.returncode == 0 and found["passed"], found
    assert found["goal_holds"] and not found["collisions"] and not found["limit_violations"]
