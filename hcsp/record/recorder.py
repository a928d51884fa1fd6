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
import pyarrow as pa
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
from hcsp.core.failure_summary import failure_summary
from hcsp.core.search import Planner, RunResult
from hcsp.core.tree import Node, TrajectoryTree
from hcsp.record import schema as S
from hcsp.record.block import Counts, StepBuffer, block_metrics, root_changes
from hcsp.record.columns import (
    SCALARS,
    TEXT_LOG,
    any_column,
    any_columns,
    index,
    offsets_of,
    unit_offsets,
)
from hcsp.record.meta import run_meta
from hcsp.record.node_columns import NodeBlock
from hcsp.record.tree_graph import TreeGraph
from hcsp.record.world3d import world_logger
from hcsp.scene.frames import path_frames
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


class RunRecorder:
    """Records one planning run of ``scene`` to ``path`` (see :mod:`hcsp.record`).

    Args:
        path: the ``.rrd`` file to write (overwritten).
        scene: the loaded scene (its data is embedded for re-running).
        info: the run's parameters.
        flush_every_s: wall seconds between flushes to disk (the most a kill loses).
        world_every_s: wall seconds between sends of the 3-D scene's rows, which are
            buffered meanwhile (a manipulation world is one entity per robot geometry,
            so these sends cost more than a flush's others; the tree and its
            statistics, all that replaying needs, go out at every flush).
        world: also log the 3-D scene.
    """

    def __init__(self, path: str | Path, scene: Scene, info: RunInfo, *,
                 flush_every_s: float = 0.25, world_every_s: float = 2.0,
                 world: bool = True) -> None:
        self.path = Path(path)
        self.scene = scene
        self.info = info
        self.flush_every_s = float(flush_every_s)
        self.world_every_s = float(world_every_s)
        self.rec = rr.RecordingStream(S.APPLICATION_ID, recording_id=f"hcsp-{time.time_ns()}")
        self.rec.save(str(self.path))
        self._world = world_logger(scene) if world else None
        self._graph = TreeGraph()
        self._policy: Any = None
        self._tree: TrajectoryTree | None = None
        self._planning_time = 0.0
        self._selected = -1
        self._last_flush = self._last_world_flush = time.perf_counter()
        self._committed = -1
        self._closed = False
        self._solution_logged = False
        self._committed_t = 0.0
        self._tracked = False
        self._counts = Counts()
        self._steps = StepBuffer()
        self._reset_buffers()
        self._handlers: dict[type, Any] = defaultdict(lambda: self._ignore, {
            NodesLocked: self._on_locked,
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
        self._locks: list[tuple[int, str, tuple[int, ...]]] = []
        self._new_node = -1

    # -- events ---------------------------------------------------------------
    def __call__(self, event: Event) -> None:
        # the three events of every iteration inline (this is the planner's hot path)
        kind = type(event)
        if kind is StepFinished:
            self._add_step(event.iteration, event.elapsed_s)  # type: ignore[attr-defined]
            if time.perf_counter() - self._last_flush >= self.flush_every_s:
                self._flush()
        elif kind is NodeAdded:
            node = event.node  # type: ignore[attr-defined]
            self._nodes.append(node)
            self._new_node = node.id
        elif kind is NodeSelected:
            self._selected = event.selection.node_id  # type: ignore[attr-defined]
        else:
            self._handlers[kind](event)

    def _add_step(self, iteration: int, step_s: float) -> None:
        steps = self._steps
        steps.its.append(iteration)
        steps.selected.append(self._selected)
        steps.new.append(self._new_node)
        steps.step_s.append(step_s)
        changes = self._policy.drain_changes() if self._tracked else None
        if changes is None:
            steps.change_counts.append(-1)
        else:
            steps.change_counts.append(len(changes) // 3)
            steps.changes.extend(changes)
        self._selected = self._new_node = -1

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
        self.rec.log(S.METRICS, rr.SeriesLines(names=list(S.METRIC_NAMES)), static=True)
        self._send_blueprint()
        if self._world is not None:
            self._world.log_static(self.rec)
        self.rec.flush()  # meshes are encoded and written before planning starts

    def _started(self, tree: TrajectoryTree) -> None:
        self._tree = tree
        self._nodes.append(tree.root)
        self._selected, self._new_node = -1, 0
        self._add_step(0, 0.0)
        self._flush()

    def _log_solution(self, path: tuple[int, ...]) -> None:
        if self._solution_logged or self._world is None or self._tree is None:
            return
        self._solution_logged = True
        self._world.log_solution(self.rec, path_frames(self.scene, self._tree, list(path)))

    # -- writing --------------------------------------------------------------
    def _flush(self) -> None:
        """Send the buffers, flush the file, then commit their last iteration."""
        if not len(self._steps):
            return
        rec = self.rec
        block = self._steps.take(self._planning_time)
        self._planning_time = float(block.times[-1])
        nodes = self._nodes
        new = NodeBlock.of(nodes)
        node_its = new.iterations
        node_times = block.times_of(node_its)
        self._graph.add_block(new.ids, new.parents, new.depths, new.failed, new.goal,
                              new.labels)
        if nodes:
            rec.send_columns(S.NODES, indexes=index(node_its, node_times),
                             columns=new.columns())
        if self._world is not None:
            if nodes:
                self._world.add_block(new, node_times)
            if time.perf_counter() - self._last_world_flush >= self.world_every_s:
                self._world.flush(rec)
                self._last_world_flush = time.perf_counter()
        failed = np.flatnonzero(new.failed)
        if len(failed):
            text = [f"node {nodes[k].id} ({'/'.join(nodes[k].action_path)}) failed: "
                    f"{nodes[k].reason}" for k in failed.tolist()]
            unit = unit_offsets(len(failed))
            rec.send_columns(
                S.FAILURES, indexes=index(node_its[failed], node_times[failed]),
                columns=[TEXT_LOG.column("text", pa.array(text), unit),
                         TEXT_LOG.column("level", pa.array(["WARN"] * len(failed)), unit)])
        its = index(block.its, block.times)
        rec.send_columns(S.ITERATIONS, indexes=its, columns=any_columns(
            selected=block.selected, new_node=block.new, step_s=block.step_s,
            changes=block.change_counts))
        changed = np.flatnonzero(block.change_counts > 0)
        if len(changed):  # the raw (node, μ, σ) rows; the reader derives α, β, score, visits
            offsets = offsets_of(block.change_counts[changed])
            rec.send_columns(  # int32 ids, float32 values: what the workbench shows
                S.STATS, indexes=index(block.its[changed], block.times[changed]),
                columns=[any_column("node_id", block.changes[:, 0].astype(np.int32), offsets),
                         any_column("mu", block.changes[:, 1].astype(np.float32), offsets),
                         any_column("sigma", block.changes[:, 2].astype(np.float32),
                                    offsets)])
        first = int(new.ids[0]) if len(new.ids) else len(self._graph)
        metrics = block_metrics(block, first, new.failed, new.depths, root_changes(block),
                                self._counts)
        # one entity, a row of the four series per iteration (named once, in _log_static)
        values = np.column_stack([metrics[name] for name in S.METRIC_NAMES])
        rec.send_columns(S.METRICS, indexes=its, columns=[SCALARS.column(
            "scalars", values.ravel(), offsets_of(np.full(len(values), values.shape[1])))])
        if self._locks:
            for _, _, ids in self._locks:
                self._graph.lock(ids)
            rec.send_columns(
                S.LOCKS,
                indexes=index([k[0] for k in self._locks],
                              block.times_of(np.array([k[0] for k in self._locks]))),
                columns=any_columns(checkpoint=[c for _, c, _ in self._locks],
                                    node_ids=[json.dumps(list(n)) for _, _, n in self._locks]))
        due = [k for k, n in enumerate(metrics["nodes"].astype(int).tolist())
               if self._graph.due(n)]
        if due:
            self._graph.log_snapshots(rec, metrics["nodes"][due].astype(int),
                                      block.its[due], block.times[due])
        last, last_t = int(block.its[-1]), float(block.times[-1])
        # the block goes to the file ahead of anything sent later (rerun keeps the order of
        # a flush and what follows it), so its commit mark, which the next flush writes,
        # never lands before it; not waiting for the write keeps it off the planner's time
        rec.flush(timeout_sec=0.0)
        rec.send_columns(S.COMMITTED, indexes=index([last], [last_t]),
                         columns=any_columns(committed=[last]))
        self._committed, self._committed_t = last, last_t
        self._reset_buffers()
        self._last_flush = time.perf_counter()

    def _log_failure_summary(self) -> None:
        """The tree's failures by action (:mod:`hcsp.core.failure_summary`), a markdown
        table at the last committed iteration."""
        assert self._tree is not None
        values = self._policy.value_arrays() if self._policy is not None else None
        table = failure_summary(self._tree, None if values is None else values[0]).markdown()
        self.rec.send_columns(
            S.FAILURE_SUMMARY, indexes=index([self._committed], [self._committed_t]),
            columns=rr.TextDocument.columns(text=[table], media_type=["text/markdown"]))

    def _send_blueprint(self) -> None:
        import rerun.blueprint as rrb

        accumulate = rrb.VisibleTimeRange(
            S.ITERATION,
            start=rrb.TimeRangeBoundary.infinite(),
            end=rrb.TimeRangeBoundary.cursor_relative(),
        )
        # opens on the iteration timeline, its cursor following the newest data: the whole
        # tree, every failure and the failure summary of the run's last iteration
        self.rec.send_blueprint(rrb.Blueprint(
            rrb.Horizontal(
                rrb.Vertical(
                    rrb.Spatial3DView(origin=S.WORLD, name="world", time_ranges=accumulate),
                    rrb.TextLogView(origin=S.FAILURES, name="failures"),
                    row_shares=[3, 1],
                ),
                rrb.Vertical(
                    rrb.GraphView(origin=S.GRAPH, name="trajectory tree"),
                    rrb.Tabs(
                        rrb.TextDocumentView(origin=S.FAILURE_SUMMARY, name="failure summary"),
                        rrb.TimeSeriesView(origin=S.METRICS, name="metrics"),
                        rrb.TextDocumentView(origin=S.META_SCENE, name="scene"),
                    ),
                    row_shares=[3, 2],
                ),
            ),
            rrb.TimePanel(timeline=S.ITERATION, play_state="following"),
            collapse_panels=False,
        ))

    def close(self, result: RunResult | None = None) -> None:
        """Log the outcome, flush everything and close the file (idempotent)."""
        if self._closed:
            return
        self._closed = True
        if self._tree is not None:
            self._flush()
            if self._world is not None:
                self._world.flush(self.rec)
            self._graph.log_snapshots(self.rec, [len(self._graph)], [self._committed],
                                      [self._committed_t])
            self._log_failure_summary()
            if result is not None:
                self.rec.send_columns(
                    S.RESULT, indexes=index([self._committed], [self._committed_t]),
                    columns=any_columns(
                        solved=[result.solved], stopped_by=[result.stopped_by],
                        iterations=[result.iterations], planning_time_s=[result.planning_time_s],
                        solution=[json.dumps(list(result.solution))]))
        self.rec.flush()
        self.rec.disconnect()

    def __enter__(self) -> RunRecorder:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
