"""``hcsp bench workbench``: the lag arithmetic, and the command's registration."""

from __future__ import annotations

import subprocess
import sys

import pytest

from hcsp_app.bench_workbench import TreeTimeline


def test_the_lag_is_how_old_the_drawn_tree_gets_before_each_redraw() -> None:
    t = TreeTimeline()
    # the planner's tree: 10 nodes at t=0.0, 20 at 0.1, 30 at 0.2, 40 at 0.3 (s)
    t.sizes = [(0.0, 10), (0.1, 20), (0.2, 30), (0.3, 40)]
    # redraws: 10 nodes at 0.05, 30 nodes at 0.25, 40 nodes at 0.32
    t.draws = [(0.05, 10), (0.25, 30), (0.32, 40)]
    # before the 2nd redraw the page showed 10 nodes, which the planner had at 0.0: 250 ms;
    # before the 3rd it showed 30, the planner's at 0.2: 120 ms
    assert t.lag_ms(0.0, 1.0) == pytest.approx([250.0, 120.0])
    assert t.lag_ms(0.3, 1.0) == pytest.approx([120.0])  # redraws in the window only
    t.draws.append((0.5, 50))
    t.draws.insert(3, (0.45, 45))  # the planner never had 45: no lag for what follows it
    assert t.lag_ms(0.4, 1.0) == pytest.approx([150.0])


def test_the_workbench_benchmark_is_a_subcommand_of_hcsp_bench() -> None:
    r = subprocess.run([sys.executable, "-m", "hcsp", "bench", "workbench", "--help"],
                       capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr
    assert "Step latency" in r.stdout and "--big-nodes" in r.stdout
