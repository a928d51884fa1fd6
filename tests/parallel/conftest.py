"""Shared helpers for the parallel-search tests (real scenes, real worker processes)."""

from __future__ import annotations

import os
import time
from pathlib import Path

import pytest

from hcsp.parallel import FAULT_ENV, SceneSpec
from hcsp.scene import load_scene

REPO = Path(__file__).resolve().parents[2]
SCENES = REPO / "scenes"
_TICK = os.sysconf("SC_CLK_TCK")


def cpu_s(pid: int) -> float:
    """User + system CPU seconds of process ``pid`` (all its threads)."""
    with open(f"/proc/{pid}/stat") as f:
        fields = f.read().rsplit(")", 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / _TICK


def cpu_during(pid: int, seconds: float) -> float:
    """CPU seconds process ``pid`` uses while this one sleeps ``seconds``."""
    before = cpu_s(pid)
    time.sleep(seconds)
    return cpu_s(pid) - before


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
