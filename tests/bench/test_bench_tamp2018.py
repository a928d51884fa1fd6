"""``hcsp bench tamp2018 --ompl-log``: OMPL's own statistics script reads the log back."""

from __future__ import annotations

import importlib.util
import json
import sqlite3
import subprocess
import sys
from pathlib import Path

import pytest

BENCH = Path(__file__).resolve().parents[2] / "assets" / "benchmarks" / "tamp-2018"


@pytest.mark.slow
def test_the_ompl_log_becomes_a_planner_arena_database(tmp_path: Path) -> None:
    log, out = tmp_path / "tamp.log", tmp_path / "tamp.json"
    r = subprocess.run([sys.executable, "-m", "hcsp", "bench", "tamp2018", "--problems",
                        str(BENCH / "problem1"), "--only", "hanoi3", "--trials", "2",
                        "--time-limit", "2", "--scenes", str(tmp_path / "scenes"), "-q",
                        "--json", str(out), "--plot", str(tmp_path / "tamp.png"),
                        "--ompl-log", str(log)], capture_output=True, text=True, timeout=900)
    assert r.returncode == 0, r.stderr
    data = json.loads(out.read_text())
    runs = data["instances"]["hanoi3"]["runs"]
    assert len(runs) == 2 and all(run["iterations"] > 0 for run in runs)
    assert (tmp_path / "tamp.png").stat().st_size > 0
    spec = importlib.util.find_spec("ompl")
    assert spec is not None and spec.submodule_search_locations
    script = Path(next(iter(spec.submodule_search_locations))) / "ompl_benchmark_statistics.py"
    db = tmp_path / "benchmark.db"
    s = subprocess.run([sys.executable, str(script), str(log), "-d", str(db)],
                       capture_output=True, text=True, timeout=120)
    assert s.returncode == 0, s.stderr
    with sqlite3.connect(db) as con:
        (name,) = con.execute("SELECT name FROM experiments").fetchone()
        assert name == "tamp2018-hanoi3"
        planners = [p for (p,) in con.execute("SELECT name FROM plannerConfigs")]
        assert planners == ["mcts"]
        rows = con.execute("SELECT time, solved, iterations, nodes, failed_edges, "
                           "symbolic_plans FROM runs ORDER BY id").fetchall()
    assert [row[2] for row in rows] == [run["iterations"] for run in runs]
    assert [bool(row[1]) for row in rows] == [run["solved"] for run in runs]
    assert [row[5] for row in rows] == [run["symbolic_plans"] for run in runs]
