"""``hcsp bench parallel-chain``: the simulated pipelined schedule by hand, the traced
run is the in-process tree node for node, and the figures are consistent."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

from hcsp.bench.parallel_chain import StepTiming, chain_stats, pipelined_wall, trace_sequential
from hcsp.scene import load_scene

REPO = Path(__file__).resolve().parents[2]
GATES = REPO / "scenes" / "gates_3.yaml"
PICK = REPO / "scenes" / "pick_and_place.yaml"


def test_the_pipelined_schedule_by_hand() -> None:
    # 1: root -> node 1, ok (sample 1 s, plan 3 s); 2 dives into node 1 and may start
    # at t = 1 (+ overhead); 3 retries after 2's failure, so it waits for 2's end.
    steps = [StepTiming(0, 1, 1.0, 3.0, True, True),
             StepTiming(1, 2, 0.5, 1.0, False, True),
             StepTiming(1, 3, 2.0, 0.0, True, True)]
    assert pipelined_wall(steps, overhead_s=0.0) == pytest.approx(4.5)  # 1 + 1.5 + 2
    assert pipelined_wall(steps, overhead_s=0.1) == pytest.approx(4.7)
    assert pipelined_wall(steps, workers=1, overhead_s=0.0) == pytest.approx(7.5)  # serial
    # a child whose state is not the sample cannot start early: the serial schedule
    steps[0] = StepTiming(0, 1, 1.0, 3.0, True, False)
    assert pipelined_wall(steps, overhead_s=0.0) == pytest.approx(7.5)
    stats = chain_stats(steps, overhead_s=0.0)
    assert stats["dive_after_success"] == 1.0 and stats["retry_after_failure"] == 1.0
    assert stats["sample_share"] == pytest.approx(3.5 / 7.5)
    assert stats["pipelined_2_speedup"] == pytest.approx(1.0)


@pytest.mark.parametrize("scene_path", [GATES, PICK], ids=["gates_3", "pick_and_place"])
def test_the_traced_run_is_the_in_process_tree(scene_path: Path) -> None:
    scene = load_scene(scene_path)
    steps, traced = trace_sequential(scene, seed=5, budget=400)
    plain = scene.planner(seed=5)
    plain.run(budget=400, until_solved=True)
    assert traced.tree.signature() == plain.tree.signature()
    assert len(steps) == traced.iteration and traced.tree.solved
    stats = chain_stats(steps)
    assert 0.0 <= stats["dive_after_success"] <= 1.0
    seq = stats["expansion_s"]
    assert seq / 2 - 1e-9 <= stats["pipelined_2_s"] <= seq + 0.002 * len(steps) + 1e-9


def test_the_cli_writes_its_figures(tmp_path: Path) -> None:
    out = tmp_path / "chain.json"
    proc = subprocess.run(
        [sys.executable, "-m", "hcsp", "bench", "parallel-chain", "--scene", str(GATES),
         "--trials", "2", "--seed", "0", "--json", str(out), "-q"],
        capture_output=True, text=True, timeout=300, cwd=REPO)
    assert proc.returncode == 0, proc.stderr
    data = json.loads(out.read_text())
    assert len(data["rows"]) == 2 and "dive_after_success" in data["median"]
    assert "Dependency chain" in proc.stdout
    bad = subprocess.run([sys.executable, "-m", "hcsp", "bench", "parallel-chain", "--trials",
                          "0"], capture_output=True, text=True, timeout=120, cwd=REPO)
    assert bad.returncode == 2 and len(bad.stderr.strip().splitlines()) == 1
