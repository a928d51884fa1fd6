"""Keeping a worker's CPU awake between jobs: spin, then block.

On this project's 2-core KVM guest a vCPU that halts — even for half a
millisecond, e.g. a worker blocked on its pipe while the driver folds an
outcome — comes back at about half speed and needs about a second of
continuous work to recover (measured: 20 ms chunks of pure Python take
20 ms back to back, 35 ms with a 0.5 ms sleep between them; after any idle
spell the first 0.7-1.3 s run at half speed). A worker that blocks between
jobs therefore runs much of its next job slowly, and a shortening worker that
waits often for work hardly ever runs at full speed.

So a worker *polls* for its next job for up to ``spin_s`` seconds after
finishing one, yielding the CPU (``sched_yield``) to anything else runnable
between polls, and blocks only after that: the spin-wait of OpenMP runtimes
(``KMP_BLOCKTIME``, 200 ms by default). It costs CPU only while the worker
has nothing to do, never changes a result, and a worker left idle (between
runs, after a search) blocks again after ``spin_s``. ``spin_s = 0`` blocks at
once (the plain behaviour).
"""

from __future__ import annotations

import os
import threading
import time
from collections.abc import Callable

DEFAULT_IDLE_SPIN_S = 1.0
"""How long (s) an idle worker polls for its next job before it blocks."""


def check_idle_spin(spin_s: float) -> float:
    """``spin_s`` as a float; ValueError unless it is >= 0 and finite."""
    value = float(spin_s)
    if not (value >= 0 and value != float("inf")):
        raise ValueError(f"idle_spin_s must be a finite number >= 0, got {spin_s!r}")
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
