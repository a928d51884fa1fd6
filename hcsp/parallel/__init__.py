"""Parallel search across processes and machines (thesis §7.1.1).

Modules need only exchange start and goal states, so expansions — sample an
intermediate state, plan the edge to it — run elsewhere while the tree, the
policy and the observers stay in one driver:

* :mod:`hcsp.parallel.jobs`: an expansion as plain data
  (:class:`ExpansionJob` -> :class:`ExpansionOutcome`), run by
  :func:`run_job` in whichever process has built the scene;
* :mod:`hcsp.parallel.backend`: what a backend does (worker slots, a queue,
  crashes and per-expansion timeouts cost one expansion);
* :mod:`hcsp.parallel.local`: spawned local processes (``--workers N``);
* :mod:`hcsp.parallel.ray_backend`: Ray actors, locally or on a cluster
  (``--ray [ADDRESS]``);
* :mod:`hcsp.parallel.driver`: :class:`ParallelPlanner`, k expansions in
  flight with pending counts (MCTS's virtual visit or loss), folded as they
  arrive or, deterministically, in dispatch order;
* :mod:`hcsp.parallel.pipeline`: :class:`PipelinedPlanner`, the sequential
  planner's own tree with its dive overlapped (speculative child expansions
  started from samples, kept when the policy chooses them);
* :mod:`hcsp.parallel.refine`: :class:`RefiningPlanner`, the sequential
  search on one worker and the path shortenings it defers on the idle ones
  (the sequential tree and trajectories), speculating past long iterations;
* :mod:`hcsp.parallel.speculation`: :class:`Speculation`, the search grown
  past an iteration still running as if it failed — settled when it does,
  rewound when it does not;
* :mod:`hcsp.parallel.roots`: :class:`IndependentTrees`, T independent
  trees on the shared workers, the first to solve reported (root
  parallelization, ``--trees T``).

Nothing here is imported by the core; ray is imported only by the Ray backend.
"""

from hcsp.parallel.backend import Backend, BackendError
from hcsp.parallel.driver import (
    ExpansionAbandoned,
    ExpansionDispatched,
    ParallelPlanner,
    ParallelRunResult,
    parallel_planner,
)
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
from hcsp.parallel.pipeline import PipelinedPlanner, PipelinedRunResult
from hcsp.parallel.refine import EdgeRefined, RefiningPlanner, RefiningRunResult
from hcsp.parallel.roots import IndependentTrees, IndependentTreesResult, independent_trees
from hcsp.parallel.speculation import Speculation

__all__ = [
    "FAULT_ENV",
    "Backend",
    "BackendError",
    "EdgeRefined",
    "ExpansionAbandoned",
    "ExpansionDispatched",
    "ExpansionJob",
    "ExpansionOutcome",
    "IndependentTrees",
    "IndependentTreesResult",
    "LocalBackend",
    "ParallelPlanner",
    "ParallelRunResult",
    "PipelinedPlanner",
    "PipelinedRunResult",
    "RefiningPlanner",
    "RefiningRunResult",
    "SceneSpec",
    "Speculation",
    "decode_state",
    "encode_state",
    "independent_trees",
    "parallel_planner",
    "run_job",
    "worker_scene",
]
