"""Parallel search across processes and machines (thesis §7.1.1).

Modules need only exchange start and goal states, so expansions — sample an
intermediate state, plan the edge to it — run elsewhere while the tree, the
policy and the observers stay in one driver:

* :mod:`hcsp.parallel.jobs`: an expansion as plain data
  (:class:`ExpansionJob` -> :class:`ExpansionOutcome`), run by
  :func:`run_job` in whichever process has built the scene;
* :mod:`hcsp.parallel.backend`: what a backend does (worker slots, a queue,
  crashes and per-expansion timeouts cost one expansion);
  :mod:`hcsp.parallel.local` (spawned local processes, ``--workers N``) and
  :mod:`hcsp.parallel.ray_backend` (Ray actors, locally or on a cluster,
  ``--ray [ADDRESS]``);
* :mod:`hcsp.parallel.driver`: the :class:`Driver` protocol, its
  :class:`DriverResult` and the one loop :func:`run_driver`;
* the two schedules: :mod:`hcsp.parallel.shortening_driver`
  (:class:`ShorteningDriver`: the sequential tree, shortening on idle workers,
  long iterations speculated to fail, :mod:`hcsp.parallel.speculation`) and
  :mod:`hcsp.parallel.tree_driver` (:class:`TreeDriver`: one shared tree, k
  expansions in flight);
* :mod:`hcsp.parallel.factory`: :func:`make_driver`, which every user calls,
  and :func:`default_mode`, the schedule ``--workers N`` picks.

Nothing here is imported by the core; ray is imported only by the Ray backend.
"""

from hcsp.parallel.backend import Backend, BackendError
from hcsp.parallel.driver import (
    Driver,
    DriverResult,
    EdgeShortened,
    ExpansionAbandoned,
    ExpansionDispatched,
    Stop,
    run_driver,
)
from hcsp.parallel.factory import MODES, Schedule, default_mode, make_driver, scene_driver
from hcsp.parallel.jobs import (
    FAULT_ENV,
    ExpansionJob,
    ExpansionOutcome,
    SceneSpec,
    decode_state,
    encode_state,
    run_job,
    worker_scene,
)
from hcsp.parallel.local import LocalBackend
from hcsp.parallel.shortening_driver import ShorteningDriver
from hcsp.parallel.tree_driver import TreeDriver

__all__ = [
    "FAULT_ENV",
    "MODES",
    "Backend",
    "BackendError",
    "Driver",
    "DriverResult",
    "EdgeShortened",
    "ExpansionAbandoned",
    "ExpansionDispatched",
    "ExpansionJob",
    "ExpansionOutcome",
    "LocalBackend",
    "SceneSpec",
    "Schedule",
    "ShorteningDriver",
    "Stop",
    "TreeDriver",
    "decode_state",
    "default_mode",
    "encode_state",
    "make_driver",
    "run_driver",
    "run_job",
    "scene_driver",
    "worker_scene",
]
