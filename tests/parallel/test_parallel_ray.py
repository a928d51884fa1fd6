"""The Ray backend in local mode: the same trees as the local backend, faults survived.

Few and quick: one Ray instance for the module (``num_cpus=2``), two workers.
"""

from __future__ import annotations

import pytest

from hcsp.core.tree import EdgeStatus
from hcsp.parallel import FAULT_ENV, LocalBackend, Schedule, scene_driver
from hcsp.parallel.ray_backend import RayBackend

pytestmark = pytest.mark.ray


@pytest.fixture(scope="module")
def ray_session():
    import ray

    ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False)
    yield ray
    ray.shutdown()


def _tree(scene, backend, *, seed: int, k: int, budget: int = 200):
    driver = scene_driver(scene, backend, seed=seed, schedule=Schedule("tree-ordered", k))
    result = driver.run(budget=budget, until_solved=False)
    backend.drain()
    return driver.tree, result


def test_ray_and_local_grow_the_same_tree(ray_session, gates8, gates8_spec) -> None:
    with RayBackend(workers=2, timeout_s=60.0) as ray_backend:
        ray_backend.start(gates8_spec)
        a, ra = _tree(gates8, ray_backend, seed=5, k=2)
        b, _ = _tree(gates8, ray_backend, seed=5, k=2)
        c, _ = _tree(gates8, ray_backend, seed=5, k=3)
    assert ray_session.is_initialized()  # the backend leaves a Ray it did not start running
    with LocalBackend(workers=2) as local:
        local.start(gates8_spec)
        d, _ = _tree(gates8, local, seed=5, k=2)
    assert ra.expansions == 200 and len(a) == 201
    assert a.signature() == b.signature() == d.signature()
    assert c.signature() != a.signature()


def test_ray_actor_crash_and_hang_cost_one_expansion_each(ray_session, gates8, gates8_spec,
                                                          monkeypatch) -> None:
    monkeypatch.setenv(FAULT_ENV, "crash@3,hang@8")
    with RayBackend(workers=2, timeout_s=2.0) as backend:
        backend.start(gates8_spec)
        driver = scene_driver(gates8, backend, seed=0, schedule=Schedule("tree-ordered"))
        result = driver.run(budget=400, until_solved=True)
        restarts = backend.stats.restarts
    assert result.solved and result.lost == 2 and restarts == 2
    by_it = {n.iteration: n for n in driver.tree}
    assert by_it[3].status is EdgeStatus.FAILED and "died during the expansion" in by_it[3].reason
    assert by_it[8].status is EdgeStatus.FAILED
    assert "expansion timed out after 2 s on ray worker" in by_it[8].reason
    assert all("worker" not in n.reason for n in driver.tree if n.iteration not in (3, 8))


def test_import_ray_quiets_the_control_plane_unless_told_otherwise(monkeypatch) -> None:
    """Task-event history and Ray's metrics are off by default (every expansion is a Ray
    task); a variable the user set stands."""
    import os

    from hcsp.parallel.ray_backend import QUIET_CONTROL_PLANE, import_ray

    for key in QUIET_CONTROL_PLANE:
        monkeypatch.delenv(key, raising=False)
    monkeypatch.setenv("RAY_event_stats", "1")
    assert import_ray().__name__ == "ray"
    assert os.environ["RAY_task_events_report_interval_ms"] == "0"
    assert os.environ["RAY_enable_metrics_collection"] == "0"
    assert os.environ["RAY_event_stats"] == "1"
