"""Shared helpers for the parallel-search tests (real scenes, real worker processes)."""

from __future__ import annotations

import json
import os
import time
from pathlib import Path

import pytest

from hcsp.parallel import FAULT_ENV, SceneSpec
from hcsp.scene import load_scene
from tests.cli_runner import run_hcsp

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


PICK_SCENE = SCENES / "pick_and_place.yaml"


def plan_pick(tmp: Path, *extra: str) -> dict:
    """``hcsp plan`` of the pick-and-place scene, seed 2, with ``extra`` flags (it must
    exit 0): the JSON report."""
    out = tmp / f"plan{''.join(extra)}.json"
    res = run_hcsp("plan", PICK_SCENE, "--seed", "2", "--json", out, *extra, cwd=tmp)
    assert res.returncode == 0, res.stdout + res.stderr
    return json.loads(out.read_text())


def assert_plan_usage_error(tmp: Path, extra: list[str], words: str) -> None:
    """``hcsp plan`` of the pick-and-place scene with ``extra`` exits 2 with one line
    holding ``words``, no traceback."""
    res = run_hcsp("plan", PICK_SCENE, *extra, cwd=tmp)
    assert res.returncode == 2 and "Traceback" not in res.stderr
    assert len(res.stderr.strip().splitlines()) == 1 and words in res.stderr


@pytest.fixture(scope="session")
def pick_serial_plan(tmp_path_factory) -> dict:
    """The sequential ``hcsp plan`` report of :func:`plan_pick`, run once."""
    return plan_pick(tmp_path_factory.mktemp("serial-plan"))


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
