"""§3.3.2 Automata: nodes are subactions; rules on the produced state route it on."""

from __future__ import annotations

import pytest

from hcsp.actions.automata import GOAL, START, AutomataAction, Transition
from hcsp.actions.general import Predicate
from hcsp.core.action import ExpansionContext, resolve_root
from hcsp.core.search import Planner
from hcsp.policies import make_policy
from tests.toy import FixedPolicy, Increment, at_least, deepest_expandable, start, x_of

ALWAYS = Predicate("always", lambda s: True)


def below(value: float, part: str = "x") -> Predicate:
    return Predicate(f"{part}<{value}", lambda s: s.scalar(part) < value)


def _two_way() -> AutomataAction:
    """Fig. 3.9 in small: where a configuration enters decides its path.

    x < 10 enters `small` (x += 1), otherwise `big` (x += 10); `small` loops until x >= 3,
    then hands over to `big`; `big` leaves for the goal once x >= 20.
    """
    return AutomataAction(
        "auto",
        {"small": Increment("small", by=1.0), "big": Increment("big", by=10.0)},
        [
            Transition(START, "small", below(10)),
            Transition(START, "big", at_least(10)),
            Transition("small", "small", below(3)),
            Transition("small", "big", at_least(3)),
            Transition("big", GOAL, at_least(20)),
            Transition("big", "big", below(20)),
        ],
    )


@pytest.mark.parametrize("x0, steps", [(0.0, ["small"] * 3 + ["big"] * 2),
                                       (12.0, ["big"]),
                                       (2.5, ["small", "big", "big"])])
def test_start_configurations_take_different_paths(x0: float, steps: list[str]) -> None:
    planner = Planner(_two_way(), start(x0), FixedPolicy(deepest_expandable))
    res = planner.run(budget=50)
    assert res.solved
    tree = planner.tree
    path = tree.solution()
    assert [tree[i].action_path[-1] for i in path[1:]] == steps
    assert all(tree[i].action_path[0] == "auto" for i in path[1:])
    assert x_of(tree[path[-1]].state) >= 20


def test_several_rules_that_hold_are_alternatives() -> None:
    auto = AutomataAction(
        "auto",
        {"a": Increment("a", by=1.0), "b": Increment("b", by=2.0)},
        [Transition(START, "a", ALWAYS), Transition(START, "b", ALWAYS),
         Transition("a", GOAL, ALWAYS), Transition("b", GOAL, ALWAYS)],
    )
    res = resolve_root(auto, start(), ExpansionContext(0, 0))
    assert [o.primitive.name for o in res.options] == ["a", "b"]
    assert [o.path for o in res.options] == [("auto", "a"), ("auto", "b")]
    planner = Planner(auto, start(), make_policy("mcts"), seed=3)
    assert planner.run(budget=20).solved


def test_no_rule_holding_is_a_dead_end_and_max_rounds_bounds_loops() -> None:
    stuck = AutomataAction(
        "auto", {"a": Increment("a")},
        [Transition(START, "a", ALWAYS), Transition("a", GOAL, at_least(100)),
         Transition("a", "a", below(2))],
    )
    planner = Planner(stuck, start(), FixedPolicy(deepest_expandable))
    res = planner.run(budget=30)
    assert not res.solved
    assert max(x_of(n.state) for n in planner.tree) == 2  # at x = 2 no rule holds
    ends = [n for n in planner.tree if x_of(n.state) == 2]
    assert ends and all(n.dead_end for n in ends)
    loop = AutomataAction(
        "auto", {"a": Increment("a")},
        [Transition(START, "a", ALWAYS), Transition("a", "a", ALWAYS),
         Transition("a", GOAL, at_least(100))], max_rounds=4,
    )
    planner = Planner(loop, start(), FixedPolicy(deepest_expandable))
    planner.run(budget=30)
    assert max(x_of(n.state) for n in planner.tree) == 4


def test_goal_from_start_means_no_node_runs() -> None:
    auto = AutomataAction("auto", {"a": Increment("a")},
                          [Transition(START, GOAL, at_least(0)), Transition(START, "a", ALWAYS),
                           Transition("a", GOAL, ALWAYS)])
    res = resolve_root(auto, start(), ExpansionContext(0, 0))
    assert res.reaches_goal


@pytest.mark.parametrize("rules, message", [
    ([Transition(START, "nope", ALWAYS), Transition("a", GOAL, ALWAYS)], "unknown node 'nope'"),
    ([Transition("a", GOAL, ALWAYS)], "no transition from 'start'"),
    ([Transition(START, "a", ALWAYS)], "no transition reaches 'goal'"),
    ([Transition(START, "a", ALWAYS), Transition("a", GOAL, ALWAYS),
      Transition("b", GOAL, ALWAYS)], "b cannot be reached"),
])
def test_malformed_automata_are_refused(rules, message) -> None:
    with pytest.raises(ValueError, match=message):
        AutomataAction("auto", {"a": Increment("a"), "b": Increment("b")}
                       if "b cannot" in message else {"a": Increment("a")}, rules)


def test_scene_file_automata_and_its_errors(tmp_path) -> None:
    from hcsp.scene import SceneError, scene_from_dict

    def scene(transitions):
        return {
            "name": "auto_gates",
            "domain": {"type": "gates", "params": {"walls": 2}},
            "hierarchy": {
                "type": "automata", "name": "auto",
                "params": {"transitions": transitions},
                "children": [{"type": "gate_move", "name": "hop"}],
            },
        }

    ok = scene_from_dict(scene([{"from": "start", "to": "hop"},
                                {"from": "hop", "to": "goal", "when": "passed_all_walls"},
                                {"from": "hop", "to": "hop", "when": "not passed_all_walls"}]))
    planner = ok.planner(strategy="mcts", seed=0)
    assert planner.run(budget=500).solved
    with pytest.raises(SceneError, match=r"hierarchy\.params\.transitions\[1\]\.when: unknown"):
        scene_from_dict(scene([{"from": "start", "to": "hop"},
                               {"from": "hop", "to": "goal", "when": "no_such_predicate"}]))
    with pytest.raises(SceneError, match=r"hierarchy\.params\.transitions: .*unknown node 'hopp'"):
        scene_from_dict(scene([{"from": "start", "to": "hopp"},
                               {"from": "hop", "to": "goal"}]))
    with pytest.raises(SceneError, match=r"transitions\[0\]\.when: expected 'always', a"):
        scene_from_dict(scene([{"from": "start", "to": "hop", "when": "maybe not x"}]))
