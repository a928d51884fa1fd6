"""scenes/automata_tidy_glass.yaml: two start configurations, two paths (Fig. 3.9)."""

from __future__ import annotations

from pathlib import Path

import pytest

from hcsp.domains.manipulation.predicates import base_near, on
from hcsp.scene import load_scene
from tests.cli_runner import REPO, edited_scene

SCENE = REPO / "scenes" / "automata_tidy_glass.yaml"


def _glass_on_table_2(data: dict) -> None:
    glass = next(b for b in data["domain"]["params"]["bodies"] if b["name"] == "glass")
    glass["pose"] = [2.9, 2.3, 0.626, 0, 0, 0]


@pytest.mark.parametrize("edit, via, target", [
    (None, "deliver_to_table_2", "table_2"),
    (_glass_on_table_2, "deliver_to_table_1", "table_1"),
])
def test_the_automaton_routes_by_where_the_glass_started(tmp_path: Path, edit, via: str,
                                                         target: str) -> None:
    path = SCENE if edit is None else edited_scene(SCENE, tmp_path, edit)
    scene = load_scene(path)
    start = scene.start_state
    source = "table_1" if target == "table_2" else "table_2"
    assert on(scene.world, start, "glass", source)
    planner = scene.planner(strategy="mcts", seed=1)
    result = planner.run(budget=600, time_limit=120)
    assert result.solved
    tree = planner.tree
    nodes = [tree[i] for i in result.solution[1:]]
    nodes_of = [n.action_path[1] for n in nodes]
    assert nodes_of[:5] == ["fetch"] * 5
    assert set(nodes_of[5:]) == {via}
    final = nodes[-1].state
    assert on(scene.world, final, "glass", target)
    fetched = nodes[4].state  # after tuck_arm: where the base stood when the rules routed it
    assert base_near(scene.world, fetched, source) and not base_near(scene.world, fetched, target)
    # no configuration ever entered the other delivery node
    other = "deliver_to_table_1" if via == "deliver_to_table_2" else "deliver_to_table_2"
    assert not any(len(n.action_path) > 1 and n.action_path[1] == other for n in tree)


@pytest.mark.parametrize("when, message", [
    ("On(glass)", "On takes 2 argument(s), got 1"),
    ("On(glass, table_9)", "unknown body 'table_9'"),
    ("Hovering(glass)", "predicate 'Hovering' has no geometric definition"),
])
def test_bad_atoms_in_rules_are_one_line_errors(tmp_path: Path, when: str, message: str) -> None:
    from hcsp.scene import SceneError

    def edit(data: dict) -> None:
        data["hierarchy"]["params"]["transitions"][3]["when"] = when

    with pytest.raises(SceneError) as err:
        load_scene(edited_scene(SCENE, tmp_path, edit))
    text = str(err.value)
    assert "hierarchy.params.transitions[3].when" in text and message in text
    assert "\n" not in text
