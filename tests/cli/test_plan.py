"""``hcsp plan`` on good input: the summary, ``--json``, flags overriding defaults."""

from __future__ import annotations

import json
import re
from pathlib import Path

import pytest

from hcsp.cli import main
from hcsp.scene import load_scene
from tests.cli_runner import run_hcsp as hcsp

REPO = Path(__file__).resolve().parents[2]
GATES_3 = REPO / "scenes" / "gates_3.yaml"
GATES_8 = REPO / "scenes" / "gates_8.yaml"
FIELDS = {
    "scene", "strategy", "seed", "solved", "iterations", "planning_time_s",
    "nodes", "edges", "failed", "succeeded", "solution",
}




def test_plan_gates_3_with_json(tmp_path: Path) -> None:
    out = tmp_path / "result.json"
    proc = hcsp("plan", GATES_3, "--json", out)
    assert proc.returncode == 0, proc.stderr
    assert proc.stderr == ""
    report = json.loads(out.read_text())
    assert FIELDS <= set(report)
    assert report["scene"] == "gates_3"
    assert (report["strategy"], report["seed"]) == ("mcts", 0)  # the scene's defaults
    assert report["solved"] is True
    assert report["edges"] == report["nodes"] - 1 == report["iterations"]
    assert report["failed"] + report["succeeded"] == report["edges"]
    assert report["planning_time_s"] > 0
    solution = report["solution"]
    assert solution[0]["node"] == 0 and solution[0]["action_path"] == []
    assert len(solution) == 4  # root + one move per wall
    last = solution[-1]
    assert last["is_goal"] is True
    assert last["state"]["parts"]["wall"] == [3.0]
    assert last["action_path"] == ["traverse", "move"]
    assert all(0 <= s["state"]["parts"]["p"][0] <= 1 for s in solution[1:])
    # the summary names the outcome, the counts and each step's action path
    text = proc.stdout
    assert "solved      yes" in text
    assert f"iterations  {report['iterations']}" in text
    assert f"{report['succeeded']} succeeded, {report['failed']} failed" in text
    assert "solution    3 steps" in text
    steps = [ln for ln in text.splitlines() if re.match(r"\s+\d+\. node ", ln)]
    assert len(steps) == 3 and all("traverse/move" in ln for ln in steps)
    # then the failures by action: every failed move, one reason pattern
    assert f"failures    {report['failed']} of {report['edges']} attempts" in text
    assert f"{report['failed']} × p=# hits wall #" in text
    assert f"wrote {out}" in text


def test_json_matches_an_in_process_run(tmp_path: Path) -> None:
    out = tmp_path / "r.json"
    proc = hcsp("plan", GATES_8, "--strategy", "random", "--seed", "3", "--json", out)
    assert proc.returncode == 0, proc.stderr
    report = json.loads(out.read_text())
    planner = load_scene(GATES_8).planner(strategy="random", seed=3)
    result = planner.run(budget=10000, until_solved=True)
    assert report["iterations"] == result.iterations
    assert report["nodes"] == len(planner.tree)
    assert [s["node"] for s in report["solution"]] == list(result.solution)


def test_flags_override_defaults(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "r.json"
    code = main(["plan", str(GATES_8), "--strategy", "normalized", "--seed", "11",
                 "--budget", "3", "--json", str(out)])
    report = json.loads(out.read_text())
    assert code == 1  # 3 iterations cannot cross 8 walls
    assert (report["strategy"], report["seed"], report["budget"]) == ("normalized", 11, 3)
    assert report["solved"] is False and report["solution"] == []
    assert report["iterations"] == 3 and report["stopped_by"] == "budget"
    assert "solved      no" in capsys.readouterr().out


def test_time_limit_stops_planning(tmp_path: Path) -> None:
    out = tmp_path / "r.json"
    code = main(["plan", str(GATES_8), "--time-limit", "1e-9", "--json", str(out)])
    report = json.loads(out.read_text())
    assert report["time_limit"] == 1e-9
    assert report["stopped_by"] in {"time_limit", "solved"}
    assert code == (0 if report["solved"] else 1)
    assert report["iterations"] <= 1


def test_help_describes_the_command() -> None:
    proc = hcsp("plan", "--help")
    assert proc.returncode == 0
    for flag in ("SCENE", "--strategy", "--seed", "--budget", "--time-limit", "--json", "exit"):
        assert flag in proc.stdout
    top = hcsp("--help")
    assert top.returncode == 0 and "plan" in top.stdout
