"""Idle workers spin for their next job, then block (hcsp.parallel.idle).

CPU times are read from /proc (this process's and a worker's); the bounds are
loose (a loaded machine gives a spinner less CPU) but each one fails if the
spinning does not happen or does not stop.
"""

from __future__ import annotations

import math
import os
import time

import pytest

from hcsp.parallel import LocalBackend, parallel_planner
from hcsp.parallel.idle import KeepWarm, check_idle_spin, spin_until
from tests.parallel.conftest import cpu_during


def test_spin_until_returns_when_ready_or_after_the_spin() -> None:
    calls = []

    def ready_on_third() -> bool:
        calls.append(1)
        return len(calls) >= 3

    assert spin_until(ready_on_third, spin_s=5.0) is True and len(calls) == 3
    t0 = time.monotonic()
    assert spin_until(lambda: False, spin_s=0.05) is False
    assert time.monotonic() - t0 >= 0.05
    asked = []
    assert spin_until(lambda: asked.append(1) or False, spin_s=0.0) is False and asked == [1]


@pytest.mark.parametrize("bad", [-0.1, math.inf, math.nan])
def test_a_bad_spin_is_refused(bad: float) -> None:
    with pytest.raises(ValueError, match="idle_spin_s"):
        check_idle_spin(bad)
    with pytest.raises(ValueError, match="idle_spin_s"):
        LocalBackend(workers=1, idle_spin_s=bad)


def test_keep_warm_spins_only_after_idle_and_only_for_its_spin() -> None:
    me = os.getpid()
    warm = KeepWarm(0.4)
    try:
        assert cpu_during(me, 0.3) < 0.1  # started, not idle yet: asleep
        warm.idle()
        spun = cpu_during(me, 0.8)
        assert 0.1 < spun < 0.7
        assert cpu_during(me, 0.5) < 0.1  # the spin is over: asleep again
        warm.idle()
        time.sleep(0.05)
        warm.busy()  # a job came: the spin stops at once
        assert cpu_during(me, 0.5) < 0.1
    finally:
        warm.stop()
    assert warm._thread is not None and not warm._thread.is_alive()
    assert KeepWarm(0.0)._thread is None


@pytest.mark.parametrize("spin", [0.0, 0.5])
def test_a_local_worker_spins_after_a_job_then_blocks(gates8, gates8_spec, spin: float) -> None:
    with LocalBackend(workers=1, timeout_s=60.0, idle_spin_s=spin) as backend:
        backend.start(gates8_spec)
        (pid,) = [p.pid for p in backend._procs.values()]
        time.sleep(spin + 0.3)  # the spin after "ready" is over
        assert cpu_during(pid, 0.3) < 0.1
        driver = parallel_planner(gates8, backend, seed=1, in_flight=1, deterministic=True)
        result = driver.run(budget=20, until_solved=False)
        assert result.expansions == 20
        spun = cpu_during(pid, spin + 0.4)
        if spin:
            assert 0.15 < spun < spin + 0.3
        else:
            assert spun < 0.1
        assert cpu_during(pid, 0.4) < 0.1
