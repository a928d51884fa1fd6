"""``hcsp plan`` on bad input: the real CLI in a subprocess, one line, exit 2."""

from __future__ import annotations

import subprocess
from pathlib import Path

import pytest

from tests.cli_runner import edited_scene
from tests.cli_runner import run_hcsp as hcsp

REPO = Path(__file__).resolve().parents[2]
GATES_3 = REPO / "scenes" / "gates_3.yaml"




def edited(tmp_path: Path, edit) -> Path:
    return edited_scene(GATES_3, tmp_path, edit)


def assert_one_line_error(proc: subprocess.CompletedProcess[str], where: str) -> str:
    assert proc.returncode == 2, proc.stderr
    assert "Traceback" not in proc.stderr
    lines = proc.stderr.splitlines()
    assert len(lines) == 1, proc.stderr
    assert where in lines[0], lines[0]
    assert proc.stdout == ""
    return lines[0]


def _child_type(d):
    d["hierarchy"]["child"]["type"] = "foo"


def _sequence_child_type(d):
    d["hierarchy"] = {
        "type": "sequence",
        "children": [{"type": "gate_move"}, {"type": "foo"}],
    }


CASES = [
    ("unknown action", _child_type, "hierarchy.child.type",
     "unknown action type 'foo' (known: automata, checkpoint, gate_move, guard, parallel, pddl, "
     "repetition, "
     "sequence)"),
    ("unknown action in list", _sequence_child_type, "hierarchy.children[1].type",
     "unknown action type 'foo'"),
    ("unknown domain", lambda d: d["domain"].update(type="mars"), "domain.type",
     "unknown domain 'mars' (known: gates, manipulation)"),
    ("unknown predicate", lambda d: d["hierarchy"]["params"].update(until="never"),
     "hierarchy.params.until", "unknown predicate 'never' (known: passed_all_walls"),
    ("unknown strategy", lambda d: d["defaults"].update(strategy="greedy"),
     "defaults.strategy", "unknown strategy 'greedy'"),
    ("negative walls", lambda d: d["domain"]["params"].update(walls=-1),
     "domain.params.walls", "must be >= 1, got -1"),
    ("c not a number", lambda d: d["domain"]["params"].update(c="abc"),
     "domain.params.c", "expected a number, got string 'abc'"),
    ("max_repeats zero", lambda d: d["hierarchy"]["params"].update(max_repeats=0),
     "hierarchy.params.max_repeats", "must be >= 1, got 0"),
    ("walls a float", lambda d: d["domain"]["params"].update(walls=2.5),
     "domain.params.walls", "expected an integer"),
    ("unknown top key", lambda d: d.update(colour="red"), "colour", "unknown key 'colour'"),
    ("unknown action key", lambda d: d["hierarchy"]["child"].update(speed=2),
     "hierarchy.child.speed", "unknown key 'speed'"),
    ("unknown domain param", lambda d: d["domain"]["params"].update(wallz=3),
     "domain.params.wallz", "unknown key 'wallz'"),
    ("missing name", lambda d: d.pop("name"), "name", "missing required key"),
    ("missing hierarchy", lambda d: d.pop("hierarchy"), "hierarchy", "missing required key"),
    ("missing child", lambda d: d["hierarchy"].pop("child"), "hierarchy.child",
     "missing required key"),
    ("missing until", lambda d: d["hierarchy"]["params"].pop("until"),
     "hierarchy.params.until", "missing required parameter"),
    ("duplicate names", lambda d: d["hierarchy"]["child"].update(name="traverse"),
     "hierarchy.child.name", "duplicate action name 'traverse' (also used at hierarchy)"),
]


@pytest.mark.parametrize(
    ("edit", "key_path", "message"),
    [c[1:] for c in CASES],
    ids=[c[0] for c in CASES],
)
def test_bad_scene(tmp_path: Path, edit, key_path: str, message: str) -> None:
    path = edited(tmp_path, edit)
    line = assert_one_line_error(hcsp("plan", path), f"{path}: {key_path}: ")
    assert message in line


@pytest.mark.parametrize(
    ("text", "key_path", "message"),
    [
        ("name: x\ndomain:\n  type: gates\n   params: [\n", "line 4", "not valid YAML"),
        ("name: x\n\tdomain: 1\n", "line 2", "not valid YAML"),
        ("name: a\nname: b\n", "line 2", "duplicate key 'name'"),
        ("- just\n- a list\n", "", "the top level must be a mapping, got a list"),
        ("just some words\n", "", "the top level must be a mapping"),
        ("", "", "empty scene"),
    ],
    ids=["syntax", "tab", "duplicate key", "list", "scalar", "empty"],
)
def test_bad_yaml(tmp_path: Path, text: str, key_path: str, message: str) -> None:
    path = tmp_path / "bad.yaml"
    path.write_text(text)
    where = f"{path}: {key_path}: " if key_path else f"{path}: "
    line = assert_one_line_error(hcsp("plan", path), where)
    assert message in line


def test_binary_file(tmp_path: Path) -> None:
    path = tmp_path / "image.yaml"
    path.write_bytes(b"\x89PNG\r\n\x1a\n\x00\x00\xff\xfe")
    assert "not a text" in assert_one_line_error(hcsp("plan", path), f"{path}: ")


def test_missing_file(tmp_path: Path) -> None:
    path = tmp_path / "nope.yaml"
    assert assert_one_line_error(hcsp("plan", path), f"{path}: file not found")


def test_directory(tmp_path: Path) -> None:
    assert_one_line_error(hcsp("plan", tmp_path), f"{tmp_path}: is a directory")


@pytest.mark.parametrize(
    ("flags", "message"),
    [
        (["--budget", "0"], "--budget: must be >= 1, got 0"),
        (["--budget", "many"], "--budget: expected an integer, got 'many'"),
        (["--seed", "-3"], "--seed: must be >= 0"),
        (["--time-limit", "-1"], "--time-limit: must be a positive number of seconds"),
        (["--strategy", "greedy"], "--strategy: invalid choice: 'greedy'"),
    ],
)
def test_bad_flags(flags: list[str], message: str) -> None:
    line = assert_one_line_error(hcsp("plan", GATES_3, *flags), "hcsp plan: error: ")
    assert message in line


def test_unwritable_json(tmp_path: Path) -> None:
    target = tmp_path / "no" / "such" / "dir" / "out.json"
    proc = hcsp("plan", GATES_3, "--json", target)
    assert proc.returncode == 2 and "Traceback" not in proc.stderr
    lines = proc.stderr.splitlines()
    assert len(lines) == 1 and f"{target}: cannot write" in lines[0]
