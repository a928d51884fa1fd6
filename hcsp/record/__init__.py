"""Rerun recordings of planning runs: write (:class:`RunRecorder`), read back
(:func:`load_run`), re-check (:func:`check_run`).

A recording is a ``.rrd`` file written through rerun-sdk (the version pinned
in ``pyproject.toml``). Everything is logged on two timelines, ``iteration``
(sequence; the root is iteration 0) and ``planning_time`` (duration: the
planner's own accumulated time, s); the solution is also laid out on a
``solution_time`` timeline (s along the solution's trajectories). Entities:

====================  ==========================================================
``meta/run``          static JSON: format, scene file text, seed, strategy,
                      budget, package versions — enough to re-run it
``meta/scene``        static: the scene file's text, for reading in the viewer
``tree/nodes``        one row per node at its iteration: id, parent, depth,
                      status, action path, reason, goal, expandable, can grow,
                      state (layout text + float64 values + facts JSON),
                      trajectory (group, virtual, duration, shape, float64
                      values), planning time (:mod:`hcsp.record.state_codec`)
``tree/graph``        ``GraphNodes``/``GraphEdges`` with status colours and a
                      layered 2-D layout (x = depth), snapshots of the whole tree
``tree/stats``        per iteration, the policy's changes as it made them: node,
                      μ, σ (float32); the reader derives α, β, score and visits
                      (:mod:`hcsp.record.recorded_stats`)
``tree/locks``        nodes a checkpoint froze
``run/iterations``    per iteration: selected node, new node, step time, number
                      of ``tree/stats`` changes (−1: a policy without values)
``run/committed``     the last iteration whose data is completely on disk
``run/result``        at the end: solved, stopped by, solution
``log/failures``      ``TextLog`` per failed edge, with its reason
``metrics``           ``Scalars``, one row of four named series per iteration:
                      nodes, failed, best depth, root success
``world/*``           the 3-D scene: static geometry, the robot and objects at
                      each new state, the samples so far, the solution
====================  ==========================================================

Rows reach the file in blocks; after each block is flushed to disk the
recorder logs ``run/committed`` (written with the next block), so a file cut
short (a killed run, a truncated copy) reads back up to its last committed
iteration and no further. The ``world/*`` rows of new states, which only the
viewer shows, are buffered longer (``world_every_s``, 2 s) and sent at close.
"""

from hcsp.record.errors import RecordingError
from hcsp.record.reader import RecordedRun, load_run
from hcsp.record.recorder import RunRecorder

__all__ = ["RecordedRun", "RecordingError", "RunRecorder", "load_run"]
