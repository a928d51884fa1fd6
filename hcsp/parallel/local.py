"""Expansions on local worker processes (``hcsp plan --workers N``).

Workers are *spawned*, never forked: pybullet and OMPL keep native state that
must not be copied into a child. Each worker builds the scene once
(:func:`~hcsp.parallel.jobs.worker_scene`) and then runs jobs one at a time,
talking to the driver over its own pipe. A worker that
crashes or hangs past the per-expansion timeout is killed and replaced
(:class:`~hcsp.parallel.backend.Backend` does the bookkeeping); the others
keep working meanwhile.
"""

from __future__ import annotations

import multiprocessing
import os
from multiprocessing.connection import Connection, wait
from typing import Any

from hcsp.parallel.backend import Backend, Died, Done, Ready, WorkerEvent
from hcsp.parallel.jobs import ExpansionJob, SceneSpec, run_job_safely, worker_scene


def _worker_main(conn: Connection, spec: SceneSpec, slot: int) -> None:
    """A worker process: build the scene, say so, then answer jobs until told to stop."""
    name = f"local-{slot}"
    try:
        ws = worker_scene(spec)
    except BaseException as exc:  # the driver reports it and gives the slot up
        conn.send(("error", f"{type(exc).__name__}: {exc}"))
        conn.close()
        return
    conn.send(("ready", os.getpid()))
    while True:
        try:
            job = conn.recv()
        except (EOFError, OSError):  # the driver is gone
            return
        if job is None:
            return
        conn.send(("done", run_job_safely(job, ws, worker=name)))


class LocalBackend(Backend):
    """``workers`` spawned processes on this machine.

    Keyword Args:
        workers, timeout_s, start_timeout_s, max_failed_starts: see
            :class:`~hcsp.parallel.backend.Backend`.
    """

    name = "local"

    def __init__(self, *, workers: int, timeout_s: float | None = None, **kwargs: Any) -> None:
        super().__init__(workers=workers, timeout_s=timeout_s, **kwargs)
        self._mp = multiprocessing.get_context("spawn")
        self._procs: dict[int, Any] = {}
        self._conns: dict[int, Connection] = {}

    def _launch(self, slot: int) -> None:
        parent, child = self._mp.Pipe(duplex=True)
        proc = self._mp.Process(target=_worker_main,
                                args=(child, self.spec, slot),
                                name=f"hcsp-expand-{slot}", daemon=True)
        proc.start()
        child.close()
        self._procs[slot], self._conns[slot] = proc, parent

    def _send(self, slot: int, job: ExpansionJob) -> None:
        self._conns[slot].send(job)

    def _poll(self, timeout: float | None) -> list[WorkerEvent]:
        by_obj: dict[Any, int] = {}
        for slot, conn in self._conns.items():
            by_obj[conn] = slot
            by_obj[self._procs[slot].sentinel] = slot
        if not by_obj:
            return []
        ready = wait(list(by_obj), timeout)
        events: list[WorkerEvent] = []
        for slot in sorted({by_obj[obj] for obj in ready}):
            events.extend(self._read(slot))
        return events

    def _read(self, slot: int) -> list[WorkerEvent]:
        """Every message waiting from ``slot``'s worker; Died when it is gone."""
        conn, proc = self._conns[slot], self._procs[slot]
        events: list[WorkerEvent] = []
        try:
            while conn.poll():
                kind, payload = conn.recv()
                if kind == "ready":
                    events.append(Ready(slot))
                elif kind == "done":
                    events.append(Done(slot, payload))
                else:
                    self._kill(slot)
                    return [*events, Died(slot, str(payload))]
        except (EOFError, OSError):
            pass
        if not proc.is_alive():
            proc.join(timeout=1.0)
            code = proc.exitcode
            self._kill(slot)
            how = f"killed by signal {-code}" if code is not None and code < 0 else \
                f"exit code {code}"
            events.append(Died(slot, f"worker process exited ({how})"))
        return events

    def _kill(self, slot: int) -> None:
        proc, conn = self._procs.pop(slot, None), self._conns.pop(slot, None)
        if conn is not None:
            try:
                conn.close()
            except OSError:
                pass
        if proc is not None:
            if proc.is_alive():
                proc.kill()
            proc.join(timeout=5.0)
            if proc.exitcode is not None:
                proc.close()

    def _shutdown(self) -> None:
        for slot in list(self._procs):
            self._kill(slot)
