"""Bad PDDL and bad operator templates: one-line SceneErrors naming the file (or key) and line."""

from __future__ import annotations

import shutil
from pathlib import Path

import pytest
import yaml

from hcsp.scene import SceneError, scene_from_dict
from tests.cli_runner import run_hcsp

SCENES = Path(__file__).resolve().parents[3] / "scenes"
SCENE = SCENES / "table_rearrangement.yaml"
DOMAIN = (SCENES / "table_rearrangement_domain.pddl").read_text()
PROBLEM = (SCENES / "table_rearrangement_problem.pddl").read_text()


def _line_of(text: str, needle: str) -> int:
    return next(i for i, line in enumerate(text.splitlines(), 1) if needle in line)


def _copy(tmp_path: Path, *, domain: str = DOMAIN, problem: str = PROBLEM, edit=None) -> Path:
    """The scene and its two .pddl files in ``tmp_path`` (the texts and data as edited)."""
    (tmp_path / "table_rearrangement_domain.pddl").write_text(domain)
    (tmp_path / "table_rearrangement_problem.pddl").write_text(problem)
    data = yaml.safe_load(SCENE.read_text())
    if edit is not None:
        edit(data)
    path = tmp_path / "scene.yaml"
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    return path


def _error(path: Path) -> str:
    data = yaml.safe_load(path.read_text())
    with pytest.raises(SceneError) as info:
        scene_from_dict(data, source=str(path))
    text = str(info.value)
    assert "\n" not in text
    return text


def test_a_syntax_error_in_the_domain_file_names_the_file_and_line(tmp_path) -> None:
    needle = "(:action PlaceBlockOnTable"
    broken = DOMAIN.replace(needle, "(:action PlaceBlockOnTable :parameters (")
    text = _error(_copy(tmp_path, domain=broken))
    # the reader stops at the first token that cannot follow: the next line's ':parameters'
    line = _line_of(broken, ":parameters (?block - block ?table - table)")
    assert line == _line_of(broken, needle) + 1
    domain_file = tmp_path / "table_rearrangement_domain.pddl"
    assert text.startswith(f"{domain_file}: line {line}: not valid PDDL: "), text
    assert text.endswith(f"(PDDL domain of action 'rearrange' in {tmp_path / 'scene.yaml'})")


def test_a_semantic_error_in_the_problem_file_names_its_line(tmp_path) -> None:
    broken = PROBLEM.replace("(On C A)", "(On C Q)")  # Q is no object
    text = _error(_copy(tmp_path, problem=broken))
    line = _line_of(broken, "(On C Q)")
    assert text.startswith(f"{tmp_path / 'table_rearrangement_problem.pddl'}: line {line}: "
                           f"not valid PDDL: "), text
    assert " q" in text.lower()


def test_an_undeclared_type_without_line_info_is_found_in_the_text(tmp_path) -> None:
    # unified_planning reports this one without a line: the name is looked up
    broken = PROBLEM.replace("T - table", "T - desk")
    text = _error(_copy(tmp_path, problem=broken))
    assert text.startswith(f"{tmp_path / 'table_rearrangement_problem.pddl'}: line "
                           f"{_line_of(broken, 'desk')}: not valid PDDL: unknown name 'desk'"), text


def test_a_syntax_error_in_inline_pddl_names_the_key_path_and_line(tmp_path) -> None:
    broken = DOMAIN.replace("(:predicates", "(:predicates (")

    def inline(d):
        d["hierarchy"]["params"]["domain"] = broken

    text = _error(_copy(tmp_path, edit=inline))
    line = _line_of(broken, "(:predicates (")
    assert text.startswith(f"{tmp_path / 'scene.yaml'}: hierarchy.params.domain: "
                           f"line {line + 1} of the inline PDDL: not valid PDDL: "), text


def test_a_missing_pddl_file_is_one_line_with_its_path(tmp_path) -> None:
    def missing(d):
        d["hierarchy"]["params"]["problem"] = "no_such_problem.pddl"

    text = _error(_copy(tmp_path, edit=missing))
    assert text == (f"{tmp_path / 'scene.yaml'}: hierarchy.params.problem: PDDL file not "
                    f"found: {tmp_path / 'no_such_problem.pddl'}")


def test_a_domain_mismatch_is_reported_in_the_problem(tmp_path) -> None:
    broken = PROBLEM.replace("(:domain table-rearrangement)", "(:domain blocksworld)")
    text = _error(_copy(tmp_path, problem=broken))
    assert f": line {_line_of(broken, 'blocksworld')}: the problem is for domain " in text


def _edit(change):
    def edit(d):
        change(d["hierarchy"]["params"])
    return edit


@pytest.mark.parametrize(
    ("kwargs", "where", "message"),
    [
        (dict(domain=DOMAIN.replace("(Graspable ?a - object)",
                                    "(Graspable ?a - object) (Shiny ?a - object)")),
         "hierarchy.params.domain",
         "PDDL predicate 'shiny' has no geometric definition in domain 'manipulation' "
         "(known: BaseNear, Graspable, Near, NearOrigin, NextTo, On, RobotIsGrasping, Same, "
         "arm-empty, clear, holding, on-surface)"),
        (dict(problem=PROBLEM.replace("A B C - block", "A B C D - block")),
         "hierarchy.params.problem",
         "PDDL object 'd' is no body of the scene (bodies: T, A, B, C)"),
        (dict(edit=_edit(lambda p: p["operators"].update(GrabBlock=p["operators"]["GraspBlock"]))),
         "hierarchy.params.operators.GrabBlock", "no operator 'GrabBlock' in the PDDL domain"),
        (dict(edit=_edit(lambda p: p["operators"]["GraspBlock"]["children"][0]["params"]["args"]
                         .update(object="{blok}"))),
         "hierarchy.params.operators.GraspBlock.children[0].params.args.object",
         "GraspBlock(A): unknown placeholder {blok} (known: block)"),
        (dict(edit=_edit(lambda p: p["operators"]["GraspBlock"]["children"][0]["params"]["args"]
                         .update(object="{block}x"))),
         "hierarchy.params.operators.GraspBlock.children[0].params.args.object",
         "GraspBlock(A): unknown movable object 'Ax'"),
        (dict(edit=_edit(lambda p: p["operators"]["GraspBlock"]["children"][1]
                         .update(type="squeeze"))),
         "hierarchy.params.operators.GraspBlock.children[1].type", "unknown action type 'squeeze'"),
        (dict(edit=_edit(lambda p: p["operators"]["GraspBlock"].update(name="grab"))),
         "hierarchy.params.operators.GraspBlock.name", "a template's root is named by its user"),
    ],
    ids=["predicate", "object", "operator", "placeholder", "grounded name", "type", "root name"],
)
def test_bad_templates_and_names_are_one_line_at_the_key_path(tmp_path, kwargs, where,
                                                              message) -> None:
    text = _error(_copy(tmp_path, **kwargs))
    assert text.startswith(f"{tmp_path / 'scene.yaml'}: {where}: "), text
    assert message in text, text


@pytest.mark.slow
def test_the_command_line_reports_bad_pddl_in_one_line(tmp_path) -> None:
    scene = _copy(tmp_path, domain=DOMAIN.replace("(:requirements", "(:requirements )"))
    proc = run_hcsp("plan", scene, cwd=tmp_path)
    assert proc.returncode == 2, proc.stdout + proc.stderr
    assert "Traceback" not in proc.stderr
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and "table_rearrangement_domain.pddl: line " in lines[0], lines
    # a pddl file given relative to the scene resolves next to it, wherever hcsp runs
    shutil.copy(SCENES / "table_rearrangement_domain.pddl", tmp_path)
    ok = run_hcsp("plan", scene, "--budget", "1", cwd=tmp_path)
    assert ok.returncode in (0, 1) and "Traceback" not in ok.stderr, ok.stderr


def test_commit_after_an_operator_the_domain_lacks_names_the_key_and_the_operators(
        tmp_path) -> None:
    def edit(data) -> None:
        data["hierarchy"]["params"]["commit_after"] = "PlaceBlockOnTable fly"

    text = _error(_copy(tmp_path, edit=edit))
    assert "hierarchy.params.commit_after" in text and "'fly' is not an operator" in text
    assert "placeblockontable" in text  # the operators it has
