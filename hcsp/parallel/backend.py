"""What the parallel driver asks of a backend, and the worker bookkeeping both share.

A :class:`Backend` runs :class:`~hcsp.parallel.jobs.ExpansionJob` s on a fixed
number of worker slots, one job per worker at a time (more jobs wait in a
queue, in submission order). Each worker builds the scene once. The backend
owns every failure below the job: a worker that dies (a crash, an abrupt
exit, a lost machine) or runs one expansion longer than ``timeout_s`` costs
only that expansion — it comes back as a *lost* outcome whose reason says
what happened — and the worker is replaced in the background; the search
goes on. Subclasses (:mod:`hcsp.parallel.local`, :mod:`hcsp.parallel.ray_backend`)
provide four primitives: launch a worker, send it a job, wait for events,
kill it.
"""

from __future__ import annotations

import time
from abc import ABC, abstractmethod
from collections import deque
from dataclasses import dataclass, field
from typing import ClassVar

from hcsp.parallel.jobs import ExpansionJob, ExpansionOutcome, SceneSpec


class BackendError(RuntimeError):
    """The backend cannot run at all (no worker starts, ray missing, bad address)."""


@dataclass(frozen=True)
class Ready:
    """Worker ``slot`` has built the scene and waits for jobs."""

    slot: int


@dataclass(frozen=True)
class Done:
    """Worker ``slot`` finished a job."""

    slot: int
    outcome: ExpansionOutcome


@dataclass(frozen=True)
class Died:
    """Worker ``slot`` is gone (``reason`` says how)."""

    slot: int
    reason: str


WorkerEvent = Ready | Done | Died


Ticket = int
"""A submitted job's number, unique over the backend's life."""


@dataclass
class _Slot:
    state: str = "starting"  # starting | idle | busy | dead
    job: ExpansionJob | None = None
    ticket: Ticket = -1
    started_at: float = 0.0
    launches: int = 0
    failed_starts: int = 0


@dataclass
class BackendStats:
    """Counts since the backend started: jobs finished, lost and workers replaced."""

    finished: int = 0
    lost: int = 0
    restarts: int = 0
    reasons: list[str] = field(default_factory=list)


class Backend(ABC):
    """Expansion jobs on ``workers`` worker slots.

    Keyword Args:
        workers: worker slots (>= 1).
        timeout_s: longest wall time one expansion may take (None: no limit);
            past it the worker is killed and replaced, the expansion lost.
        start_timeout_s: longest a worker may take to build the scene.
        max_failed_starts: a slot whose worker dies this many times in a row
            before it is ready is given up.
    """

    name: ClassVar[str] = "backend"

    def __init__(self, *, workers: int, timeout_s: float | None = None,
                 start_timeout_s: float = 600.0, max_failed_starts: int = 3) -> None:
        if workers < 1:
            raise ValueError(f"workers must be >= 1, got {workers}")
        if timeout_s is not None and not timeout_s > 0:
            raise ValueError(f"timeout_s must be > 0, got {timeout_s}")
        self.workers = int(workers)
        self.timeout_s = timeout_s
        self.start_timeout_s = float(start_timeout_s)
        self.max_failed_starts = int(max_failed_starts)
        self.spec: SceneSpec | None = None
        self.stats = BackendStats()
        self._slots: list[_Slot] = []
        self._queue: deque[tuple[Ticket, ExpansionJob]] = deque()
        self._discarded: set[Ticket] = set()
        self._tickets = 0

    # -- subclass primitives ---------------------------------------------------------
    @abstractmethod
    def _launch(self, slot: int) -> None:
        """Start a worker for ``slot`` building :attr:`spec`; it reports :class:`Ready`."""

    @abstractmethod
    def _send(self, slot: int, job: ExpansionJob) -> None:
        """Hand ``job`` to the (idle) worker of ``slot``."""

    @abstractmethod
    def _poll(self, timeout: float | None) -> list[WorkerEvent]:
        """Events of the live workers, waiting at most ``timeout`` seconds for one."""

    @abstractmethod
    def _kill(self, slot: int) -> None:
        """Stop ``slot``'s worker now (it may be hung); no event follows."""

    def _shutdown(self) -> None:  # noqa: B027
        """Release whatever the backend holds beyond its workers."""

    # -- life cycle --------------------------------------------------------------------
    def start(self, spec: SceneSpec) -> None:
        """Launch every worker and wait until each has built the scene.

        Raises:
            BackendError: a worker could not start (with the worker's reason).
        """
        self.spec = spec
        self._slots = [_Slot() for _ in range(self.workers)]
        for slot in range(self.workers):
            self._relaunch(slot, failed_start=False)
        deadline = time.monotonic() + self.start_timeout_s
        while any(s.state == "starting" for s in self._slots):
            left = deadline - time.monotonic()
            if left <= 0:
                self.close()
                raise BackendError(f"{self.name}: workers not ready after "
                                   f"{self.start_timeout_s:g} s")
            for event in self._poll(left):
                if isinstance(event, Died):
                    self.close()
                    raise BackendError(f"{self.name} worker {event.slot} could not start: "
                                       f"{event.reason}")
                self._handle(event, [])

    def ensure_started(self, spec: SceneSpec) -> None:
        """:meth:`start` on ``spec`` unless started already (a driver sharing the
        workers); ValueError if they were started on another scene."""
        if self.spec is None:
            self.start(spec)
        elif self.spec.key != spec.key:
            raise ValueError("the backend's workers were started on another scene")

    def close(self) -> None:
        """Stop every worker (idempotent)."""
        for slot, s in enumerate(self._slots):
            if s.state != "dead":
                try:
                    self._kill(slot)
                except Exception:  # already gone
                    pass
                s.state = "dead"
        self._queue.clear()
        self._shutdown()

    def __enter__(self) -> Backend:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    # -- jobs ----------------------------------------------------------------------------
    @property
    def outstanding(self) -> int:
        """Jobs queued or running."""
        return len(self._queue) + sum(s.state == "busy" for s in self._slots)

    @property
    def idle_workers(self) -> int:
        """Workers ready for a job that no queued job is waiting for."""
        return max(0, sum(s.state == "idle" for s in self._slots) - len(self._queue))

    @property
    def live_workers(self) -> int:
        return sum(s.state != "dead" for s in self._slots)

    def submit(self, job: ExpansionJob) -> Ticket:
        """Queue ``job``; it starts as soon as a worker is idle. Returns its ticket."""
        self._tickets += 1
        self._queue.append((self._tickets, job))
        self._dispatch()
        return self._tickets

    def discard(self, tickets: set[Ticket] | list[Ticket]) -> None:
        """Forget these jobs: queued ones are dropped, running ones' outcomes ignored."""
        drop = set(tickets)
        self._queue = deque(q for q in self._queue if q[0] not in drop)
        running = {s.ticket for s in self._slots if s.state == "busy"}
        self._discarded |= drop & running

    def drain(self, *, timeout: float | None = None) -> None:
        """Wait until no job runs (outcomes of discarded jobs are dropped)."""
        deadline = None if timeout is None else time.monotonic() + timeout
        while any(s.state == "busy" for s in self._slots):
            left = None if deadline is None else deadline - time.monotonic()
            if left is not None and left <= 0:
                return
            self.wait(left)  # nothing is running for anyone else: outcomes are dropped

    def wait(self, timeout: float | None = None) -> list[tuple[Ticket, ExpansionOutcome]]:
        """Outcomes of finished jobs, waiting at most ``timeout`` seconds for one.

        Lost expansions (a worker died or timed out) come back as outcomes
        with ``lost=True``; their workers are replaced.

        Raises:
            BackendError: every worker slot has been given up.
        """
        out: list[tuple[Ticket, ExpansionOutcome]] = []
        deadline = None if timeout is None else time.monotonic() + timeout
        while not out:
            if self.outstanding == 0:
                break
            if self.live_workers == 0:
                raise BackendError(f"{self.name}: every worker died: "
                                   f"{self.stats.reasons[-1] if self.stats.reasons else '?'}")
            now = time.monotonic()
            left = None if deadline is None else max(deadline - now, 0.0)
            job_deadline = self._next_job_deadline()
            if job_deadline is not None:
                left = max(job_deadline - now, 0.0) if left is None else min(
                    left, max(job_deadline - now, 0.0))
            for event in self._poll(left):
                self._handle(event, out)
            self._expire(out)
            self._dispatch()
            if deadline is not None and time.monotonic() >= deadline:
                break
        return out

    # -- bookkeeping ---------------------------------------------------------------------
    def _next_job_deadline(self) -> float | None:
        if self.timeout_s is None:
            return None
        starts = [s.started_at for s in self._slots if s.state == "busy"]
        return min(starts) + self.timeout_s if starts else None

    def _dispatch(self) -> None:
        for slot, s in enumerate(self._slots):
            if not self._queue:
                return
            if s.state != "idle":
                continue
            ticket, job = self._queue.popleft()
            s.state, s.job, s.ticket, s.started_at = "busy", job, ticket, time.monotonic()
            try:
                self._send(slot, job)
            except Exception as exc:  # the worker went away under us: try it elsewhere
                s.job = None
                self._handle(Died(slot, f"cannot send a job: {type(exc).__name__}: {exc}"), [])
                self._queue.appendleft((ticket, job))

    def _finish(self, out: list[tuple[Ticket, ExpansionOutcome]], ticket: Ticket,
                outcome: ExpansionOutcome) -> None:
        if ticket in self._discarded:
            self._discarded.discard(ticket)
            return
        self.stats.finished += 1
        if outcome.lost:
            self.stats.lost += 1
            self.stats.reasons.append(outcome.reason)
        out.append((ticket, outcome))

    def _handle(self, event: WorkerEvent, out: list[tuple[Ticket, ExpansionOutcome]]) -> None:
        s = self._slots[event.slot]
        if isinstance(event, Ready):
            s.state, s.failed_starts = "idle", 0
        elif isinstance(event, Done):
            ticket = s.ticket
            s.state, s.job, s.ticket = "idle", None, -1
            self._finish(out, ticket, event.outcome)
        else:
            job, ticket, was = s.job, s.ticket, s.state
            s.state, s.job, s.ticket = "dead", None, -1
            self.stats.reasons.append(event.reason)
            if job is not None:
                self._finish(out, ticket, ExpansionOutcome.failure(
                    job.iteration, f"{self.name} worker {event.slot} died during the "
                    f"expansion ({event.reason}); worker replaced", worker=str(event.slot)))
            self._relaunch(event.slot, failed_start=(was == "starting"))

    def _expire(self, out: list[tuple[Ticket, ExpansionOutcome]]) -> None:
        if self.timeout_s is None:
            return
        now = time.monotonic()
        for slot, s in enumerate(self._slots):
            if s.state == "busy" and s.job is not None and now - s.started_at >= self.timeout_s:
                job, ticket = s.job, s.ticket
                self._kill(slot)
                s.state, s.job, s.ticket = "dead", None, -1
                self._finish(out, ticket, ExpansionOutcome.failure(
                    job.iteration, f"expansion timed out after {self.timeout_s:g} s on "
                    f"{self.name} worker {slot}; worker replaced", worker=str(slot),
                    plan_time_s=now - s.started_at))
                self._relaunch(slot, failed_start=False)

    def _relaunch(self, slot: int, *, failed_start: bool) -> None:
        s = self._slots[slot]
        if failed_start:
            s.failed_starts += 1
            if s.failed_starts >= self.max_failed_starts:
                s.state = "dead"  # given up
                return
        if s.launches:
            self.stats.restarts += 1
        s.launches += 1
        s.state, s.job = "starting", None
        self._launch(slot)
