"""Shared helpers for the parallel-search tests (real scenes, real worker processes)."""

from __future__ import annotations

from pathlib import Path

import pytest

from hcsp.parallel import FAULT_ENV, SceneSpec
from hcsp.scene import load_scene

REPO = Path(__file__).resolve().parents[2]
SCENES = REPO / "scenes"


@pytest.fixture(scope="session")
def gates8():
    """The 8-wall gate scene: expansions cost microseconds, so tests measure the driver."""
    return load_scene(SCENES / "gates_8.yaml")


@pytest.fixture(scope="session")
def gates8_spec(gates8) -> SceneSpec:
    return SceneSpec.from_scene(gates8)


@pytest.fixture(scope="module")
def pick():
    """The pick-and-place scene: real arm paths to shorten, ~16 expansions to a solution."""
    return load_scene(SCENES / "pick_and_place.yaml")


@pytest.fixture(scope="module")
def pick_local2(pick):
    """Two local workers on the pick-and-place scene, for one test module."""
    from hcsp.parallel import LocalBackend

    with LocalBackend(workers=2, timeout_s=120.0) as backend:
        backend.start(SceneSpec.from_scene(pick))
        yield backend


@pytest.fixture(autouse=True)
def _no_inherited_faults(monkeypatch):
    """No test's worker sees another test's fault injection."""
    monkeypatch.delenv(FAULT_ENV, raising=False)
