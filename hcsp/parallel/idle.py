"""Keeping a worker's CPU awake between jobs: spin, then block (off by default).

On this project's 2-core KVM guest a vCPU that halts can come back slowly:
20 ms chunks of pure Python took 20 ms back to back and, in one run, 35 ms
with a 0.5 ms sleep between them; after an idle spell of 0.2-3 s the first
0.7-1.3 s of work ran at half speed (not every time: the host decides). A
worker that blocks on its pipe between jobs can therefore run its next job
slowly.

With ``idle_spin_s > 0`` a worker *polls* for its next job for up to that
long after finishing one, yielding the CPU (``sched_yield``) to anything
runnable between polls, and blocks only after that: the spin-wait of OpenMP
runtimes (``KMP_BLOCKTIME``). It never changes a result; it costs CPU while
the worker has nothing to do. Measured on table clearing with deferred
shortening (``hcsp bench parallel --defer-shortening --backends local
--trials 20 --seed 0``, ``--idle-spin 0`` then ``1``): one worker, whose jobs
are separated by the driver's ~2 ms, ran a median 9 % faster per trial; two
workers on the two cores, where the driver and the other worker fill the
gaps, gained nothing (median per-trial ratio 1.00). So it is off by default
(``DEFAULT_IDLE_SPIN_S = 0``): ``hcsp plan --idle-spin S`` and ``hcsp bench
parallel --idle-spin S`` turn it on.
"""

from __future__ import annotations

import math
import os
import threading
import time
from collections.abc import Callable

DEFAULT_IDLE_SPIN_S = 0.0
"""How long (s) an idle worker polls for its next job before it blocks (0: at once)."""


def check_idle_spin(spin_s: float, *, what: str = "idle_spin_s") -> float:
    """``spin_s`` as a float; ValueError (naming ``what``, e.g. a CLI flag) unless it
    is finite and >= 0."""
    value = float(spin_s)
    if not (math.isfinite(value) and value >= 0):
        raise ValueError(f"{what} must be a number of seconds >= 0, got {spin_s!r}")
    return value


def spin_until(ready: Callable[[], bool], *, spin_s: float) -> bool:
    """Poll ``ready()`` until it is True or ``spin_s`` seconds have passed.

    The CPU is yielded between polls, so anything runnable on it goes first.
    Returns whether ``ready()`` answered True (it is asked at least once).
    """
    deadline = time.monotonic() + spin_s
    while not ready():
        if time.monotonic() >= deadline:
            return False
        os.sched_yield()
    return True


class KeepWarm:
    """A daemon thread that spins while its process waits for a job.

    For workers whose wait for the next job is not theirs to poll (a Ray
    actor waits inside Ray): call :meth:`busy` when a job starts and
    :meth:`idle` when it ends; for ``spin_s`` seconds after :meth:`idle` the
    thread polls (releasing the GIL at every ``sched_yield``), then sleeps
    until the next :meth:`idle`. With ``spin_s = 0`` no thread is started.
    """

    def __init__(self, spin_s: float) -> None:
        self.spin_s = check_idle_spin(spin_s)
        self._cv = threading.Condition()
        self._idle_since: float | None = None
        self._stopped = False
        self._thread: threading.Thread | None = None
        if self.spin_s > 0:
            self._thread = threading.Thread(target=self._run, name="hcsp-keep-warm",
                                            daemon=True)
            self._thread.start()

    def busy(self) -> None:
        """A job starts: stop spinning."""
        with self._cv:
            self._idle_since = None

    def idle(self) -> None:
        """A job ended: spin for up to ``spin_s`` seconds."""
        with self._cv:
            self._idle_since = time.monotonic()
            self._cv.notify()

    def stop(self) -> None:
        """End the thread (idempotent)."""
        with self._cv:
            self._stopped = True
            self._idle_since = None
            self._cv.notify()
        if self._thread is not None:
            self._thread.join(timeout=5.0)

    @property
    def spinning(self) -> bool:
        """Whether the thread should be spinning now."""
        since = self._idle_since
        return (not self._stopped and since is not None
                and time.monotonic() - since < self.spin_s)

    def _run(self) -> None:
        while True:
            with self._cv:
                while not self._stopped and not self.spinning:
                    self._cv.wait()
                if self._stopped:
                    return
            spin_until(lambda: not self.spinning, spin_s=self.spin_s)
