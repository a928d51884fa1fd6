"""``hcsp bench gates`` and ``hcsp bench mcts-scaling`` through the real CLI."""

from __future__ import annotations

import itertools
import json
import statistics
from pathlib import Path

import pytest

from hcsp.domains.gates import DEFAULT_C
from tests.cli_runner import run_hcsp as hcsp

PNG_MAGIC = b"\x89PNG\r\n\x1a\n"
STRATEGY_KEYS = {
    "mean_iterations",
    "std_iterations",
    "median_iterations",
    "solved",
    "iterations_per_second",
    "success_by_budget",
    "iterations",
}




def gates(tmp: Path, name: str, *extra: str) -> dict:
    out = tmp / f"{name}.json"
    res = hcsp("bench", "gates", "--worlds", "20", "--budget", "500", "-q",
               "--json", str(out), *extra, cwd=tmp)
    assert res.returncode == 0, res.stderr
    return json.loads(out.read_text())


@pytest.fixture(scope="module")
def runs(tmp_path_factory: pytest.TempPathFactory) -> tuple[dict, dict, Path]:
    tmp = tmp_path_factory.mktemp("gates")
    one = gates(tmp, "w1", "--workers", "1", "--plot", str(tmp / "fig.png"))
    two = gates(tmp, "w2", "--workers", "2")
    return one, two, tmp / "fig.png"


def test_json_shape(runs) -> None:
    data, _, _ = runs
    assert set(data) == {"domain", "walls", "worlds", "seed", "budget", "c", "strategies",
                         "z_test", "ratio", "thesis"}
    assert (data["domain"], data["walls"], data["worlds"], data["seed"], data["budget"]) == (
        "gates", 3, 20, 0, 500)
    assert data["c"] == pytest.approx(DEFAULT_C)
    assert list(data["strategies"]) == ["mcts", "normalized"]
    for s in data["strategies"].values():
        assert set(s) == STRATEGY_KEYS
        assert len(s["iterations"]) == 20
        assert all(1 <= i <= 501 for i in s["iterations"])
        assert 0.0 <= s["solved"] <= 1.0
        assert s["iterations_per_second"] > 0
    z = data["z_test"]
    assert set(z) == {"z", "p", "a", "b"} and (z["a"], z["b"]) == ("mcts", "normalized")
    assert 0.0 <= z["p"] <= 1.0
    means = {k: v["mean_iterations"] for k, v in data["strategies"].items()}
    assert data["ratio"] == pytest.approx(means["normalized"] / means["mcts"])
    thesis = data["thesis"]
    assert thesis["worlds"] == 1000
    assert thesis["strategies"]["mcts"] == {"mean_iterations": 59.4, "std_iterations": 52.6}


def test_success_by_budget_is_monotone_and_ends_at_solved(runs) -> None:
    data, _, _ = runs
    for s in data["strategies"].values():
        curve = s["success_by_budget"]
        budgets = [b for b, _ in curve]
        rates = [r for _, r in curve]
        assert budgets == sorted(set(budgets)) and budgets[-1] == 500
        assert all(a <= b for a, b in itertools.pairwise(rates))
        assert rates[-1] == pytest.approx(s["solved"])
        solved = sum(i <= 500 for i in s["iterations"]) / len(s["iterations"])
        assert s["solved"] == pytest.approx(solved)


def test_statistics_match_the_per_world_list(runs) -> None:
    data, _, _ = runs
    for s in data["strategies"].values():
        its = s["iterations"]
        assert s["mean_iterations"] == pytest.approx(statistics.mean(its))
        assert s["std_iterations"] == pytest.approx(statistics.stdev(its))
        assert s["median_iterations"] == pytest.approx(statistics.median(its))


def test_results_do_not_depend_on_workers(runs) -> None:
    one, two, _ = runs
    for data in (one, two):
        for s in data["strategies"].values():
            s.pop("iterations_per_second")  # wall-clock, the only thing allowed to differ
    assert one == two


def test_png_written(runs) -> None:
    _, _, png = runs
    assert png.read_bytes()[:8] == PNG_MAGIC


def test_unsolved_trials_count_as_budget_plus_one(tmp_path: Path) -> None:
    # 2 walls need at least 2 iterations: with a budget of 1 nothing can be solved.
    data = gates(tmp_path, "tiny", "--walls", "2", "--budget", "1", "--workers", "1",
                 "--strategies", "mcts,random")
    for s in data["strategies"].values():
        assert s["iterations"] == [2] * 20
        assert s["mean_iterations"] == 2 and s["std_iterations"] == 0
        assert s["solved"] == 0.0
        assert s["success_by_budget"] == [[1, 0.0]]
    assert data["z_test"]["z"] == 0.0 and data["z_test"]["p"] == 1.0
    assert data["thesis"] == {}  # the thesis reports only 3 and 8 walls


def test_mcts_scaling_json(tmp_path: Path) -> None:
    out, png = tmp_path / "scaling.json", tmp_path / "scaling.png"
    res = hcsp("bench", "mcts-scaling", "--sizes", "200,400", "--iterations", "20", "-q",
               "--json", str(out), "--plot", str(png), cwd=tmp_path)
    assert res.returncode == 0, res.stderr
    data = json.loads(out.read_text())
    assert data["sizes"] == [200, 400]
    assert len(data["us_per_iteration"]) == 2 and all(u > 0 for u in data["us_per_iteration"])
    assert data["ratio_largest_to_smallest"] == pytest.approx(
        data["us_per_iteration"][1] / data["us_per_iteration"][0])
    assert png.read_bytes()[:8] == PNG_MAGIC


@pytest.mark.parametrize(
    ("args", "needle"),
    [
        (["gates", "--strategies", "mcts,nope"], "unknown strategy 'nope'"),
        (["gates", "--walls", "0"], "--walls"),
        (["gates", "--walls", "three"], "--walls"),
        (["mcts-scaling", "--sizes", "0,100"], "--sizes"),
    ],
)
def test_bad_flags_exit_2_with_one_line(tmp_path: Path, args: list[str], needle: str) -> None:
    res = hcsp("bench", *args, cwd=tmp_path)
    assert res.returncode == 2
    lines = res.stderr.strip().splitlines()
    assert len(lines) == 1, res.stderr
    assert needle in lines[0] and "Traceback" not in res.stderr
