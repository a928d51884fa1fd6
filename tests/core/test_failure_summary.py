"""The failure summary against the tree it summarizes (real planner runs)."""

from __future__ import annotations

from collections import Counter

import pytest

from hcsp.core.failure_summary import FailureSummary, failure_summary, reason_pattern
from tests.cli_runner import REPO


def test_reason_patterns_drop_measurements_and_keep_names() -> None:
    a = "IK solutions in 8 restarts all invalid, e.g. panda_link3 collides with table_2 " \
        "(penetration 78.5 mm)"
    b = "IK solutions in 4 restarts all invalid, e.g. panda_link3 collides with table_2 " \
        "(penetration 1.25 mm)"
    c = a.replace("table_2", "glass_1")
    assert reason_pattern(a) == reason_pattern(b) != reason_pattern(c)
    assert "panda_link3" in reason_pattern(a) and "table_2" in reason_pattern(a)
    assert reason_pattern("p=0.8487 hits wall 1") == "p=# hits wall #"
    assert reason_pattern("collision after 0.060 m of 0.080 m (75 %)") == \
        "collision after # m of # m (# %)"


@pytest.fixture(scope="module", params=["gates_3", "table_clearing"])
def planned(request):
    from hcsp.scene import load_scene

    scene = load_scene(REPO / "scenes" / f"{request.param}.yaml")
    planner = scene.planner(strategy="mcts", seed=0)
    planner.run(budget=150, until_solved=False)
    return planner


def test_counts_and_groups_match_the_tree(planned) -> None:
    tree = planned.tree
    mu = planned.policy.value_arrays()[0]
    summary = failure_summary(tree, mu)
    attempts = Counter(n.action_path for n in tree.nodes if n.parent is not None)
    failed = Counter(n.action_path for n in tree.nodes if n.failed)
    assert {a.action_path: a.attempts for a in summary.actions} == attempts
    assert {a.action_path: a.failures for a in summary.actions} == \
        {p: failed.get(p, 0) for p in attempts}
    assert summary.failures == sum(failed.values()) > 0
    seen = []
    for action in summary.actions:
        assert sum(g.count for g in action.reasons) == action.failures
        for group in action.reasons:
            for node_id in group.node_ids:
                node = tree[node_id]
                assert node.failed and node.action_path == action.action_path
                assert reason_pattern(node.reason) == group.pattern
            seen += group.node_ids
        assert action.planning_time_s == pytest.approx(
            sum(tree[i].planning_time_s for i in action.node_ids))
        assert action.estimate is not None and 0.0 <= action.estimate <= 1.0
    assert sorted(seen) == sorted(n.id for n in tree.nodes if n.failed)
    # most failures first
    assert [a.failures for a in summary.actions] == sorted(
        (a.failures for a in summary.actions), reverse=True)


def test_json_round_trip_keeps_what_the_text_shows(planned) -> None:
    summary = failure_summary(planned.tree, planned.policy.value_arrays()[0])
    again = FailureSummary.from_json(summary.to_json())
    assert again.lines() == summary.lines()
    assert again.markdown() == summary.markdown()


def test_a_policy_without_values_gives_no_estimate(planned) -> None:
    summary = failure_summary(planned.tree)
    assert all(a.estimate is None for a in summary.actions)
    assert "est —" in "\n".join(summary.lines())
