"""Reading a recorded run back: :func:`load_run` and :class:`RecordedRun`.

The file is read with rerun's own reader (:class:`rerun.chunk.RrdReader`)
after :func:`hcsp.record.rrd_file.inspect_rrd` has checked what it is. Only
rows of iterations up to the last ``run/committed`` one count, so a file cut
short replays exactly its complete iterations.
"""

from __future__ import annotations

import json
import os
import tempfile
import warnings
from collections import defaultdict
from collections.abc import Iterator
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from hcsp.core.failure_summary import failure_summary
from hcsp.core.state import State
from hcsp.core.trajectory import Trajectory
from hcsp.core.tree import EdgeStatus, TrajectoryTree
from hcsp.record import schema as S
from hcsp.record.errors import RecordingError
from hcsp.record.recorded_stats import derive_stats
from hcsp.record.rrd_file import RrdLayout, inspect_rrd, version_text
from hcsp.record.state_codec import TRAJECTORY_COLUMNS, decode_state, decode_trajectory


@dataclass(frozen=True)
class NodeRecord:
    """One recorded node (see :class:`hcsp.core.tree.Node` for the fields' meaning)."""

    id: int
    parent: int
    depth: int
    status: str
    action_path: tuple[str, ...]
    reason: str
    is_goal: bool
    expandable: bool
    can_grow: bool
    state_layout: str
    state_values: tuple[float, ...]
    state_extra: str
    trajectory_fields: tuple[Any, ...]
    planning_time_s: float
    iteration: int

    def signature(self) -> tuple:
        """As :meth:`hcsp.core.tree.Node.signature`."""
        parent = None if self.parent < 0 else self.parent
        return (self.id, parent, self.status, self.action_path, self.state().digest(),
                self.reason, self.is_goal)

    def state(self) -> State:
        return decode_state(self.state_layout, self.state_values, self.state_extra)

    def trajectory(self) -> Trajectory | None:
        """The edge's trajectory (from ``trajectory_fields``: group, virtual, duration,
        rows, columns, values as :mod:`hcsp.record.state_codec` writes them)."""
        return decode_trajectory(*self.trajectory_fields)


@dataclass
class RecordedRun:
    """A run read back from a ``.rrd`` file.

    Attributes:
        path: the file.
        meta: the ``meta/run`` record (scene text, seed, strategy, versions…).
        nodes: every node of the complete iterations, by id.
        committed: the last complete iteration.
        result: the run's outcome (solved, stopped_by, iterations,
            planning_time_s, solution), None when the recording stops early.
        layout: what the file check found (size, version, truncation).
        selections: iteration -> the node the policy selected (−1: none).
        planning_time: iteration -> the planner's accumulated time (s).
        stats: iteration -> statistics columns of the nodes that changed.
        locks: (iteration, node ids) of each checkpoint lock.
    """

    path: str
    meta: dict[str, Any]
    nodes: list[NodeRecord]
    committed: int
    result: dict[str, Any] | None
    layout: RrdLayout
    selections: dict[int, int] = field(default_factory=dict)
    planning_time: dict[int, float] = field(default_factory=dict)
    stats: dict[int, dict[str, np.ndarray]] = field(default_factory=dict)
    locks: list[tuple[int, tuple[int, ...]]] = field(default_factory=list)

    @property
    def complete(self) -> bool:
        """The run finished and its whole record is in the file."""
        return self.result is not None and not self.layout.truncated

    @property
    def iterations(self) -> int:
        return self.committed

    def why_incomplete(self) -> str:
        """One sentence on how the recording ends early ("" when complete)."""
        if self.complete:
            return ""
        if self.layout.truncated:
            how = f"the file is truncated ({self.layout.size} bytes, cut inside a message)"
        else:
            how = "the run did not finish recording (killed or crashed)"
        return f"{how}; it replays up to iteration {self.committed}, its last complete one"

    def nodes_at(self, iteration: int | None = None) -> list[NodeRecord]:
        """The nodes that existed after ``iteration`` (None: the last complete one)."""
        n = self.committed if iteration is None else min(int(iteration), self.committed)
        return [r for r in self.nodes if r.iteration <= n]

    def signature(self, iteration: int | None = None) -> list[tuple]:
        return [r.signature() for r in self.nodes_at(iteration)]

    def tree_at(self, iteration: int | None = None) -> TrajectoryTree:
        """The trajectory tree as it was after ``iteration`` (None: the last complete one).

        Nodes carry their recorded state, trajectory, status, reason, timing,
        selection counts and locks; they have no options (nothing can grow a
        replayed tree).
        """
        n = self.committed if iteration is None else min(int(iteration), self.committed)
        records = self.nodes_at(n)
        root = records[0]
        tree = TrajectoryTree(root.state(), options=(), is_goal=root.is_goal)
        for r in records[1:]:
            tree.add_child(
                r.parent, state=r.state(), status=EdgeStatus(r.status),
                trajectory=r.trajectory(), action_path=r.action_path, reason=r.reason,
                planning_time_s=r.planning_time_s, iteration=r.iteration, is_goal=r.is_goal,
            )
        for it, sel in self.selections.items():
            if it <= n and 0 <= sel < len(tree):
                tree[sel].times_selected += 1
        for it, ids in self.locks:
            if it <= n:
                for i in ids:
                    if i < len(tree):
                        tree[i].locked = True
        return tree

    def stats_at(self, iteration: int | None = None) -> dict[str, np.ndarray]:
        """Every node's latest statistics (α, β, μ, σ, score, visits) after ``iteration``,
        arrays indexed by node id (NaN where never logged)."""
        n = self.committed if iteration is None else min(int(iteration), self.committed)
        size = len(self.nodes_at(n))
        out = {c: np.full(size, np.nan) for c in S.STAT_COLUMNS if c != "node_id"}
        for it in sorted(k for k in self.stats if k <= n):
            cols = self.stats[it]
            ids = cols["node_id"].astype(int)
            keep = ids < size
            for c in out:
                out[c][ids[keep]] = cols[c][keep]
        return out

    def summary(self, iteration: int | None = None) -> dict[str, Any]:
        """Counts of the tree after ``iteration`` (None: the last complete one)."""
        tree = self.tree_at(iteration)
        counts = tree.edges_by_status()
        solution = tree.solution()
        mu = self.stats_at(iteration)["mu"]
        return {
            "iteration": self.committed if iteration is None else min(iteration, self.committed),
            "nodes": len(tree),
            "edges": len(tree) - 1,
            "succeeded": counts[EdgeStatus.SUCCEEDED],
            "failed": counts[EdgeStatus.FAILED],
            "solved": tree.solved,
            "solution": solution,
            "solution_steps": max(len(solution) - 1, 0),
            # the policy's estimates from the recorded μ (none when it logged no values)
            "failure_summary": failure_summary(
                tree, mu if np.isfinite(mu).any() else None).to_json(),
        }


#: the entities the reader decodes (the 3-D scene and graph snapshots are for the viewer).
_READ = (S.META_RUN, S.NODES, S.ITERATIONS, S.COMMITTED, S.STATS, S.LOCKS, S.RESULT)


def _columns(batch: Any) -> dict[str, list]:
    """Column name -> Python values; times (durations, timestamps) as integer nanoseconds."""
    import pyarrow as pa

    out = {}
    for name in batch.schema.names:
        column = batch.column(name)
        if pa.types.is_duration(column.type) or pa.types.is_timestamp(column.type):
            column = column.cast(pa.int64())
        out[name] = column.to_pylist()
    return out


def _one(values: list) -> list:
    """Unit batches (one value per row) to plain values."""
    return [v[0] if isinstance(v, list) and v else v for v in values]


def _read_chunks(path: str) -> Iterator[Any]:
    import rerun.chunk as rrc

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # "no footer": a killed run's file; handled below
        reader = rrc.RrdReader(path)
        yield from reader.stream()


def _entity_rows(path: str) -> tuple[dict[str, dict[str, list]], set[str]]:
    """Rows of every entity in the file: entity -> column -> values (chunks concatenated)."""
    rows: dict[str, dict[str, list]] = defaultdict(lambda: defaultdict(list))
    for chunk in _read_chunks(path):
        entity = chunk.entity_path.lstrip("/")
        if entity not in _READ:
            rows.setdefault(entity, defaultdict(list))
            continue
        for name, values in _columns(chunk.to_record_batch()).items():
            rows[entity][name].extend(values)
    return rows, set(rows)


def _read_rows(name: str, layout: RrdLayout) -> dict[str, dict[str, list]]:
    source, tmp = name, None
    try:
        if layout.truncated:
            fd, tmp = tempfile.mkstemp(suffix=".rrd")
            with open(name, "rb") as src, os.fdopen(fd, "wb") as dst:
                dst.write(src.read(layout.complete_bytes))
            source = tmp
        try:
            rows, _ = _entity_rows(source)
        except (RuntimeError, ValueError, OSError) as exc:
            first = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
            first = first.replace(f"Failed to read RRD file at {source}: ", "")
            raise RecordingError(name, f"corrupt Rerun file: {first}") from None
        return rows
    finally:
        if tmp is not None:
            os.unlink(tmp)


def _meta(name: str, rows: dict[str, dict[str, list]]) -> dict[str, Any]:
    texts = rows.get(S.META_RUN, {}).get("TextDocument:text")
    if not texts:
        others = ", ".join(sorted(rows)[:4]) or "nothing"
        raise RecordingError(name, f"not an hcsp planning run (no {S.META_RUN} record; "
                                   f"it holds {others})")
    try:
        meta = json.loads(_one(texts)[-1])
    except (json.JSONDecodeError, TypeError):
        raise RecordingError(name, f"corrupt {S.META_RUN} record (not JSON)") from None
    if not isinstance(meta, dict) or meta.get("format") != S.FORMAT:
        raise RecordingError(name, f"not an hcsp planning run ({S.META_RUN} is not {S.FORMAT})")
    if meta.get("format_version") != S.FORMAT_VERSION:
        raise RecordingError(name, f"hcsp run format {meta.get('format_version')}; this hcsp "
                                   f"reads format {S.FORMAT_VERSION}")
    return meta


def load_run(path: str | os.PathLike[str]) -> RecordedRun:
    """Read a recorded run (complete, killed or truncated).

    Raises:
        RecordingError: missing, not a Rerun file, another Rerun version,
            corrupt, not an hcsp run, or holding no complete iteration.
    """
    name = os.fspath(path)
    layout = inspect_rrd(name)
    rows = _read_rows(name, layout)
    meta = _meta(name, rows)
    committed_rows = rows.get(S.COMMITTED, {})
    marks = _one(committed_rows.get("committed", []))
    if not marks:
        raise RecordingError(name, "holds no complete iteration (the run stopped at once)")
    committed = int(max(marks))
    try:
        return _assemble(name, meta, rows, committed, layout)
    except (KeyError, TypeError, ValueError, IndexError, json.JSONDecodeError) as exc:
        raise RecordingError(name, f"corrupt hcsp run record ({type(exc).__name__}: {exc})") \
            from None


def _assemble(name: str, meta: dict[str, Any], rows: dict[str, dict[str, list]],
              committed: int, layout: RrdLayout) -> RecordedRun:
    node_rows = rows.get(S.NODES, {})
    its = node_rows.get(S.ITERATION, [])
    cols = {c: node_rows.get(c, []) if c in S.NODE_LIST_COLUMNS else _one(node_rows.get(c, []))
            for c in S.NODE_COLUMNS}
    trajectory = [cols[c] for c in TRAJECTORY_COLUMNS]
    by_id: dict[int, NodeRecord] = {}
    for k, it in enumerate(its):
        if it > committed:
            continue
        rec = NodeRecord(
            id=int(cols["node_id"][k]), parent=int(cols["parent"][k]), depth=int(cols["depth"][k]),
            status=str(cols["status"][k]), action_path=_path(cols["action_path"][k]),
            reason=str(cols["reason"][k]), is_goal=bool(cols["is_goal"][k]),
            expandable=bool(cols["expandable"][k]), can_grow=bool(cols["can_grow"][k]),
            state_layout=str(cols["state_layout"][k]),
            state_values=tuple(cols["state_values"][k]),
            state_extra=str(cols["state_extra"][k]),
            trajectory_fields=tuple(c[k] for c in trajectory),
            planning_time_s=float(cols["planning_time_s"][k]), iteration=int(it),
        )
        by_id[rec.id] = rec
    nodes = [by_id[i] for i in sorted(by_id)]
    if not nodes or [r.id for r in nodes] != list(range(len(nodes))):
        raise RecordingError(name, "corrupt hcsp run record: node ids are not 0..n-1")
    run = RecordedRun(path=name, meta=meta, nodes=nodes, committed=committed, result=None,
                      layout=layout)
    it_rows = rows.get(S.ITERATIONS, {})
    for it, sel in zip(it_rows.get(S.ITERATION, []), _one(it_rows.get("selected", [])),
                       strict=True):
        if it <= committed:
            run.selections[int(it)] = int(sel)
    for entity in (S.ITERATIONS, S.COMMITTED):
        for it, t in zip(rows.get(entity, {}).get(S.ITERATION, []),
                         rows.get(entity, {}).get(S.PLANNING_TIME, []), strict=True):
            if it <= committed:
                run.planning_time[int(it)] = _seconds(t)
    lock_rows = rows.get(S.LOCKS, {})
    for it, ids in zip(lock_rows.get(S.ITERATION, []), _one(lock_rows.get("node_ids", [])),
                       strict=True):
        if it <= committed:
            run.locks.append((int(it), tuple(json.loads(ids))))
    run.stats = derive_stats(it_rows, rows.get(S.STATS, {}), nodes, run.locks, committed)
    result_rows = rows.get(S.RESULT, {})
    if result_rows.get(S.ITERATION) and max(result_rows[S.ITERATION]) <= committed:
        run.result = {
            "solved": bool(_one(result_rows["solved"])[-1]),
            "stopped_by": str(_one(result_rows["stopped_by"])[-1]),
            "iterations": int(_one(result_rows["iterations"])[-1]),
            "planning_time_s": float(_one(result_rows["planning_time_s"])[-1]),
            "solution": json.loads(_one(result_rows["solution"])[-1]),
        }
    return run


def _path(text: str) -> tuple[str, ...]:
    return tuple(text.split(S.PATH_SEPARATOR)) if text else ()


def _seconds(value: Any) -> float:
    """A duration column's value (integer nanoseconds) in seconds."""
    return float(value) / 1e9


def describe_version(run: RecordedRun) -> str:
    """``Rerun 0.41.0, hcsp 0.1.0`` for the summary."""
    hcsp_version = run.meta.get("versions", {}).get("hcsp", "?")
    return f"Rerun {version_text(run.layout.version)}, hcsp {hcsp_version}"
