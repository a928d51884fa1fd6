"""OMPL benchmark logs: written by hcsp, read back by OMPL's own statistics script."""

from __future__ import annotations

import importlib.util
import sqlite3
import subprocess
import sys
from pathlib import Path

import pytest

from hcsp.bench.ompl_log import PlannerRuns, RunProperty, log_path_for, write_ompl_log

PROPS = [
    RunProperty("time", "REAL"),
    RunProperty("solved", "BOOLEAN"),
    RunProperty("iterations", "INTEGER"),
    RunProperty("nodes", "INTEGER"),
    RunProperty("failed_edges", "INTEGER"),
    RunProperty("symbolic_plans", "INTEGER"),
]
COLUMNS = [p.name for p in PROPS]

# two strategies x three trials; random's second trial failed, and two values are missing
# (None, and a key left out); 1/3 checks that REALs keep their full precision
RUNS = {
    "mcts": [
        {"time": 0.25, "solved": True, "iterations": 12, "nodes": 40, "failed_edges": 3,
         "symbolic_plans": 1},
        {"time": 1 / 3, "solved": True, "iterations": 20, "nodes": 55, "failed_edges": 0,
         "symbolic_plans": 2},
        {"time": 2.0, "solved": True, "iterations": 31, "nodes": 70, "failed_edges": 5,
         "symbolic_plans": None},
    ],
    "random": [
        {"time": 0.5, "solved": True, "iterations": 50, "nodes": 90, "failed_edges": 7,
         "symbolic_plans": 1},
        {"time": 10.0, "solved": False, "iterations": 400, "nodes": 800, "failed_edges": 61,
         "symbolic_plans": 4},
        {"time": 3.75, "solved": True, "nodes": 120, "failed_edges": 9, "symbolic_plans": 1},
    ],
}


def _statistics_script() -> Path:
    """ompl_benchmark_statistics.py as the OMPL wheel installs it (inside the ompl package)."""
    spec = importlib.util.find_spec("ompl")
    assert spec is not None and spec.submodule_search_locations
    script = Path(next(iter(spec.submodule_search_locations))) / "ompl_benchmark_statistics.py"
    assert script.is_file(), script
    return script


def _write(path: Path) -> Path:
    return write_ompl_log(
        path, experiment="hanoi3", planners=[PlannerRuns(n, r) for n, r in RUNS.items()],
        properties=PROPS, time_limit_s=10.0, memory_limit_mb=2048.0, host="bench-host",
        seed=7, total_time_s=18.5, version="hcsp 0.1.0",
    )


def test_ompl_statistics_script_reads_the_log(tmp_path: Path) -> None:
    log = _write(tmp_path / "out.log")
    db = tmp_path / "out.db"
    proc = subprocess.run([sys.executable, str(_statistics_script()), str(log), "-d", str(db)],
                          capture_output=True, text=True, timeout=60)
    assert proc.returncode == 0, proc.stderr
    assert "Parsing data for random" in proc.stdout

    con = sqlite3.connect(db)
    try:
        exps = con.execute("SELECT id, name, totaltime, timelimit, memorylimit, runcount, "
                           "version, hostname, seed FROM experiments").fetchall()
        assert len(exps) == 1
        exp_id, *exp = exps[0]
        assert exp == ["hanoi3", 18.5, 10.0, 2048.0, 3, "hcsp 0.1.0", "bench-host", "7"]

        planners = dict(con.execute("SELECT name, id FROM plannerConfigs").fetchall())
        assert sorted(planners) == ["mcts", "random"]

        cols = [row[1] for row in con.execute("PRAGMA table_info(runs)")]
        assert cols == ["id", "experimentid", "plannerid", *COLUMNS]
        for name, runs in RUNS.items():
            rows = con.execute(f"SELECT experimentid, {', '.join(COLUMNS)} FROM runs "
                               "WHERE plannerid = ? ORDER BY id", (planners[name],)).fetchall()
            assert [r[0] for r in rows] == [exp_id] * 3
            expected = [tuple(None if run.get(c) is None else int(run[c]) if c != "time"
                              else run[c] for c in COLUMNS) for run in runs]
            assert [r[1:] for r in rows] == expected
        assert con.execute("SELECT COUNT(*) FROM runs").fetchone() == (6,)
        # the views the script builds from runs.time and runs.solved (Planner Arena's)
        best = dict(con.execute("SELECT plannerid, avg_solved FROM bestPlannerConfigs"))
        assert best == {planners["mcts"]: 1.0, planners["random"]: pytest.approx(2 / 3)}
    finally:
        con.close()


def test_log_layout(tmp_path: Path) -> None:
    lines = _write(tmp_path / "x" / "out.log").read_text().splitlines()
    assert lines[:2] == ["hcsp version 0.1.0", "Experiment hanoi3"]
    assert "3 runs per planner" in lines and "2 planners" in lines
    assert lines.count(".") == 2
    # BOOLEAN as 0/1, a missing value as an empty field, every value followed by "; "
    assert "10.0; 0; 400; 800; 61; 4; " in lines
    assert "3.75; 1; ; 120; 9; 1; " in lines
    assert "0.3333333333333333; 1; 20; 55; 0; 2; " in lines


def test_rejects_what_the_parser_cannot_read(tmp_path: Path) -> None:
    ok = {"planners": [], "properties": PROPS, "time_limit_s": 1.0}
    with pytest.raises(ValueError, match="experiment"):
        write_ompl_log(tmp_path / "a.log", experiment="two words", **ok)
    with pytest.raises(ValueError, match="solved BOOLEAN"):
        write_ompl_log(tmp_path / "a.log", experiment="e", planners=[],
                       properties=PROPS[:1], time_limit_s=1.0)
    with pytest.raises(ValueError, match="SQL identifier"):
        write_ompl_log(tmp_path / "a.log", experiment="e", planners=[], time_limit_s=1.0,
                       properties=[*PROPS, RunProperty("bad name", "REAL")])
    with pytest.raises(ValueError, match="unknown properties"):
        write_ompl_log(tmp_path / "a.log", experiment="e", properties=PROPS, time_limit_s=1.0,
                       planners=[PlannerRuns("p", [{"tiem": 1.0}])])


def test_log_path_for() -> None:
    assert log_path_for(Path("res/out.log"), "hanoi3", 1) == Path("res/out.log")
    assert log_path_for(Path("res/out.log"), "hanoi3", 2) == Path("res/out.hanoi3.log")
    assert log_path_for(Path("out"), "gates", 3) == Path("out.gates")
