"""Every scene in ``scenes/`` grows the tree recorded in ``tests/data/tree_signatures.json``.

The file was written by ``tests/record_signatures.py`` before the layers were
moved into packages of their own (commit b1cee56); a refactor keeps every
tree, node for node, under every strategy.
"""

from __future__ import annotations

import json

import pytest

from hcsp.policies import POLICIES
from tests.record_signatures import (
    BUDGETS,
    DEFAULT_BUDGET,
    OUT,
    SEED,
    STRATEGIES,
    record,
    scene_files,
)

RECORDED = json.loads(OUT.read_text())


def test_every_scene_and_strategy_is_recorded() -> None:
    assert RECORDED["seed"] == SEED
    assert sorted(RECORDED["scenes"]) == [p.stem for p in scene_files()]
    assert set(STRATEGIES) == set(POLICIES)
    for per in RECORDED["scenes"].values():
        assert sorted(per) == sorted(STRATEGIES)


@pytest.fixture(scope="module")
def grown() -> dict[str, dict[str, dict[str, object]]]:
    """Every scene's trees, grown on two processes (as ``record_signatures`` does)."""
    return record(workers=2)


@pytest.mark.slow
@pytest.mark.parametrize("path", scene_files(), ids=lambda p: p.stem)
def test_scene_grows_the_recorded_trees(path, grown) -> None:
    budget = BUDGETS.get(path.stem, DEFAULT_BUDGET)
    for strategy in STRATEGIES:
        want = RECORDED["scenes"][path.stem][strategy]
        assert want["budget"] == budget
        got = grown[path.stem][strategy]
        assert (got["budget"], got["nodes"], got["sha256"]) == (
            budget, want["nodes"], want["sha256"]), (
            f"{path.stem} / {strategy}: the tree differs from the recorded one")
