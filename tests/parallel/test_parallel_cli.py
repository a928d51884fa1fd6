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


def test_plan_with_workers_in_dispatch_order_is_reproducible(tmp_path: Path) -> None:
    """The same tree twice with --parallel tree-ordered; gates default to the tree
    schedule."""
    outs = []
    for name in ("a", "b"):
        res = hcsp("plan", GATES_8, "--workers", "2", "--parallel", "tree-ordered", "--seed", "4",
                   "--json", tmp_path / name)
        assert res.returncode == 0, res.stdout + res.stderr
        assert "parallel    local, 2 workers, schedule tree-ordered, 2 in flight" in res.stdout
        outs.append(json.loads((tmp_path / name).read_text()))
    a, b = outs
    assert a["parallel"]["backend"] == "local" and a["parallel"]["mode"] == "tree-ordered"
    assert a["solved"] and a["parallel"]["lost"] == 0
    assert [s["node"] for s in a["solution"]] == [s["node"] for s in b["solution"]]
    assert (a["nodes"], a["failed"]) == (b["nodes"], b["failed"])
    default = hcsp("plan", GATES_8, "--workers", "2", "--seed", "4", cwd=tmp_path)
    assert default.returncode == 0 and "schedule tree, 2 in flight" in default.stdout


@pytest.mark.parametrize("args,words", [
    pytest.param(["--ray", "127.0.0.1:1"], "--ray 127.0.0.1:1: no Ray cluster reachable there",
                 marks=pytest.mark.ray),
    pytest.param(["--ray", "nowhere"], "expected HOST:PORT, ray://HOST:PORT or auto",
                 marks=pytest.mark.ray),
    (["--in-flight", "2"], "--in-flight needs --workers or --ray"),
    (["--parallel", "tree"], "--parallel needs --workers or --ray"),
    (["--workers", "2", "--parallel", "pipeline"], "argument --parallel: invalid choice"),
    (["--workers", "0"], "must be >= 1, got 0"),
    (["--workers", "2", "--record", "x.rrd"], "--record cannot be combined with --workers"),
    (["--workers", "2", "--in-flight", "0"], "must be >= 1, got 0"),
    (["--workers", "2", "--parallel", "tree-ordered", "--speculate-after", "0.1"],
     "--speculate-after belongs to the shortening schedule"),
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
    assert set(data["backends"]) == {"local"} and data["mode"] == "tree"  # cheap edges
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


def test_bench_parallel_bad_flags(tmp_path: Path) -> None:
    _one_line_error(hcsp("bench", "parallel", "--backends", "mpi", cwd=tmp_path),
                    "--backends: any of local, ray")
    _one_line_error(hcsp("bench", "parallel", "--scene", "nope.yaml", cwd=tmp_path),
                    "--scene nope.yaml: no such file")
    _one_line_error(hcsp("bench", "parallel", "--parallel", "trees", cwd=tmp_path),
                    "argument --parallel: invalid choice")
    _one_line_error(hcsp("bench", "parallel", "--parallel", "shortening", "--in-flight", "3",
                         cwd=tmp_path), "the shortening schedule keeps one iteration in flight")
