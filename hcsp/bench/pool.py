"""Running benchmark jobs in-process or on spawned worker processes.

``spawn`` processes, never ``fork``: pybullet and OMPL keep native state that
must not be copied into a child. Each worker loads the plugins this process
loaded (:func:`hcsp.scene.plugins.plugin_targets`), runs ``initializer(*initargs)``
once (e.g. loads the scene) and then many jobs.
"""

from __future__ import annotations

import multiprocessing
import os
import threading
import time
from collections.abc import Callable, Iterable, Sequence
from concurrent.futures import ProcessPoolExecutor, as_completed
from typing import Any, TypeVar

R = TypeVar("R")


#: how often (s) a worker checks that the process that started it still runs
PARENT_POLL_S = 0.5


def _exit_with_parent(parent: int) -> None:
    """Exit this worker as soon as its parent is gone (killed, or stopped by a signal that
    never ran the pool's shutdown): a benchmark stopped never leaves workers planning."""
    while True:
        time.sleep(PARENT_POLL_S)
        if os.getppid() != parent:
            os._exit(1)


def start_worker(plugins: tuple[str, ...], initializer: Callable[..., Any] | None,
                 initargs: tuple[Any, ...]) -> None:
    """A worker process's start: watch the parent, load ``plugins``, then
    ``initializer(*initargs)``."""
    from hcsp.scene.plugins import load_plugins

    threading.Thread(target=_exit_with_parent, args=(os.getppid(),), daemon=True).start()
    load_plugins(plugins)
    if initializer is not None:
        initializer(*initargs)


def run_jobs(
    fn: Callable[..., R],
    jobs: Sequence[tuple[Any, ...]],
    *,
    workers: int,
    initializer: Callable[..., Any] | None = None,
    initargs: Iterable[Any] = (),
    done: Callable[[tuple[Any, ...], R], None] | None = None,
) -> list[R]:
    """``[fn(*job) for job in jobs]``, on ``workers`` processes when ``workers > 1``.

    Args:
        fn: a module-level function (picklable).
        jobs: argument tuples.
        workers: 1 runs in this process, in order.
        initializer, initargs: run once in each worker process.
        done: called in this process as each job finishes (in completion order),
            with the job's arguments and its result.

    Returns:
        The results in the order of ``jobs``.
    """
    if workers <= 1:
        out = []
        for job in jobs:
            result = fn(*job)
            if done:
                done(job, result)
            out.append(result)
        return out
    from hcsp.scene.plugins import plugin_targets

    ctx = multiprocessing.get_context("spawn")
    results: dict[int, R] = {}
    with ProcessPoolExecutor(max_workers=workers, mp_context=ctx, initializer=start_worker,
                             initargs=(plugin_targets(), initializer, tuple(initargs))) as pool:
        futures = {pool.submit(fn, *job): k for k, job in enumerate(jobs)}
        try:
            for fut in as_completed(futures):
                k = futures[fut]
                results[k] = fut.result()
                if done:
                    done(jobs[k], results[k])
        except BaseException:
            pool.shutdown(wait=False, cancel_futures=True)
            raise
    return [results[k] for k in range(len(jobs))]
