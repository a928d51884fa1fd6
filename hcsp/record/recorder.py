"""The recorder: an observer of the planner's events that writes a run to a ``.rrd`` file.

Use::

    recorder = RunRecorder("run.rrd", scene, RunInfo(strategy="mcts", seed=0, budget=2000))
    planner = scene.planner(strategy="mcts", seed=0)
    recorder.attach(planner)
    result = planner.run(budget=2000)
    recorder.close(result)

The hot path (one call per event) only appends to buffers; every
``flush_every_s`` seconds of wall time the buffers go to the file as columns
(``send_columns``), the stream is flushed to disk and ``run/committed`` names
the last iteration now complete on disk. The entity layout is described in
:mod:`hcsp.record`.
"""

from __future__ import annotations

import json
import time
from collections import defaultdict
from collections.abc import Sequence
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import rerun as rr

from hcsp.core.events import (
    Event,
    NodeAdded,
    NodeSelected,
    NodesLocked,
    SearchStarted,
    SolutionFound,
    StepFinished,
)
from hcsp.core.search import Planner, RunResult
from hcsp.core.tree import Node, TrajectoryTree
from hcsp.record import schema as S
from hcsp.record.block import Block, Counts, block_metrics, block_stats
from hcsp.record.meta import run_meta
from hcsp.record.state_codec import encode_state, encode_trajectory
from hcsp.record.tree_graph import TreeGraph
from hcsp.record.world3d import world_logger
from hcsp.scene.loader import Scene


@dataclass(frozen=True)
class RunInfo:
    """How the run was asked for: enough, with the scene, to run it again.

    Attributes:
        strategy: the search strategy's name.
        seed: the planner's seed.
        budget: the iteration budget (None: none).
        time_limit: the planning time limit in seconds (None: none).
        until_solved: the run stops at its first solution.
        command: the command line that made the recording, if any.
    """

    strategy: str
    seed: int
    budget: int | None = None
    time_limit: float | None = None
    until_solved: bool = True
    command: Sequence[str] = field(default=())


def _any_columns(**columns: Any) -> Any:
    """``rr.AnyValues.columns`` from arrow arrays (rerun converts other inputs per element)."""
    import pyarrow as pa

    return rr.AnyValues.columns(**{k: pa.array(v) for k, v in columns.items()})


def node_columns(nodes: Sequence[Node]) -> Any:
    """The ``tree/nodes`` columns of ``nodes`` (one row each; states as in :mod:`.state_codec`)."""
    sep = S.PATH_SEPARATOR
    rows = [
        (n.id, -1 if n.parent is None else n.parent, n.depth, n.status.value,
         sep.join(n.action_path), n.reason, n.is_goal, n.expandable, *encode_state(n.state),
         encode_trajectory(n.trajectory), n.planning_time_s)
        for n in nodes
    ]
    return _any_columns(**dict(zip(S.NODE_COLUMNS, map(list, zip(*rows, strict=True)),
                                   strict=True)))


class RunRecorder:
    """Records one planning run of ``scene`` to ``path`` (see :mod:`hcsp.record`).

    Args:
        path: the ``.rrd`` file to write (overwritten).
        scene: the loaded scene (its data is embedded for re-running).
        info: the run's parameters.
        flush_every_s: wall seconds between flushes to disk (the most a kill loses).
        world: also log the 3-D scene.
    """

    def __init__(self, path: str | Path, scene: Scene, info: RunInfo, *,
                 flush_every_s: float = 0.25, world: bool = True) -> None:
        self.path = Path(path)
        self.scene = scene
        self.info = info
        self.flush_every_s = float(flush_every_s)
        self.rec = rr.RecordingStream(S.APPLICATION_ID, recording_id=f"hcsp-{time.time_ns()}")
        self.rec.save(str(self.path))
        self._world = world_logger(scene) if world else None
        self._graph = TreeGraph()
        self._policy: Any = None
        self._tree: TrajectoryTree | None = None
        self._planning_time = 0.0
        self._selected = -1
        self._last_flush = time.perf_counter()
        self._committed = -1
        self._closed = False
        self._solution_logged = False
        self._committed_t = 0.0
        self._tracked = False
        self._counts = Counts()
        self._reset_buffers()
        self._handlers: dict[type, Any] = defaultdict(lambda: self._ignore, {
            StepFinished: self._on_step, NodeAdded: self._on_node,
            NodeSelected: self._on_selected, NodesLocked: self._on_locked,
            SolutionFound: self._on_solution, SearchStarted: self._on_started,
        })
        self._log_static()

    # -- wiring ---------------------------------------------------------------
    def attach(self, planner: Planner) -> RunRecorder:
        """Subscribe to ``planner``'s events and read its policy's statistics."""
        self._policy = planner.policy
        self._tracked = bool(planner.policy.track_changes())
        planner.subscribe(self)
        return self

    def _reset_buffers(self) -> None:
        self._nodes: list[Node] = []
        self._node_its: list[int] = []
        # per iteration (parallel lists, so the GC has no container per step to track)
        self._step_its: list[int] = []
        self._step_times: list[float] = []
        self._step_selected: list[int] = []
        self._step_new: list[int] = []
        self._step_s: list[float] = []
        self._change_counts: list[int] = []  # triples of _changes per step (-1: untracked)
        self._changes: list[float] = []
        self._locks: list[tuple[int, str, tuple[int, ...]]] = []
        self._new_node = -1

    # -- events ---------------------------------------------------------------
    def __call__(self, event: Event) -> None:
        self._handlers[type(event)](event)

    def _on_step(self, event: StepFinished) -> None:
        self._planning_time += event.elapsed_s
        self._add_step(event.iteration, self._planning_time, event.elapsed_s)
        self._selected = self._new_node = -1
        if time.perf_counter() - self._last_flush >= self.flush_every_s:
            self._flush()

    def _add_step(self, iteration: int, planning_time: float, step_s: float) -> None:
        self._step_its.append(iteration)
        self._step_times.append(planning_time)
        self._step_selected.append(self._selected)
        self._step_new.append(self._new_node)
        self._step_s.append(step_s)
        changes = self._policy.drain_changes() if self._tracked else None
        if changes is None:
            self._change_counts.append(-1)
        else:
            self._change_counts.append(len(changes) // 3)
            self._changes += changes

    def _on_node(self, event: NodeAdded) -> None:
        self._nodes.append(event.node)
        self._node_its.append(event.iteration)
        self._new_node = event.node.id

    def _on_selected(self, event: NodeSelected) -> None:
        self._selected = event.selection.node_id

    def _on_locked(self, event: NodesLocked) -> None:
        self._locks.append((event.iteration, event.checkpoint, event.node_ids))

    def _on_solution(self, event: SolutionFound) -> None:
        self._log_solution(event.path)

    def _on_started(self, event: SearchStarted) -> None:
        self._started(event.tree)

    def _ignore(self, event: Event) -> None:
        pass

    def _log_static(self) -> None:
        """What never changes: the run's description, the viewer layout, the scene's geometry."""
        meta = run_meta(self.scene, asdict(self.info))
        self.rec.log(S.META_RUN, rr.TextDocument(json.dumps(meta), media_type="text/plain"),
                     static=True)
        self.rec.log(S.META_SCENE, rr.TextDocument(meta["scene_text"], media_type="text/plain"),
                     static=True)
        self._send_blueprint()
        if self._world is not None:
            self._world.log_static(self.rec)
        self.rec.flush()  # meshes are encoded and written before planning starts

    def _started(self, tree: TrajectoryTree) -> None:
        self._tree = tree
        self._nodes.append(tree.root)
        self._node_its.append(0)
        self._selected, self._new_node = -1, 0
        self._add_step(0, 0.0, 0.0)
        self._new_node = -1
        self._flush()

    def _log_solution(self, path: tuple[int, ...]) -> None:
        if self._solution_logged or self._world is None or self._tree is None:
            return
        self._solution_logged = True
        from hcsp.scene.frames import path_frames

        self._world.log_solution(self.rec, path_frames(self.scene, self._tree, list(path)))

    # -- writing --------------------------------------------------------------
    @staticmethod
    def _index(its: Sequence[int], seconds: Sequence[float]) -> list[rr.TimeColumn]:
        nanos = np.round(np.asarray(seconds, dtype=float) * 1e9).astype("timedelta64[ns]")
        return [
            rr.TimeColumn(S.ITERATION, sequence=np.asarray(its, dtype=np.int64)),
            rr.TimeColumn(S.PLANNING_TIME, duration=nanos),
        ]

    def _flush(self) -> None:
        """Send the buffers, flush the file, then commit their last iteration."""
        if not self._step_its:
            return
        rec = self.rec
        block = Block.from_lists(self._step_its, self._step_times, self._step_selected,
                                 self._step_new, self._step_s, self._change_counts,
                                 self._changes)
        times = dict(zip(self._step_its, self._step_times, strict=True))
        nodes = self._nodes
        node_its = self._node_its
        node_times = [times[it] for it in node_its]
        for node in nodes:
            self._graph.add(node)
        if nodes:
            rec.send_columns(S.NODES, indexes=self._index(node_its, node_times),
                             columns=node_columns(nodes))
        if self._world is not None:
            for it, node in zip(node_its, nodes, strict=True):
                self._world.add_state(it, node)
            self._world.flush(rec, times)
        failed = [(it, t, n) for it, t, n in zip(node_its, node_times, nodes, strict=True)
                  if n.failed]
        if failed:
            rec.send_columns(
                S.FAILURES, indexes=self._index([f[0] for f in failed], [f[1] for f in failed]),
                columns=rr.TextLog.columns(
                    text=[f"node {n.id} ({'/'.join(n.action_path)}) failed: {n.reason}"
                          for _, _, n in failed],
                    level=["WARN"] * len(failed)))
        index = self._index(block.its, block.times)
        rec.send_columns(S.ITERATIONS, indexes=index, columns=_any_columns(
            selected=block.selected, new_node=block.new, step_s=block.step_s))
        self._counts.add_nodes(nodes, [(it, ids) for it, _, ids in self._locks])
        stats = block_stats(block, np.asarray(self._graph.parents, dtype=np.int64), self._counts)
        if len(stats.steps):
            cols = stats.columns
            rec.send_columns(
                S.STATS, indexes=self._index(block.its[stats.steps], block.times[stats.steps]),
                columns=_any_columns(
                    node_id=cols["node_id"].astype(np.int32),
                    **{k: v.astype(np.float32) for k, v in cols.items() if k != "node_id"},
                ).partition(stats.lengths))
        metrics = block_metrics(block, {n.id: n for n in nodes}, stats.root_mu, self._counts)
        for name, values in metrics.items():
            rec.send_columns(f"{S.METRICS}/{name}", indexes=index,
                             columns=rr.Scalars.columns(scalars=values))
        if self._locks:
            for _, _, ids in self._locks:
                self._graph.lock(ids)
            rec.send_columns(
                S.LOCKS,
                indexes=self._index([k[0] for k in self._locks],
                                    [times.get(k[0], self._planning_time) for k in self._locks]),
                columns=_any_columns(checkpoint=[c for _, c, _ in self._locks],
                                     node_ids=[json.dumps(list(n)) for _, _, n in self._locks]))
        for it, t, n in zip(block.its.tolist(), block.times.tolist(),
                            metrics["nodes"].astype(int).tolist(), strict=True):
            if self._graph.due(n):
                self._graph.log_snapshot(rec, n, it, t)
        last, last_t = int(block.its[-1]), float(block.times[-1])
        rec.flush()  # the block is on disk; its commit mark goes out with the next flush
        rec.send_columns(S.COMMITTED, indexes=self._index([last], [last_t]),
                         columns=_any_columns(committed=[last]))
        self._committed, self._committed_t = last, last_t
        self._reset_buffers()
        self._last_flush = time.perf_counter()

    def _send_blueprint(self) -> None:
        import rerun.blueprint as rrb

        accumulate = rrb.VisibleTimeRange(
            S.ITERATION,
            start=rrb.TimeRangeBoundary.infinite(),
            end=rrb.TimeRangeBoundary.cursor_relative(),
        )
        self.rec.send_blueprint(rrb.Blueprint(
            rrb.Horizontal(
                rrb.Vertical(
                    rrb.Spatial3DView(origin=S.WORLD, name="world", time_ranges=accumulate),
                    rrb.TextLogView(origin=S.FAILURES, name="failures"),
                    row_shares=[3, 1],
                ),
                rrb.Vertical(
                    rrb.GraphView(origin=S.GRAPH, name="trajectory tree"),
                    rrb.TimeSeriesView(origin=S.METRICS, name="metrics"),
                    rrb.TextDocumentView(origin=S.META_SCENE, name="scene"),
                    row_shares=[3, 2, 1],
                ),
            ),
            collapse_panels=False,
        ))

    def close(self, result: RunResult | None = None) -> None:
        """Log the outcome, flush everything and close the file (idempotent)."""
        if self._closed:
            return
        self._closed = True
        if self._tree is not None:
            self._flush()
            n = len(self._tree)
            self._graph.log_snapshot(self.rec, n, self._committed, self._committed_t)
            if result is not None:
                self.rec.send_columns(
                    S.RESULT, indexes=self._index([self._committed], [self._committed_t]),
                    columns=_any_columns(
                        solved=[result.solved], stopped_by=[result.stopped_by],
                        iterations=[result.iterations], planning_time_s=[result.planning_time_s],
                        solution=[json.dumps(list(result.solution))]))
            self.rec.flush()
        self.rec.flush()
        self.rec.disconnect()

    def __enter__(self) -> RunRecorder:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
