"""The Python API (hcsp.api): load, step, observe; a script's planner in the workbench's
session; the example scripts run as a user runs them."""

from __future__ import annotations

import re
import signal
import subprocess
import sys
import time
import urllib.request
from pathlib import Path

import pytest

from hcsp import api
from hcsp.core.tree import EdgeStatus

REPO = Path(__file__).resolve().parents[2]
EXAMPLES = REPO / "examples"
GATES = REPO / "scenes" / "gates_3.yaml"


def run_example(name: str, *args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, str(EXAMPLES / name), *args], capture_output=True,
                          text=True, timeout=60, cwd=REPO)


def test_step_observe_and_run_match_the_planner_of_the_command_line() -> None:
    planner = api.plan(GATES, seed=2)
    events: list[api.Event] = []
    assert planner.subscribe(events.append) is not None
    first = planner.step()
    assert first.iteration == 1 and planner.iteration == 1 and first.node_id == 1
    assert [type(e) for e in events] == [api.SearchStarted, api.NodeSelected, api.NodeAdded,
                                         api.StepFinished]
    result = planner.run()
    assert result.solved and planner.solved
    assert [n.id for n in planner.solution()] == list(result.solution)
    assert planner.solution()[-1].is_goal
    # the same scene and seed through the scene's own planner: the same tree
    scene = api.load_scene(GATES)
    other = scene.planner(seed=2)
    other.run(budget=scene.defaults.budget)
    assert len(other.tree) == len(planner.tree) and other.iteration == planner.iteration
    added = [e for e in events if isinstance(e, api.NodeAdded)]
    assert len(added) == planner.iteration == len(planner.tree) - 1
    assert sum(e.node.status is EdgeStatus.FAILED for e in added) == planner.tree.failed_count


def test_load_scene_reports_plugin_and_scene_errors_as_one_line(tmp_path: Path) -> None:
    with pytest.raises(api.PluginError, match=r"^plugin 'no_such_zz': cannot import"):
        api.load_scene(GATES, plugins=["no_such_zz"])
    bad = tmp_path / "bad.yaml"
    bad.write_text(GATES.read_text().replace("type: gate_move", "type: gate_mvoe"))
    with pytest.raises(api.SceneError, match=r"unknown action type 'gate_mvoe'"):
        api.load_scene(bad)


def test_the_workbench_session_steps_the_scripts_planner() -> None:
    from hcsp_app.session import PlanningSession

    planner = api.plan(GATES, seed=4, strategy="normalized")
    planner.run(budget=3, until_solved=False)
    seen: list[api.Event] = []
    planner.subscribe(seen.append)
    session = PlanningSession(GATES, scene=planner.scene, planner=planner.planner)
    try:
        assert session.planner is planner.planner
        assert (session.settings.strategy, session.settings.seed) == ("normalized", 4)
        session.step(2)
        deadline = time.monotonic() + 10
        while planner.iteration < 5 and time.monotonic() < deadline:
            time.sleep(0.01)
        assert planner.iteration == 5  # the session went on from the script's 3
        assert sum(isinstance(e, api.StepFinished) for e in seen) == 2  # observers kept
    finally:
        session.close()


def test_load_and_step_is_deterministic() -> None:
    a, b = run_example("load_and_step.py", "--seed", "3"), run_example("load_and_step.py",
                                                                       "--seed", "3")
    assert a.returncode == 0, a.stderr
    assert a.stdout == b.stdout
    lines = a.stdout.splitlines()
    assert lines[0] == "scene gates_3: mcts, seed 3"
    assert [ln.split(":")[0] for ln in lines[1:6]] == [f"iteration {i}" for i in range(1, 6)]
    nodes = int(re.search(r"tree (\d+) nodes", a.stdout).group(1))  # type: ignore[union-attr]
    assert nodes > 6 and "solved True" in a.stdout
    assert run_example("load_and_step.py", "--seed", "0").stdout != a.stdout


def test_the_observer_counts_every_event() -> None:
    a, b = run_example("observer.py", "--seed", "1"), run_example("observer.py", "--seed", "1")
    assert a.returncode == 0, a.stderr
    assert a.stdout == b.stdout
    counts = dict(re.findall(r"^(\w+) +(\d+)$", a.stdout, re.M))
    iterations = re.search(r"after (\d+) iterations", a.stdout).group(1)  # type: ignore[union-attr]
    assert counts["NodeAdded"] == counts["NodeSelected"] == counts["StepFinished"] == iterations
    assert counts["SearchStarted"] == "1"
    assert "solved True" in a.stdout and counts["SolutionFound"] == "1"
    assert re.search(r"^failed: hits wall \d+  x\d+$", a.stdout, re.M)


def test_serve_workbench_serves_the_scripts_planner_over_http() -> None:
    proc = subprocess.Popen([sys.executable, str(EXAMPLES / "serve_workbench.py"), "--port",
                             "0", "--steps", "4"], stdout=subprocess.PIPE,
                            stderr=subprocess.STDOUT, text=True, cwd=REPO)
    try:
        assert proc.stdout is not None
        first = proc.stdout.readline()
        assert first.strip() == "planned 4 iterations in Python: 5 nodes", first
        line = proc.stdout.readline()
        match = re.fullmatch(r"hcsp workbench: (http://127\.0\.0\.1:(\d+))\n", line)
        assert match, line
        assert int(match.group(2)) > 0
        with urllib.request.urlopen(match.group(1), timeout=10) as page:
            assert page.status == 200
            assert b"<html" in page.read().lower()
        proc.send_signal(signal.SIGINT)
        rest, _ = proc.communicate(timeout=30)
        assert proc.returncode == 0, rest
        assert "(4 iterations)" in rest  # nothing stepped it meanwhile
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
