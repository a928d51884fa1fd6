"""``hcsp bench pick-place``: the library run, the CLI run, determinism, bad flags.

Budget 30 on trials 0 and 1: MCTS solves both (in 9 and 20 iterations on
this scene), the normalized strategy neither, so the unsolved = budget + 1
convention is exercised too.
"""

from __future__ import annotations

import itertools
import json
import math
import statistics
from pathlib import Path

import pytest

from hcsp.bench.gates import planner_seed
from hcsp.bench.pick_place import THESIS_PICK_PLACE, PickPlaceConfig, run_pick_place
from tests.cli_runner import run_hcsp as hcsp

PNG_MAGIC = b"\x89PNG\r\n\x1a\n"
BUDGET = 30
TRIALS = 2
TRIAL_COLUMNS = {"index", "seed", "solved", "iterations", "steps", "stopped_by",
                 "planning_time_s", "nodes", "failed_edges", "checks", "check_seconds",
                 "motion_calls", "motion_seconds", "ik_calls", "ik_seconds"}
DETERMINISTIC = ("index", "seed", "solved", "iterations", "steps", "stopped_by", "nodes",
                 "failed_edges", "motion_calls", "ik_calls")


@pytest.fixture(scope="module")
def lib() -> dict:
    config = PickPlaceConfig(trials=TRIALS, budget=BUDGET, workers=1, collision_configs=200,
                             collision_repeats=2, batch_trials=2)
    return run_pick_place(config)


@pytest.fixture(scope="module")
def cli(tmp_path_factory: pytest.TempPathFactory) -> tuple[dict, Path, str]:
    tmp = tmp_path_factory.mktemp("pick_place")
    res = hcsp("bench", "pick-place", "--trials", str(TRIALS), "--budget", str(BUDGET),
               "--workers", "2", "--rate-configs", "200", "--rate-repeats", "1", "-q",
               "--out", str(tmp), cwd=tmp)
    assert res.returncode == 0, res.stderr
    return json.loads((tmp / "pick_place.json").read_text()), tmp / "pick_place.png", res.stdout


@pytest.mark.slow
def test_json_shape(lib: dict) -> None:
    assert lib["domain"] == "pick_and_place"
    assert lib["scene"] == "scenes/pick_and_place.yaml"
    assert (lib["trials"], lib["budget"], lib["seed"], lib["workers"]) == (TRIALS, BUDGET, 0, 1)
    assert lib["time_limit_s"] == 60.0
    assert list(lib["strategies"]) == ["mcts", "normalized"]
    for s in lib["strategies"].values():
        assert set(s["trials"]) == TRIAL_COLUMNS
        assert all(len(col) == TRIALS for col in s["trials"].values())
        assert s["trials"]["index"] == list(range(TRIALS))
    assert lib["thesis"] == THESIS_PICK_PLACE
    assert lib["thesis"]["strategies"]["mcts"] == {"mean_iterations": 260.5,
                                                   "std_iterations": 178.5}
    json.dumps(lib, allow_nan=False)  # plain, finite data


@pytest.mark.slow
def test_same_seeds_for_every_strategy(lib: dict) -> None:
    expected = [planner_seed(0, i) for i in range(TRIALS)]
    for s in lib["strategies"].values():
        assert s["trials"]["seed"] == expected


@pytest.mark.slow
def test_outcomes_and_unsolved_as_budget_plus_one(lib: dict) -> None:
    mcts, norm = lib["strategies"]["mcts"], lib["strategies"]["normalized"]
    assert mcts["trials"]["solved"] == [True, True]
    assert all(1 <= i <= BUDGET for i in mcts["iterations"])
    assert mcts["iterations"] == mcts["trials"]["steps"]
    assert norm["trials"]["solved"] == [False, False]
    assert norm["iterations"] == [BUDGET + 1] * TRIALS
    assert norm["trials"]["steps"] == [BUDGET] * TRIALS
    assert norm["trials"]["stopped_by"] == ["budget"] * TRIALS
    assert (mcts["solved"], norm["solved"]) == (TRIALS, 0)
    assert norm["success_by_budget"][-1] == [BUDGET, 0.0]


@pytest.mark.slow
def test_statistics_match_the_per_trial_columns(lib: dict) -> None:
    for s in lib["strategies"].values():
        t, its = s["trials"], s["iterations"]
        assert its == t["iterations"]
        assert s["mean_iterations"] == pytest.approx(statistics.mean(its))
        assert s["std_iterations"] == pytest.approx(statistics.stdev(its))
        assert s["median_iterations"] == pytest.approx(statistics.median(its))
        assert s["solved_fraction"] == pytest.approx(sum(t["solved"]) / TRIALS)
        curve = s["success_by_budget"]
        assert [b for b, _ in curve] == sorted({b for b, _ in curve})
        assert all(a <= b for (_, a), (_, b) in itertools.pairwise(curve))
        assert curve[-1] == [BUDGET, pytest.approx(s["solved_fraction"])]
        dist = s["planning_time_s"]
        assert dist["min"] == min(t["planning_time_s"]) and dist["max"] == max(t["planning_time_s"])
        assert dist["min"] <= dist["median"] <= dist["p90"] <= dist["max"]
        assert dist["mean"] == pytest.approx(statistics.mean(t["planning_time_s"]))
        assert s["checks_per_second"] == pytest.approx(sum(t["checks"]) / sum(t["check_seconds"]))
        planning = sum(t["planning_time_s"])
        assert s["ompl_share"] == pytest.approx(sum(t["motion_seconds"]) / planning)
        assert s["ik_share"] == pytest.approx(sum(t["ik_seconds"]) / planning)
        # Backend time is a part of planning time, and planning does query the world.
        assert 0.0 < s["ompl_share"] <= 1.0 and 0.0 < s["ik_share"] < 1.0
        assert 0.0 < s["check_share"] <= 1.0
        assert all(n > 0 for n in t["checks"]) and all(n > 0 for n in t["motion_calls"])
        assert all(n == st + 1 for n, st in zip(t["nodes"], t["steps"], strict=True))
        assert all(0 <= f <= st for f, st in zip(t["failed_edges"], t["steps"], strict=True))


@pytest.mark.slow
def test_z_test(lib: dict) -> None:
    z = lib["z_test"]
    assert (z["a"], z["b"]) == ("mcts", "normalized")
    assert z["z"] < 0 and 0.0 <= z["p"] < 1.0  # MCTS needed fewer iterations here
    means = {k: v["mean_iterations"] for k, v in lib["strategies"].items()}
    assert lib["ratio"] == pytest.approx(means["normalized"] / means["mcts"])


@pytest.mark.slow
def test_collision_rates(lib: dict) -> None:
    r = lib["collision_rate"]
    assert (r["configs"], r["repeats"]) == (200, 2)
    assert "best" in r["statistic"] and "noisy" in r["statistic"]
    assert 0.0 < r["colliding_fraction"] < 1.0
    for key in ("raw", "raw_batched", "checked", "group_checker"):
        assert len(r["runs"][key]) == 2
        assert r[f"{key}_per_s"] == max(r["runs"][key]) > 0
    assert r["checked_vs_raw"] == pytest.approx(r["checked_per_s"] / r["raw_per_s"])
    assert r["group_checker_vs_raw_batched"] == pytest.approx(
        r["group_checker_per_s"] / r["raw_batched_per_s"])
    for key in ("batched", "broad_phase"):  # the broad phase's paths, same configurations
        assert r[f"{key}_per_s"] == max(r["runs"][key]) > 0
    assert 0.0 < r["broad_phase_free"] <= 1.0 - r["colliding_fraction"]


@pytest.mark.slow
def test_batch_checks_on_and_off_grow_the_same_trees(lib: dict) -> None:
    b = lib["batch_checks"]
    assert (b["trials"], b["strategy"], b["same_tree"]) == (2, "mcts", 2)
    on, off = b["arms"]["on"], b["arms"]["off"]
    assert on["trials"]["iterations"] == off["trials"]["iterations"]
    assert on["filter_free"] > 0 and off["filter_configs"] == 0
    assert on["pybullet_checks"] < off["pybullet_checks"]  # the broad phase answered some
    assert on["configs_per_s"] > 0 and off["configs_per_s"] > 0


@pytest.mark.slow
def test_results_do_not_depend_on_workers_or_the_run(lib: dict, cli) -> None:
    data, _, _ = cli
    assert data["workers"] == 2
    for name in ("mcts", "normalized"):
        a, b = lib["strategies"][name], data["strategies"][name]
        for col in DETERMINISTIC:
            assert a["trials"][col] == b["trials"][col], (name, col)
        for key in ("mean_iterations", "std_iterations", "median_iterations",
                    "success_by_budget", "solved"):
            assert a[key] == b[key], (name, key)
    assert lib["z_test"] == data["z_test"]


@pytest.mark.slow
def test_cli_writes_png_and_prints_tables(cli) -> None:
    data, png, stdout = cli
    assert png.read_bytes()[:8] == PNG_MAGIC
    assert data["collision_rate"]["repeats"] == 1
    assert "Pick and place: 2 trials" in stdout and "Collision queries" in stdout
    assert "z-test mcts vs normalized" in stdout and "wrote" in stdout


@pytest.mark.parametrize(
    ("args", "needle"),
    [
        (["--trials", "0"], "--trials must be >= 1"),
        (["--trials", "two"], "--trials"),
        (["--strategies", "mcts,nope"], "unknown strategy 'nope'"),
        (["--strategies", "mcts,mcts"], "twice"),
        (["--workers", "0"], "--workers must be >= 1"),
        (["--time-limit", "0"], "--time-limit must be > 0"),
        (["--batch-trials", "-1"], "--batch-trials must be >= 0"),
        (["--batch-size", "0"], "--batch-size must be >= 1"),
        (["--scene", "missing.yaml"], "no such file missing.yaml"),
        (["--out", "no/such/dir"], "not a directory"),
    ],
)
def test_bad_flags_exit_2_with_one_line(tmp_path: Path, args: list[str], needle: str) -> None:
    res = hcsp("bench", "pick-place", *args, cwd=tmp_path)
    assert res.returncode == 2
    lines = res.stderr.strip().splitlines()
    assert len(lines) == 1, res.stderr
    assert needle in lines[0] and "Traceback" not in res.stderr
    assert not (tmp_path / "pick_place.json").exists()


def test_thesis_p_is_not_what_its_numbers_give() -> None:
    # The note in THESIS_PICK_PLACE: §5.4's means and stds with N = 30 give p = 0.75.
    from hcsp.bench.stats import Summary, compare

    t = THESIS_PICK_PLACE["strategies"]
    a, b = (Summary(30, t[k]["mean_iterations"], t[k]["std_iterations"], 0.0, 1.0)
            for k in ("mcts", "normalized"))
    z, p = compare(a, b)
    assert math.isclose(z, 0.32, abs_tol=0.01) and math.isclose(p, 0.75, abs_tol=0.01)
