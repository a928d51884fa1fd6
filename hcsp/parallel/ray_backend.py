"""Expansions as Ray actor tasks, on this machine or a cluster (``hcsp plan --ray [ADDRESS]``).

Each worker slot is one Ray actor (:class:`_ExpansionWorker`, one CPU) that
builds the scene once in its constructor — the pybullet world and OMPL are
set up once per actor, not per task — and then runs
:meth:`_ExpansionWorker.expand` tasks one at a time. The scene travels as
plain data (:class:`~hcsp.parallel.jobs.SceneSpec`), so cluster machines need
hcsp and its dependencies installed but no copy of the scene file (files it
names relative to itself, e.g. PDDL, must exist at the same path).

A dead actor (its process crashed, its machine left) surfaces as a Ray actor
error on its pending task; a hung one is killed after the per-expansion
timeout; either way the expansion is lost and a new actor takes the slot.

``ray`` is imported only here and only when a :class:`RayBackend` is made.
"""

from __future__ import annotations

import logging
import os
import socket
from typing import Any

from hcsp.parallel.backend import Backend, BackendError, Died, Done, Ready, WorkerEvent
from hcsp.parallel.jobs import FAULT_ENV, ExpansionJob, SceneSpec, run_job_safely, worker_scene

RAY_VERSION = "2.61.0"
"""The Ray version pinned in ``pyproject.toml`` (every node of a cluster needs it)."""


QUIET_CONTROL_PLANE: dict[str, str] = {
    "RAY_task_events_report_interval_ms": "0",
    "RAY_enable_metrics_collection": "0",
    "RAY_event_stats": "0",
}
"""Ray settings hcsp applies unless the environment sets them: no per-task event
history sent to Ray's control store, none of Ray's own metrics. Every expansion is a
Ray task, and on a small machine that bookkeeping competes with the search for its
cores; the dashboard's task list is what is lost (set the variables to re-enable)."""


def import_ray() -> Any:
    """The ``ray`` module, or a one-line :class:`BackendError` saying how to get it.

    :data:`QUIET_CONTROL_PLANE` is put into the environment first (Ray reads its
    settings on import; the processes a local instance starts inherit them)."""
    for key, value in QUIET_CONTROL_PLANE.items():
        os.environ.setdefault(key, value)
    try:
        import ray
    except ImportError:
        raise BackendError(f"--ray needs the ray package: pip install 'ray=={RAY_VERSION}'"
                           ) from None
    return ray


def _check_reachable(address: str, *, timeout_s: float = 3.0) -> None:
    """Fail fast on an address nothing listens at (``ray.init`` would retry for minutes)."""
    if address in ("auto", "local"):
        return
    hostport = address.split("://", 1)[-1]
    host, sep, port = hostport.rpartition(":")
    if not sep or not port.isdigit() or not host:
        raise BackendError(f"--ray {address}: expected HOST:PORT, ray://HOST:PORT or auto")
    try:
        with socket.create_connection((host.strip("[]"), int(port)), timeout=timeout_s):
            pass
    except OSError as exc:
        raise BackendError(f"--ray {address}: no Ray cluster reachable there "
                           f"({exc.strerror or exc})") from None


def connect(address: str | None = None, *, num_cpus: int | None = None) -> bool:
    """``ray.init`` quietly: a new local instance (``address`` None) or a cluster.

    Returns True when this call started Ray (so the caller should shut it
    down), False when Ray was already initialised in this process.

    Raises:
        BackendError: ray is missing, or the cluster cannot be reached.
    """
    ray = import_ray()
    if ray.is_initialized():
        return False
    kwargs: dict[str, Any] = dict(include_dashboard=False, log_to_driver=False,
                                  logging_level=logging.ERROR)
    if address is None:
        kwargs["num_cpus"] = num_cpus
        # Ray runs its workers at nice 15 unless told otherwise; our actors are the
        # search's work, so they run at the driver's priority like local workers
        os.environ.setdefault("RAY_worker_niceness", "0")
    else:
        _check_reachable(address)
        kwargs["address"] = address
    try:
        ray.init(**kwargs)
    except Exception as exc:
        first = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
        where = f" at {address}" if address else ""
        raise BackendError(f"--ray: cannot start or join Ray{where}: {first}") from None
    return True


class _ExpansionWorker:
    """The body of one Ray actor: builds the scene once, then expands jobs."""

    def __init__(self, spec: SceneSpec, slot: int, fault: str) -> None:
        if fault:  # test-only fault injection, forwarded from the driver's environment
            os.environ[FAULT_ENV] = fault
        else:
            os.environ.pop(FAULT_ENV, None)
        self.name = f"ray-{slot}@{socket.gethostname()}"
        self.ws = worker_scene(spec)

    def ready(self) -> int:
        return os.getpid()

    def expand(self, job: ExpansionJob) -> Any:
        return run_job_safely(job, self.ws, worker=self.name)


def _reason(exc: BaseException) -> str:
    """A one-line reason from a Ray error (its messages run to many lines)."""
    lines = [ln.strip() for ln in str(exc).splitlines() if ln.strip()]
    picked = next((ln for ln in lines if "Error" in ln and ":" in ln), lines[0] if lines else "")
    return f"{type(exc).__name__}: {picked[:300]}"


class RayBackend(Backend):
    """``workers`` Ray actors.

    Keyword Args:
        workers: actors (default: the cluster's CPUs).
        address: a cluster (``HOST:PORT``, ``ray://HOST:PORT``, ``auto``); None
            starts a local Ray instance unless this process already has one.
        timeout_s, start_timeout_s, max_failed_starts: see
            :class:`~hcsp.parallel.backend.Backend`.
        cpus_per_worker: the CPUs each actor reserves (default 1).
    """

    name = "ray"

    def __init__(self, *, workers: int | None = None, address: str | None = None,
                 timeout_s: float | None = None, cpus_per_worker: float = 1.0,
                 **kwargs: Any) -> None:
        self._ray = import_ray()
        self._owns_ray = connect(address, num_cpus=None)
        try:
            cpus = float(self._ray.cluster_resources().get("CPU", 0.0))
            if workers is None:
                workers = max(1, int(cpus // cpus_per_worker))
            if workers * cpus_per_worker > cpus + 1e-9:
                raise BackendError(f"--ray: {workers} workers need {workers * cpus_per_worker:g} "
                                   f"CPUs; the Ray cluster has {cpus:g}")
            super().__init__(workers=workers, timeout_s=timeout_s, **kwargs)
        except BaseException:
            self._shutdown()
            raise
        self._actor_cls = self._ray.remote(num_cpus=cpus_per_worker, max_restarts=0,
                                           max_task_retries=0)(_ExpansionWorker)
        self._actors: dict[int, Any] = {}
        self._refs: dict[Any, tuple[int, str]] = {}  # object ref -> (slot, "ready" | "done")

    def _launch(self, slot: int) -> None:
        actor = self._actor_cls.remote(self.spec, slot, os.environ.get(FAULT_ENV, ""))
        self._actors[slot] = actor
        self._refs[actor.ready.remote()] = (slot, "ready")

    def _send(self, slot: int, job: ExpansionJob) -> None:
        self._refs[self._actors[slot].expand.remote(job)] = (slot, "done")

    def _poll(self, timeout: float | None) -> list[WorkerEvent]:
        if not self._refs:
            return []
        ready, _ = self._ray.wait(list(self._refs), num_returns=1, timeout=timeout)
        rest = [r for r in self._refs if r not in ready]
        if ready and rest:  # whatever else has finished too
            more, _ = self._ray.wait(rest, num_returns=len(rest), timeout=0)
            ready = [*ready, *more]
        events: list[WorkerEvent] = []
        for ref in ready:
            entry = self._refs.pop(ref, None)
            if entry is None:  # its actor died earlier in this batch
                continue
            slot, kind = entry
            try:
                value = self._ray.get(ref)
            except Exception as exc:  # the actor died (or never built the scene)
                self._drop(slot)
                events.append(Died(slot, _reason(exc)))
                continue
            events.append(Ready(slot) if kind == "ready" else Done(slot, value))
        return events

    def _drop(self, slot: int) -> None:
        self._actors.pop(slot, None)
        for ref in [r for r, (s, _) in self._refs.items() if s == slot]:
            del self._refs[ref]

    def _kill(self, slot: int) -> None:
        actor = self._actors.get(slot)
        self._drop(slot)
        if actor is not None:
            self._ray.kill(actor, no_restart=True)

    def _shutdown(self) -> None:
        if getattr(self, "_owns_ray", False):
            self._owns_ray = False
            self._ray.shutdown()
