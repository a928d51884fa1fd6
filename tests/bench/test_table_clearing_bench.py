"""``hcsp bench table-clearing``: the CLI run (JSON, PNG, table), the per-trial columns, bad flags.

One trial of the 0-blocking layout (planner seed ``planner_seed(0, 0)``,
solved in 13 iterations without moving a glass) keeps it short; the library
call must grow the same trees as the CLI.
"""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from hcsp.bench.gates import planner_seed
from hcsp.bench.table_clearing import TableClearingConfig, run_table_clearing
from tests.cli_runner import run_hcsp as hcsp

PNG_MAGIC = b"\x89PNG\r\n\x1a\n"


@pytest.fixture(scope="module")
def cli(tmp_path_factory: pytest.TempPathFactory) -> tuple[dict, Path, str]:
    tmp = tmp_path_factory.mktemp("table_clearing")
    res = hcsp("bench", "table-clearing", "--trials", "1", "--variants", "0", "--workers", "1",
               "-q", "--json", tmp / "tc.json", "--plot", tmp / "tc.png", cwd=tmp)
    assert res.returncode == 0, res.stdout + res.stderr
    return json.loads((tmp / "tc.json").read_text()), tmp / "tc.png", res.stdout


def test_json_figures_and_columns(cli) -> None:
    data, _, _ = cli
    assert data["domain"] == "table_clearing"
    assert (data["trials"], data["variants"].keys(), data["seed"]) == (1, {"0"}, 0)
    v = data["variants"]["0"]
    assert v["scene"] == "scenes/table_clearing_blocked_0.yaml"
    t = v["trials"]
    assert t["seed"] == [planner_seed(0, 0)]
    assert t["solved"] == [True] and v["solved"] == 1 and v["n"] == 1
    assert 1 <= t["iterations"][0] <= 3000 and t["nodes"][0] == t["iterations"][0] + 1
    assert t["slides"] == [1]  # the plate slides exactly once in every solution
    assert t["blocking_moves"] == [0]  # nothing stands in its way in this layout
    assert t["moves"] == [len(t["moved"][0])]
    assert v["planning_time_s"]["median"] == pytest.approx(t["planning_time_s"][0])
    json.dumps(data, allow_nan=False)


def test_png_and_table(cli) -> None:
    _, png, stdout = cli
    assert png.read_bytes()[:8] == PNG_MAGIC
    assert "0 blocking" in stdout and "1/1" in stdout


def test_library_run_grows_the_same_trees_as_the_cli(cli) -> None:
    data = run_table_clearing(TableClearingConfig(trials=1, variants=(0,), workers=1))
    lib, cmd = data["variants"]["0"]["trials"], cli[0]["variants"]["0"]["trials"]
    for col in ("seed", "solved", "iterations", "nodes", "failed_edges", "moved", "stopped_by"):
        assert lib[col] == cmd[col], col


@pytest.mark.parametrize("flags,message", [
    (["--trials", "0"], "--trials must be >= 1"),
    (["--variants", "3"], "--variants: unknown layout 3"),
    (["--variants", "1,1"], "--variants needs distinct layouts"),
    (["--time-limit", "0"], "--time-limit must be > 0"),
    (["--strategy", "nope"], "nope"),
])
def test_bad_flags_are_one_line(flags: list[str], message: str) -> None:
    res = hcsp("bench", "table-clearing", *flags, "-q")
    assert res.returncode == 2
    assert message in res.stderr
    assert "Traceback" not in res.stderr and len(res.stderr.strip().splitlines()) == 1
