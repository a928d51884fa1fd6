"""The workbench's parallel search: expansions on worker processes (thesis §7.1.1).

With ``hcsp app --workers N`` the session's planner keeps ``N`` expansions in
flight on a :class:`hcsp.parallel.LocalBackend` (spawned processes that
built the scene once) through a :class:`hcsp.parallel.ParallelPlanner`. The
tree, the policy and the observers stay in the workbench, as with the
in-process planner; outcomes are folded as they arrive. The tree view draws
every expansion in flight as an orange edge to a placeholder child of its
source (:meth:`ParallelRun.in_flight_sources`).

:class:`ParallelRun` is owned by :class:`app.session.PlanningSession` and
called from its planner thread; it keeps the workers of the scene it last
planned (a reset of the same scene reuses them, another scene starts new
ones before the old are stopped). Its :attr:`io_lock` is held while it
waits on the workers (without the session lock) and whenever the backend is
replaced or closed, so a reset never closes a backend being waited on.
"""

from __future__ import annotations

import threading
from typing import Any

from hcsp.core.search import Planner
from hcsp.parallel import BackendError, LocalBackend, ParallelPlanner, SceneSpec


class ParallelRun:
    """Worker processes for the session's scene and the driver growing its tree.

    Args:
        workers: worker processes (>= 1).

    Keyword Args:
        expansion_timeout_s: a worker taking longer over one expansion is
            replaced and the expansion counts as failed.
    """

    def __init__(self, workers: int, *, expansion_timeout_s: float = 300.0) -> None:
        if workers < 1:
            raise ValueError(f"workers must be >= 1, got {workers}")
        self.workers = int(workers)
        self.expansion_timeout_s = float(expansion_timeout_s)
        self.io_lock = threading.Lock()
        self.backend: LocalBackend | None = None
        self.driver: ParallelPlanner | None = None

    def prepare(self, scene: Any) -> tuple[SceneSpec, LocalBackend | None]:
        """Start workers for ``scene`` unless the current ones built it (call without
        the session lock: it waits until every worker has built the scene).

        Returns the scene's spec and the new backend (None: the current one serves).

        Raises:
            ValueError: the workers could not start (the reason in one line).
        """
        spec = SceneSpec.from_scene(scene)
        current = self.backend
        if current is not None and current.spec is not None and current.spec.key == spec.key:
            return spec, None
        backend = LocalBackend(workers=self.workers, timeout_s=self.expansion_timeout_s)
        try:
            backend.start(spec)
        except BackendError as exc:
            raise ValueError(str(exc).splitlines()[0]) from None
        return spec, backend

    def attach(self, planner: Planner, spec: SceneSpec, backend: LocalBackend | None) -> None:
        """Grow ``planner``'s tree from now on (call with the session lock held).

        ``backend`` is :meth:`prepare`'s (None keeps the current one); the old
        driver's expansions are abandoned and a replaced backend is closed.
        """
        with self.io_lock:
            self._detach()
            if backend is not None:
                if self.backend is not None:
                    self.backend.close()
                self.backend = backend
            assert self.backend is not None
            planner.start()
            self.driver = ParallelPlanner(planner, self.backend, spec, in_flight=self.workers)

    def release(self) -> None:
        """Abandon the expansions in flight and forget the driver (the workers stay)."""
        with self.io_lock:
            self._detach()

    def _detach(self) -> None:
        if self.driver is not None:
            self.driver.abandon()
            self.driver = None

    def close(self) -> None:
        """Stop the workers."""
        with self.io_lock:
            self._detach()
            if self.backend is not None:
                self.backend.close()
                self.backend = None

    # -- the planner thread -------------------------------------------------------------

    def dispatch(self, *, wanted: int, budget: int) -> int:
        """Send expansions until ``min(wanted, k)`` are in flight or the planner's
        iteration count reaches ``budget`` (session lock held); how many went out."""
        driver = self.driver
        if driver is None:
            return 0
        more = max(0, min(wanted, driver.k) - len(driver.in_flight))
        limit = min(budget, driver.planner.iteration + more)
        sent = driver.fill(until_iteration=limit)
        if not driver.in_flight and driver.planner.iteration < limit:
            driver.exhausted = True  # nothing expandable, nothing to come back
        return sent

    def restart_clock(self) -> None:
        """Planning time counts from now (after a pause: paused time is not planning)."""
        if self.driver is not None:
            self.driver.restart_clock()

    def collect(self, timeout_s: float) -> int:
        """Wait up to ``timeout_s`` for outcomes (without the session lock)."""
        with self.io_lock:
            driver = self.driver
            if driver is None:
                return 0
            return driver.collect(timeout_s)

    def in_flight_sources(self) -> tuple[int, ...]:
        """Source node of each expansion in flight, in dispatch order (session lock held)."""
        if self.driver is None:
            return ()
        return tuple(self.driver.in_flight.values())

    @property
    def exhausted(self) -> bool:
        """Nothing expandable and nothing in flight."""
        driver = self.driver
        return driver is not None and not driver.in_flight and driver.exhausted
