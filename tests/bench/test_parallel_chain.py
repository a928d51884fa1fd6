"""``hcsp bench parallel-chain``: the simulated pipelined schedule by hand, the traced
run is the in-process tree node for node, and the figures are consistent."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

from hcsp.bench.parallel_chain import (
    StepTiming,
    chain_stats,
    deferred_shortening_wall,
    pipelined_wall,
    trace_sequential,
)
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


def test_exact_waits_for_every_earlier_iteration_and_the_oracle_for_the_source_only() -> None:
    # 1: root -> 1 ok (sample 1, plan 3); 2 dives into 1 (sample 0.5 fails: no plan);
    # 3 is a choice after that failure: node 0 again (sample 1, plan 1, ok);
    # 4 dives into 3's child (sample 1, plan 1).
    steps = [StepTiming(0, 1, 1.0, 3.0, True, True),
             StepTiming(1, 2, 0.5, 0.0, False, True),
             StepTiming(0, 3, 1.0, 1.0, True, True),
             StepTiming(3, 4, 1.0, 1.0, True, True)]
    # dive: 1 [0, 4] w0; 2 [1, 1.5] w1; 3 after 2's end [1.5, 3.5] w1; 4 at 3's sample:
    # 2.5, first free worker at 3.5 -> [3.5, 5.5]
    assert pipelined_wall(steps, overhead_s=0.0) == pytest.approx(5.5)
    # exact: 3 waits for 1's end too: [4, 6] w0 (or w1); 4 at 5 -> [5, 7]
    assert pipelined_wall(steps, overhead_s=0.0, rule="exact") == pytest.approx(7.0)
    # oracle: 3 grows the root, ready at 0: 1 [0, 4] w0, 2 [1, 1.5] w1, 3 [1.5, 3.5] w1,
    # 4 at 3's sample 2.5 -> w1 free at 3.5 -> [3.5, 5.5]; and with 3 workers 3 starts at 0
    assert pipelined_wall(steps, overhead_s=0.0, rule="oracle") == pytest.approx(5.5)
    assert pipelined_wall(steps, workers=3, overhead_s=0.0, rule="oracle") == pytest.approx(4.0)
    assert pipelined_wall(steps, workers=3, overhead_s=0.0, rule="dive") == pytest.approx(4.5)
    for rule in ("dive", "exact", "oracle"):  # one worker: the serial sum whatever the rule
        assert pipelined_wall(steps, workers=1, overhead_s=0.0, rule=rule) == pytest.approx(8.5)
    stats = chain_stats(steps, overhead_s=0.0)
    assert stats["exact_2_speedup"] == pytest.approx(8.5 / 7.0)
    assert stats["oracle_2_speedup"] == pytest.approx(8.5 / 5.5)
    with pytest.raises(ValueError, match="rule"):
        pipelined_wall(steps, rule="fifo")


def test_the_deferred_shortening_schedules_by_hand() -> None:
    # iterations without shortening: 1 [0, 2] w0 (4 s, 2 s of it shortening), 2 [2, 3] w1
    # (none), 3 [3, 5] w1 (3 s, 1 s shortening); w0, idle from 2, shortens 1 in [2, 4]
    # (before 3 may start at 3); 3's shortening waits for 3's end: [5, 6] on w0
    steps = [StepTiming(0, 1, 1.0, 3.0, True, True, 2.0),
             StepTiming(1, 2, 0.5, 0.5, False, True),
             StepTiming(2, 3, 1.0, 2.0, True, True, 1.0)]
    assert deferred_shortening_wall(steps, overhead_s=0.0) == pytest.approx(6.0)
    # overheads: iterations 0.1 apart (3 ends at 5.2), each shortening ready 0.1 later
    assert deferred_shortening_wall(steps, overhead_s=0.1) == pytest.approx(6.3)
    # one worker: everything in a row
    assert deferred_shortening_wall(steps, workers=1, overhead_s=0.0) == pytest.approx(8.0)
    stats = chain_stats(steps, overhead_s=0.0)
    assert stats["shortening_share"] == pytest.approx(3.0 / 8.0)
    assert stats["background_2_speedup"] == pytest.approx(8.0 / 6.0)
    # nothing to shorten: the serial schedule whatever the workers
    plain = [StepTiming(s.source, s.node, s.sample_s, s.plan_s, s.ok, s.reached_is_sample)
             for s in steps]
    assert deferred_shortening_wall(plain, overhead_s=0.0) == pytest.approx(8.0)
    # "exact": 2 dives into 1 and starts at 1's sample, [1, 2]; 3 follows a failure, so
    # it waits for every iteration: [2, 4]; the other worker shortens 1 in [2, 4], and
    # 3's shortening runs in [4, 5]
    assert deferred_shortening_wall(steps, rule="exact", overhead_s=0.0) == pytest.approx(5.0)
    # shortening that dominates: the iterations (0.1 s each) run back to back on w1
    # until t = 1 while w0 shortens 1; the other 9 shortenings (0.9 s) then share both
    heavy = [StepTiming(i, i + 1, 0.0, 1.0, True, True, 0.9) for i in range(10)]
    assert deferred_shortening_wall(heavy, overhead_s=0.0) == pytest.approx(1.0 + 5 * 0.9)
    with pytest.raises(ValueError, match="rule"):
        deferred_shortening_wall(steps, rule="oracle")


def test_a_shortening_never_holds_up_the_search() -> None:
    # 1 [0, 1] w0 (5 s of shortening: w0 does it in [1.1, 6.1]), 2 [1.1, 2.1] w1,
    # 3 [2.2, 2.7] w1 (0.5 s of shortening, ready at 2.8), 4 [2.8, 3.8] w1. At 3.8 w1
    # could shorten 3 until 4.3, but 5 may start at 3.9 and w0 is busy until 6.1: 5
    # runs [3.9, 6.9] and 3's shortening waits for w0, [6.1, 6.6]. (Greedy, 5 would
    # start at 4.3 and end at 7.3.)
    steps = [StepTiming(0, 1, 0.0, 6.0, True, True, 5.0),
             StepTiming(1, 2, 0.0, 1.0, True, True),
             StepTiming(2, 3, 0.0, 1.0, True, True, 0.5),
             StepTiming(3, 4, 0.0, 1.0, True, True),
             StepTiming(4, 5, 0.0, 3.0, True, True)]
    assert deferred_shortening_wall(steps, overhead_s=0.1) == pytest.approx(6.9)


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
    shorten = [s.shorten_s for s in steps]
    assert all(0.0 <= r <= s.plan_s for r, s in zip(shorten, steps, strict=True))
    if scene_path == PICK:  # its arm edges are planned with OMPL and shortened
        assert sum(shorten) > 0.0 and 0.0 < stats["shortening_share"] < 1.0
    else:  # the gate world plans no paths with OMPL
        assert sum(shorten) == 0.0 and stats["background_2_speedup"] == pytest.approx(
            seq / (seq + 0.002 * (len(steps) - 1)))
    for key in ("exact_2_speedup", "oracle_2_speedup", "background_2_speedup",
                "background_exact_2_speedup"):  # 2 workers: at most twice, and
        # at worst the serial time plus the dispatch overheads
        assert seq / (seq + 0.002 * len(steps)) - 1e-9 <= stats[key] <= 2.0 + 1e-9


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


def test_the_speculative_schedule_by_hand() -> None:
    # 1 runs [0, 3] on w0; with speculation after 0.5 s the other worker starts 2 at 0.5
    failing = [StepTiming(0, 1, 0.0, 3.0, False, True), StepTiming(0, 2, 0.0, 1.0, True, True)]
    assert deferred_shortening_wall(failing, overhead_s=0.0) == pytest.approx(4.0)
    # it failed, as speculated: 2 keeps its start, [0.5, 1.5] on w1; the run ends with 1
    assert deferred_shortening_wall(failing, overhead_s=0.0,
                                speculate_after_s=0.5) == pytest.approx(3.0)
    # it succeeded: w1 threw its speculative expansion away at 3.03, 2 runs [3, 4] on w0
    moving = [StepTiming(0, 1, 0.0, 3.0, True, True), failing[1]]
    assert deferred_shortening_wall(moving, overhead_s=0.0, speculate_after_s=0.5,
                                dropped_s=0.03) == pytest.approx(4.0)
    # an iteration shorter than the threshold is not speculated on
    assert deferred_shortening_wall(failing, overhead_s=0.0,
                                speculate_after_s=5.0) == pytest.approx(4.0)
    with pytest.raises(ValueError, match="serial"):
        deferred_shortening_wall(failing, rule="exact", speculate_after_s=0.5)
