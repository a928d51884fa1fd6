"""``hcsp plan --json`` carries the failure summary, ``hcsp replay`` prints it, and both
agree with the tree (counted node by node from the recording)."""

from __future__ import annotations

import json
from collections import Counter
from pathlib import Path

import pytest

from tests.cli_runner import REPO, run_hcsp

pytestmark = pytest.mark.slow


def test_plan_json_and_replay_give_the_trees_failures(tmp_path: Path) -> None:
    from hcsp.record import load_run

    out, rrd = tmp_path / "plan.json", tmp_path / "run.rrd"
    proc = run_hcsp("plan", REPO / "scenes" / "table_clearing.yaml", "--seed", "0",
                    "--json", out, "--record", rrd)
    assert proc.returncode == 0, proc.stderr
    summary = json.loads(out.read_text())["failure_summary"]
    tree = load_run(rrd).tree_at()
    attempts = Counter(tuple(n.action_path) for n in tree.nodes if n.parent is not None)
    failed = Counter(tuple(n.action_path) for n in tree.nodes if n.failed)
    assert failed, "the seed-0 table clearing run has failures to summarize"
    assert {tuple(a["action_path"]): a["attempts"] for a in summary} == attempts
    assert {tuple(a["action_path"]): a["failures"] for a in summary} == \
        {p: failed.get(p, 0) for p in attempts}
    for action in summary:  # every failed node in one group, with its own reason
        ids = [i for g in action["reasons"] for i in g["node_ids"]]
        assert sorted(ids) == sorted(n.id for n in tree.nodes
                                     if n.failed and tuple(n.action_path) ==
                                     tuple(action["action_path"]))
        for group in action["reasons"]:
            assert tree[group["node_ids"][0]].reason == group["example"]
    text = [ln for ln in proc.stdout.splitlines()]
    assert any(ln.startswith(f"failures    {sum(failed.values())} of ") for ln in text)

    replay = run_hcsp("replay", rrd)
    assert replay.returncode == 0, replay.stderr
    lines = replay.stdout.splitlines()
    for path, count in failed.items():
        row = next(ln for ln in lines if ln.strip().startswith("/".join(path) + " "))
        assert f"{attempts[path]} tried" in row and f"{count} failed" in row
    # the recorded μ gives the live run's estimates (float32 in the file)
    replay_json = tmp_path / "replay.json"
    assert run_hcsp("replay", rrd, "--json", replay_json).returncode == 0
    recorded = {tuple(a["action_path"]): a["estimate"]
                for a in json.loads(replay_json.read_text())["failure_summary"]}
    for action in summary:
        assert recorded[tuple(action["action_path"])] == pytest.approx(action["estimate"],
                                                                       abs=1e-5)
    # and the recording holds it as a table, at its last iteration
    import rerun.chunk as rrc

    from hcsp.core.failure_summary import FailureSummary

    tables = [chunk.to_record_batch().column("TextDocument:text").to_pylist()[0][0]
              for chunk in rrc.RrdReader(rrd).stream()
              if chunk.entity_path.lstrip("/") == "run/failure_summary"]
    assert tables == [FailureSummary.from_json(summary).markdown()]
