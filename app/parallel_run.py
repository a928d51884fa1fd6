"""The workbench's parallel search: expansions on worker processes (thesis §7.1.1).

With ``hcsp app --workers N`` the session's planner grows its tree on a
:class:`hcsp.parallel.LocalBackend` (spawned processes that built the scene
once), with ``--ray [ADDRESS]`` on Ray actors
(:class:`hcsp.parallel.ray_backend.RayBackend`, a local Ray instance or a
cluster), through the driver :func:`hcsp.parallel.make_driver` makes for the
schedule (``--parallel MODE``; by default the scene's, as ``hcsp plan``
picks it). The tree, the policy and the observers stay in the workbench, as
with the in-process planner. The tree view draws every expansion in flight
as an orange edge to a placeholder child of its source
(:meth:`ParallelRun.in_flight_sources`).

:class:`ParallelRun` is owned by :class:`hcsp_app.session.PlanningSession` and
called from its planner thread; it keeps the workers of the scene it last
planned (a reset of the same scene reuses them, another scene starts new
ones before the old are stopped; on a Ray cluster without the CPUs for both
sets of actors the old are stopped first). Its :attr:`io_lock` is held while it
waits on the workers (without the session lock) and whenever the backend is
replaced or closed, so a reset never closes a backend being waited on.
"""

from __future__ import annotations

import os
import threading
import time
from typing import Any

from hcsp.core.search import Planner
from hcsp.parallel import (
    Backend,
    BackendError,
    Driver,
    LocalBackend,
    SceneSpec,
    Schedule,
    Stop,
    make_driver,
)


class ParallelRun:
    """Worker processes for the session's scene and the driver growing its tree.

    Args:
        workers: worker processes or Ray actors (>= 1; 0 only with ``ray``: one
            per CPU of the machine, or of the cluster at the address).

    Keyword Args:
        ray: None runs the workers as local processes; ``""`` as Ray actors on
            a new local Ray instance (given twice the workers' CPUs, so a scene
            switch can start the new actors before the old stop); an address
            (``HOST:PORT``, ``ray://HOST:PORT``, ``auto``) on that cluster.
        schedule: the parallel schedule (None, or mode None: each scene's default).
        expansion_timeout_s: a worker taking longer over one expansion is
            replaced and the expansion counts as failed.

    Raises:
        ValueError: bad ``workers``, or Ray is missing or unreachable (one line).
    """

    def __init__(self, workers: int, *, ray: str | None = None,
                 schedule: Schedule | None = None, expansion_timeout_s: float = 300.0) -> None:
        if workers < (0 if ray is not None else 1):
            raise ValueError(f"workers must be >= 1, got {workers}")
        self.ray_address = ray
        self.schedule = Schedule() if schedule is None else schedule
        self.expansion_timeout_s = float(expansion_timeout_s)
        self.io_lock = threading.Lock()
        self.backend: Backend | None = None
        self.driver: Driver | None = None
        self._ray: Any = None
        self._owns_ray = False
        if ray is not None:
            workers = self._connect_ray(ray, int(workers))
        self.workers = int(workers)

    @property
    def backend_name(self) -> str:
        """``local`` or ``ray``."""
        return "local" if self.ray_address is None else "ray"

    def _connect_ray(self, address: str, workers: int) -> int:
        """Join or start Ray once for every backend this run makes; the workers."""
        from hcsp.parallel.ray_backend import connect, import_ray

        try:
            ray = import_ray()
            if not address:
                workers = workers or (os.cpu_count() or 1)
                self._owns_ray = connect(None, num_cpus=2 * workers)
            else:
                self._owns_ray = connect(address)
                if not workers:
                    workers = max(1, int(ray.cluster_resources().get("CPU", 0.0)))
        except BackendError as exc:
            raise ValueError(str(exc).splitlines()[0]) from None
        self._ray = ray
        return workers

    def _new_backend(self) -> Backend:
        if self.ray_address is None:
            return LocalBackend(workers=self.workers, timeout_s=self.expansion_timeout_s)
        from hcsp.parallel.ray_backend import RayBackend

        return RayBackend(workers=self.workers, address=self.ray_address or None,
                          timeout_s=self.expansion_timeout_s)

    def _room_for_both(self) -> bool:
        """Whether new workers can start while the current ones still run."""
        if self._ray is None or self.backend is None:
            return True
        return float(self._ray.available_resources().get("CPU", 0.0)) >= self.workers

    def prepare(self, scene: Any) -> tuple[SceneSpec, Backend | None]:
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
        stopped_first = not self._room_for_both()
        if stopped_first:  # a full cluster: the current scene's workers make room
            self.close_backend()
        backend = None
        try:
            backend = self._new_backend()
            backend.start(spec)
        except (BackendError, ValueError) as exc:
            if backend is not None:
                backend.close()  # workers that did start
            first = str(exc).splitlines()[0]
            if stopped_first:
                first += " (the current scene's workers were stopped: Reset starts them again)"
            raise ValueError(first) from None
        return spec, backend

    def attach(self, planner: Planner, spec: SceneSpec, backend: Backend | None) -> None:
        """Grow ``planner``'s tree from now on (call with the session lock held).

        ``backend`` is :meth:`prepare`'s (None keeps the current one); the old
        driver's expansions are abandoned and a replaced backend is closed.

        Raises:
            ValueError: the schedule does not fit the scene (one line).
        """
        with self.io_lock:
            self._detach()
            if backend is not None:
                if self.backend is not None:
                    self.backend.close()
                self.backend = backend
            assert self.backend is not None
            planner.start()
            self.driver = make_driver(planner, self.backend, spec, schedule=self.schedule)

    def release(self) -> None:
        """Abandon the expansions in flight and forget the driver (the workers stay)."""
        with self.io_lock:
            self._detach()

    def _detach(self) -> None:
        if self.driver is not None:
            self.driver.abandon()
            self.driver = None

    def close_backend(self) -> None:
        """Abandon the driver's expansions and stop the workers."""
        with self.io_lock:
            self._detach()
            if self.backend is not None:
                self.backend.close()
                self.backend = None

    def close(self) -> None:
        """Stop the workers (and the Ray instance this run started)."""
        self.close_backend()
        if self._owns_ray and self._ray is not None:
            self._owns_ray = False
            self._ray.shutdown()

    # -- the planner thread -------------------------------------------------------------

    @property
    def mode(self) -> str:
        """The schedule of the driver growing the tree ("" without one)."""
        return "" if self.driver is None else self.driver.mode

    def dispatch(self, stop: Stop) -> int:
        """Send what may start under ``stop`` (session lock held); how many jobs went out."""
        return 0 if self.driver is None else self.driver.dispatch(stop)

    def restart_clock(self) -> None:
        """Planning time counts from now (after a pause: paused time is not planning)."""
        if self.driver is not None:
            self.driver.restart_clock()

    def collect(self, timeout_s: float) -> int:
        """Wait up to ``timeout_s`` for outcomes (without the session lock); sooner
        when the driver has something due (a speculation)."""
        with self.io_lock:
            driver = self.driver
            if driver is not None:
                wake = driver.wake_at()
                if wake is not None:
                    timeout_s = min(timeout_s, max(wake - time.perf_counter(), 0.0))
                return driver.collect(timeout_s)
        time.sleep(min(timeout_s, 0.05))  # no workers to wait on (stopped, or a replay)
        return 0

    def fold(self, stop: Stop, *, limit: int | None) -> int:
        """Fold what came back, at most ``limit`` expansions (session lock held)."""
        return 0 if self.driver is None else self.driver.fold(stop, limit=limit)

    def abandon(self) -> None:
        """Drop whatever is still in flight (session lock held)."""
        if self.driver is not None and (self.driver.in_flight or self.driver.background):
            self.driver.abandon()

    def in_flight_sources(self) -> tuple[int, ...]:
        """Source node of each expansion in flight, in dispatch order (session lock held)."""
        if self.driver is None:
            return ()
        return tuple(self.driver.in_flight.values())

    @property
    def background(self) -> int:
        """Shortenings still out or waiting (they need the loop while paused)."""
        return 0 if self.driver is None else self.driver.background

    def finished(self, stop: Stop) -> bool:
        """Nothing left to do under ``stop`` (or no workers: nothing can be done)."""
        return self.driver is None or self.driver.finished(stop)
