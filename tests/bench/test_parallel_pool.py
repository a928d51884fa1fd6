"""``hcsp bench parallel-pool``: the trials of runs with other seeds as one sample."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from hcsp.bench.parallel import ParallelConfig, run_parallel_bench
from hcsp.bench.parallel_pool import pool_parallel_runs
from hcsp.bench.stats import median_ratio_ci
from tests.cli_runner import REPO, run_hcsp

GATES_8 = str(REPO / "scenes" / "gates_8.yaml")

pytestmark = pytest.mark.slow


@pytest.fixture(scope="module")
def runs() -> list[dict]:
    return [run_parallel_bench(ParallelConfig(scene=GATES_8, backends=("local",), trials=3,
                                              seed=s))
            for s in (0, 1)]


def test_the_pool_is_every_trial_and_its_statistics(runs) -> None:
    pooled = pool_parallel_runs(runs, ["a.json", "b.json"])
    assert pooled["trials"] == 6 and pooled["seed"] == [0, 1] and pooled["mode"] == "tree"
    for n in ("1", "2"):
        walls = [w for r in runs for w in r["backends"]["local"][n]["trials"]["wall_s"]]
        s = pooled["backends"]["local"][n]
        assert s["trials"]["wall_s"] == walls and s["n"] == 6
        assert s["median_wall_s"] == pytest.approx(float(np.median(walls)))
        assert s["lost"] == sum(r["backends"]["local"][n]["lost"] for r in runs)
    one, two = (pooled["backends"]["local"][n]["trials"]["wall_s"] for n in ("1", "2"))
    s2 = pooled["backends"]["local"]["2"]
    assert s2["speedup_wall"] == pytest.approx(np.median(one) / np.median(two))
    assert s2["speedup_wall_ci95"] == list(median_ratio_ci(one, two))
    assert s2["speedup_wall_median_per_trial"] == pytest.approx(
        float(np.median(np.asarray(one) / np.asarray(two))))
    assert pooled["inprocess"]["n"] == 6


def test_runs_that_differ_or_repeat_a_seed_are_refused(runs) -> None:
    with pytest.raises(ValueError, match="seed occurs in two runs"):
        pool_parallel_runs([runs[0], runs[0]])
    other = dict(runs[1], strategy="normalized")
    with pytest.raises(ValueError, match=r"b.json: strategy is 'normalized', not 'mcts'"):
        pool_parallel_runs([runs[0], other], ["a.json", "b.json"])
    with pytest.raises(ValueError, match="at least two runs"):
        pool_parallel_runs(runs[:1])


def test_the_cli_pools_files_and_bad_files_are_one_line(runs, tmp_path: Path) -> None:
    files = []
    for i, run in enumerate(runs):
        files.append(tmp_path / f"r{i}.json")
        files[-1].write_text(json.dumps(run))
    res = run_hcsp("bench", "parallel-pool", *files, "--json", tmp_path / "p.json",
                   "--plot", tmp_path / "p.png", cwd=tmp_path)
    assert res.returncode == 0, res.stdout + res.stderr
    assert json.loads((tmp_path / "p.json").read_text())["trials"] == 6
    assert (tmp_path / "p.png").read_bytes()[:4] == b"\x89PNG"
    assert "Parallel search (§7.1.1)" in res.stdout
    (tmp_path / "bad.json").write_text("{")
    bad = run_hcsp("bench", "parallel-pool", files[0], tmp_path / "bad.json", cwd=tmp_path)
    assert bad.returncode == 2 and "bad.json: not a JSON file" in bad.stderr
    assert len(bad.stderr.strip().splitlines()) == 1
