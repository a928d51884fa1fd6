"""``hcsp plan --workers/--ray`` and ``hcsp bench parallel``: the real CLI in a subprocess."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from tests.cli_runner import REPO
from tests.cli_runner import run_hcsp as hcsp

GATES_8 = REPO / "scenes" / "gates_8.yaml"
PNG_MAGIC = b"\x89PNG\r\n\x1a\n"


def _one_line_error(proc: subprocess.CompletedProcess[str], words: str) -> None:
    assert proc.returncode == 2, proc.stdout + proc.stderr
    assert "Traceback" not in proc.stderr
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1, proc.stderr
    assert words in lines[0], lines[0]


def test_plan_with_workers_is_reproducible(tmp_path: Path) -> None:
    """The same tree whether idle workers block at once or spin first."""
    outs = []
    for name, spin in (("a", "0"), ("b", "0.3")):
        res = hcsp("plan", GATES_8, "--workers", "2", "--deterministic", "--seed", "4",
                   "--idle-spin", spin, "--json", tmp_path / name)
        assert res.returncode == 0, res.stdout + res.stderr
        assert "parallel    local, 2 workers, 2 in flight, folded in dispatch order" in res.stdout
        outs.append(json.loads((tmp_path / name).read_text()))
    a, b = outs
    assert a["parallel"]["backend"] == "local" and a["parallel"]["deterministic"] is True
    assert (a["parallel"]["idle_spin_s"], b["parallel"]["idle_spin_s"]) == (0.0, 0.3)
    assert a["solved"] and a["parallel"]["lost"] == 0
    assert [s["node"] for s in a["solution"]] == [s["node"] for s in b["solution"]]
    assert (a["nodes"], a["failed"]) == (b["nodes"], b["failed"])


@pytest.mark.parametrize("args,words", [
    (["--ray", "127.0.0.1:1"], "--ray 127.0.0.1:1: no Ray cluster reachable there"),
    (["--ray", "nowhere"], "expected HOST:PORT, ray://HOST:PORT or auto"),
    (["--in-flight", "2"], "--in-flight needs --workers or --ray"),
    (["--deterministic"], "--deterministic needs --workers or --ray"),
    (["--pending", "loss"], "--pending needs --workers or --ray"),
    (["--workers", "1", "--strategy", "random", "--pending", "loss"],
     "strategy 'random' has no pending scheme"),
    (["--workers", "0"], "must be >= 1, got 0"),
    (["--workers", "2", "--record", "x.rrd"], "--record cannot be combined with --workers"),
    (["--trees", "2"], "--trees needs --workers or --ray"),
    (["--workers", "2", "--trees", "3"], "3 trees need at least 3 expansions in flight, got 2"),
    (["--workers", "2", "--trees", "2", "--pipeline"], "--trees grows independent trees"),
    (["--workers", "2", "--trees", "2", "--keep-going"], "drop --keep-going"),
    (["--workers", "1", "--idle-spin", "-1"], "--idle-spin must be a number of seconds >= 0"),
])
def test_bad_parallel_flags_are_one_line(args, words, tmp_path: Path) -> None:
    _one_line_error(hcsp("plan", GATES_8, *args, cwd=tmp_path), words)


def test_ray_missing_is_one_line(tmp_path: Path) -> None:
    """Without an importable ray package (a stub that fails to import stands first on
    the path), --ray says how to get it."""
    stub = tmp_path / "stub" / "ray"
    stub.mkdir(parents=True)
    (stub / "__init__.py").write_text("raise ImportError('no ray here')\n")
    env = dict(os.environ, PYTHONPATH=os.pathsep.join(
        [str(tmp_path / "stub"), str(REPO), os.environ.get("PYTHONPATH", "")]))
    proc = subprocess.run([sys.executable, "-m", "hcsp", "plan", str(GATES_8), "--ray"],
                          capture_output=True, text=True, cwd=REPO, env=env, timeout=120)
    _one_line_error(proc, "--ray needs the ray package: pip install 'ray==2.61.0'")


def test_bench_parallel_json_png_and_table(tmp_path: Path) -> None:
    res = hcsp("bench", "parallel", "--scene", GATES_8, "--workers", "1,2", "--backends",
               "local", "--trials", "2", "--seed", "1", "-q", "--json", tmp_path / "p.json",
               "--plot", tmp_path / "p.png", cwd=tmp_path)
    assert res.returncode == 0, res.stdout + res.stderr
    data = json.loads((tmp_path / "p.json").read_text())
    assert set(data["backends"]) == {"local"}
    per = data["backends"]["local"]
    assert set(per) == {"1", "2"}
    for s in per.values():
        assert s["solved"] == 2 and s["n"] == 2
        assert s["median_wall_s"] > 0 and s["expansions_per_s"] > 0
    assert per["1"]["speedup_wall"] == 1.0
    assert per["2"]["speedup_wall"] == pytest.approx(
        per["1"]["median_wall_s"] / per["2"]["median_wall_s"])
    assert data["inprocess"]["solved"] == 2
    assert len(data["load_before"]) == 3
    assert (tmp_path / "p.png").read_bytes()[:8] == PNG_MAGIC
    assert "Parallel search (§7.1.1)" in res.stdout and "load average" in res.stdout


def test_plan_with_independent_trees_reports_the_winner(tmp_path: Path) -> None:
    outs = []
    for name in ("a", "b"):
        res = hcsp("plan", GATES_8, "--workers", "2", "--trees", "2", "--deterministic",
                   "--seed", "4", "--json", tmp_path / name)
        assert res.returncode == 0, res.stdout + res.stderr
        assert "trees       2 independent, tree " in res.stdout
        outs.append(json.loads((tmp_path / name).read_text()))
    a, b = outs
    par = a["parallel"]
    assert par["trees"] == 2 and par["winner"] in (0, 1) and par["tree_seeds"][0] == 4
    assert par["tree_solved"][par["winner"]] and a["solved"]
    assert a["iterations"] == par["tree_iterations"][par["winner"]]
    assert [s["node"] for s in a["solution"]] == [s["node"] for s in b["solution"]]
    assert (par["winner"], a["nodes"]) == (b["parallel"]["winner"], b["nodes"])


def test_bench_parallel_with_independent_trees(tmp_path: Path) -> None:
    res = hcsp("bench", "parallel", "--scene", GATES_8, "--workers", "1,2", "--backends",
               "local", "--trials", "2", "--seed", "1", "--trees", "--no-inprocess", "-q",
               "--json", tmp_path / "t.json", cwd=tmp_path)
    assert res.returncode == 0, res.stdout + res.stderr
    data = json.loads((tmp_path / "t.json").read_text())
    assert data["trees"] is True
    per = data["backends"]["local"]
    assert per["2"]["solved"] == 2 and per["2"]["speedup_wall"] > 0
    assert all(w in (0, 1) for w in per["2"]["trials"]["winner"])
    assert "winner" not in per["1"]["trials"]  # one worker: one ordinary tree
    assert "one independent tree per worker" in res.stdout
    _one_line_error(hcsp("bench", "parallel", "--trees", "--pipeline", cwd=tmp_path),
                    "--trees runs one expansion per tree")


def test_bench_parallel_bad_flags(tmp_path: Path) -> None:
    _one_line_error(hcsp("bench", "parallel", "--backends", "mpi", cwd=tmp_path),
                    "--backends: any of local, ray")
    _one_line_error(hcsp("bench", "parallel", "--scene", "nope.yaml", cwd=tmp_path),
                    "--scene nope.yaml: no such file")
    _one_line_error(hcsp("bench", "parallel", "--idle-spin", "-0.5", cwd=tmp_path),
                    "--idle-spin must be a number of seconds >= 0")
