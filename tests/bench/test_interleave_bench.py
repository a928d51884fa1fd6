"""``hcsp bench interleave``: the library run, the CLI run and its JSON, bad flags.

Two trials with bench seed 1 (planner seeds of trials 0 and 1 solve
glasses_to_bin in 43 and 26 iterations). The library runs in-process with the
measured iteration times, the CLI on two workers with a modelled 0.5 s per
iteration: what depends only on the trees (iterations, solutions, the
conservative policy's times) must agree.
"""

from __future__ import annotations

import json
import math
import statistics
from pathlib import Path

import pytest

from hcsp.bench.gates import planner_seed
from hcsp.bench.interleave import (
    THESIS_INTERLEAVE,
    InterleaveConfig,
    b_observed,
    parse_b,
    run_interleave,
)
from tests.cli_runner import run_hcsp as hcsp

PNG_MAGIC = b"\x89PNG\r\n\x1a\n"
TRIALS, SEED = 2, 1
STRATEGY_KEYS = {"b", "n", "mean", "std", "median", "min", "max", "samples", "traversals_after",
                 "on_solution_at_planning_end"}


@pytest.fixture(scope="module")
def lib() -> dict:
    return run_interleave(InterleaveConfig(trials=TRIALS, seed=SEED, workers=1))


@pytest.fixture(scope="module")
def cli(tmp_path_factory: pytest.TempPathFactory) -> tuple[dict, Path, str]:
    tmp = tmp_path_factory.mktemp("interleave")
    res = hcsp("bench", "interleave", "--trials", str(TRIALS), "--seed", str(SEED),
               "--b", "1,inf,dynamic", "--iteration-time", "0.5", "--workers", "2", "-q",
               "--json", tmp / "il.json", "--plot", tmp / "il.png", cwd=tmp)
    assert res.returncode == 0, res.stderr
    return json.loads((tmp / "il.json").read_text()), tmp / "il.png", res.stdout


@pytest.mark.slow
def test_json_shape(lib: dict, cli) -> None:
    data, _, _ = cli
    for d in (lib, data):
        assert list(d["strategies"]) == ["greedy", "conservative", "dynamic"]
        s = d["strategies"]
        assert (s["greedy"]["b"], s["conservative"]["b"], s["dynamic"]["b"]) == (1, "inf",
                                                                                  "dynamic")
        for name, entry in s.items():
            extra = {"b_observed"} if name == "dynamic" else set()
            assert set(entry) == STRATEGY_KEYS | extra
            assert len(entry["samples"]) == entry["n"] == TRIALS - d["unsolved"]
        assert set(s["dynamic"]["b_observed"]) >= {"min", "max", "mode"}
        assert d["thesis"] == THESIS_INTERLEAVE
        assert [t["seed"] for t in d["trials_detail"]] == [planner_seed(SEED, i)
                                                           for i in range(TRIALS)]
        json.dumps(d, allow_nan=False)
    assert lib["iteration_time"].startswith("measured") and lib["iteration_time_s"] is None
    assert data["iteration_time"] == "modelled: 0.5 s per iteration"
    assert (data["workers"], lib["workers"]) == (2, 1)


@pytest.mark.slow
def test_statistics_match_the_samples(lib: dict) -> None:
    assert lib["unsolved"] == 0
    for name, s in lib["strategies"].items():
        v = s["samples"]
        per_trial = [t["policies"][name]["execution_after_s"] for t in lib["trials_detail"]]
        assert v == per_trial
        assert s["mean"] == pytest.approx(statistics.mean(v))
        assert s["std"] == pytest.approx(statistics.stdev(v))
        assert s["median"] == pytest.approx(statistics.median(v))
        assert (s["min"], s["max"]) == (min(v), max(v))
    # conservative executes the whole solution after planning
    assert lib["strategies"]["conservative"]["samples"] == pytest.approx(
        [t["solution_s"] for t in lib["trials_detail"]])
    pair = lib["paired"]["greedy vs conservative"]
    diffs = [a - b for a, b in zip(lib["strategies"]["greedy"]["samples"],
                                   lib["strategies"]["conservative"]["samples"], strict=True)]
    assert pair["mean_difference_s"] == pytest.approx(statistics.mean(diffs))
    assert pair["faster"] + pair["equal"] + pair["slower"] == TRIALS


@pytest.mark.slow
def test_the_trees_do_not_depend_on_workers_or_iteration_time(lib: dict, cli) -> None:
    data, _, _ = cli
    for a, b in zip(lib["trials_detail"], data["trials_detail"], strict=True):
        for key in ("index", "seed", "solved", "iterations", "nodes", "failed_edges",
                    "solution_edges", "solution_s"):
            assert a[key] == b[key], key
        assert a["policies"]["conservative"]["execution_after_s"] == pytest.approx(
            b["policies"]["conservative"]["execution_after_s"])
    # 0.5 s per iteration: planning ends at 0.5 x iterations on every policy's clock
    for t in data["trials_detail"]:
        for p in t["policies"].values():
            assert p["clock_at_planning_end_s"] == pytest.approx(0.5 * t["iterations"])


@pytest.mark.slow
def test_dynamic_b_is_the_average_branching_of_the_tree(lib: dict) -> None:
    obs = lib["strategies"]["dynamic"]["b_observed"]
    used = [v for t in lib["trials_detail"] for v in t["policies"]["dynamic"]["b_used"]]
    assert used and all(v >= 1.0 for v in used)
    assert obs["min"] == pytest.approx(min(used), abs=1e-3)
    assert obs["decisions"] == len(used)
    assert all(not t["policies"]["greedy"]["b_used"] for t in lib["trials_detail"])


def test_b_observed_mode_is_of_values_rounded_to_a_tenth() -> None:
    obs = b_observed([1.0, 1.08, 1.12, 1.14, 1.26, 1.0])
    assert (obs["min"], obs["max"], obs["mode"]) == (1.0, 1.26, 1.1)
    assert obs["counts"] == {"1.0": 2, "1.1": 3, "1.3": 1}
    assert b_observed([])["mode"] is None


def test_parse_b() -> None:
    assert parse_b("1, inf,dynamic,1.10") == ("1", "inf", "dynamic", "1.1")
    assert parse_b("infinity,2") == ("inf", "2")
    for bad, needle in (("0.5", "must be >= 1"), ("x", "expected 1, inf, dynamic"),
                        ("1,1.0", "twice"), ("nan", "must be >= 1")):
        with pytest.raises(ValueError, match=needle):
            parse_b(bad)


@pytest.mark.slow
def test_cli_prints_the_table_and_writes_a_png(cli) -> None:
    data, png, stdout = cli
    assert png.read_bytes()[:8] == PNG_MAGIC
    assert "Interleaved planning and execution" in stdout and "greedy vs dynamic" in stdout
    assert "modelled: 0.5 s per iteration" in " ".join(stdout.split())
    assert math.isfinite(data["strategies"]["dynamic"]["mean"])


@pytest.mark.parametrize(
    ("args", "needle"),
    [
        (["--b", "1,foo"], "--b: expected 1, inf, dynamic or a number >= 1, got 'foo'"),
        (["--b", "0.5"], "--b: a branching factor must be >= 1"),
        (["--b", "inf,inf"], "--b lists inf twice"),
        (["--trials", "0"], "--trials must be >= 1"),
        (["--iteration-time", "0"], "--iteration-time must be a finite number > 0"),
        (["--iteration-time", "-1"], "--iteration-time must be a finite number > 0"),
        (["--strategy", "nope"], "unknown strategy 'nope'"),
        (["--workers", "0"], "--workers must be >= 1"),
        (["--scene", "missing.yaml"], "no such file missing.yaml"),
        (["--json", "no/such/dir/x.json"], "directory no/such/dir does not exist"),
        (["--plot", "fig.jpg"], "expected a .png file name"),
    ],
)
def test_bad_flags_exit_2_with_one_line(tmp_path: Path, args: list[str], needle: str) -> None:
    res = hcsp("bench", "interleave", *args, cwd=tmp_path)
    assert res.returncode == 2
    lines = res.stderr.strip().splitlines()
    assert len(lines) == 1, res.stderr
    assert needle in lines[0] and "Traceback" not in res.stderr
