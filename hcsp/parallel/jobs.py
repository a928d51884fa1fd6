"""One expansion as a job of plain data, run in whatever process holds the scene.

Thesis §7.1.1: modules need only exchange start and goal states, so an
expansion — GENERATEINTERMEDIATESTATES then RUNPRIMITIVEPLANNER, step 3 of
:meth:`hcsp.core.search.Planner.step` — can run away from the tree. An
:class:`ExpansionJob` holds everything it needs as plain data:

* the source state (:func:`encode_state`: arrays, strings, tuples);
* the primitive: its position in ``root.walk()`` of the scene's hierarchy
  (``action_index``, exact whatever the names) with its action path for
  reading and checking;
* the iteration's generator state *after* the driver drew the option
  (``rng.bit_generator.state``, a dict of ints), so the sample and the plan
  draw exactly what they would in-process;
* the scene's key (:class:`SceneSpec`: the scene's data and source path).

:func:`run_job` turns it into an :class:`ExpansionOutcome` — the sampled
target, the state reached, the trajectory, or the failure and its reason —
with the same :func:`~hcsp.core.search.expand_option` the in-process planner
calls, so a job gives bit for bit what the planner would have computed. The
tree, the policy and the observers never leave the driver.

A worker process loads each scene once (:func:`worker_scene`, a per-process
cache): the pybullet world and OMPL are set up once per worker, not per job.

Fault injection, for tests only: the environment variable
:data:`FAULT_ENV` (read by the worker at each job) holds comma-separated
``crash@N`` (the worker exits abruptly on iteration N's expansion),
``hang@N`` (it sleeps for an hour), ``slow@N`` (it sleeps
:data:`SLOW_FAULT_S` first, then expands as usual) or ``raise@N`` (an error outside the
primitive); ``crash-shorten@N``, ``hang-shorten@N`` and ``raise-shorten@N`` do the
same to the shortening of iteration N's edge instead. Nothing in a scene file
can name it.
"""

from __future__ import annotations

import hashlib
import json
import os
import time
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from hcsp.core.action import ExpansionContext, Option, PlanResult, PrimitiveAction, Sample
from hcsp.core.search import Expansion, expand_option
from hcsp.core.state import Attachment, State
from hcsp.core.trajectory import Trajectory

FAULT_ENV = "HCSP_PARALLEL_FAULT"
"""Test-only fault injection read by workers: ``crash@N``, ``hang@N``, ``slow@N``,
``raise@N`` (``...-shorten@N``: on iteration N's shortening job)."""

SLOW_FAULT_S = 1.0
"""How long (s) ``slow@N`` holds up iteration N's expansion before it runs."""

PlainState = dict[str, Any]
"""A state as plain data (:func:`encode_state`)."""


# -- plain-data codec ---------------------------------------------------------------
def encode_state(state: State) -> PlainState:
    """``state`` as plain data: part name -> float64 array, sorted facts, attachments
    as ``(object, link, 4x4 transform)``. Exact: :func:`decode_state` gives a state
    with the same :meth:`~hcsp.core.state.State.digest`."""
    return {
        "parts": {k: np.asarray(v) for k, v in state.parts.items()},
        "facts": sorted(state.facts),
        "attachments": [(a.obj, a.link, np.asarray(a.T_link_obj))
                        for a in state.attachments.values()],
    }


def decode_state(data: Mapping[str, Any]) -> State:
    """The :class:`State` of :func:`encode_state`'s data (arrays copied read-only)."""
    atts = {obj: Attachment(obj, link, np.array(T, dtype=np.float64))
            for obj, link, T in data["attachments"]}
    parts = {k: np.array(v, dtype=np.float64) for k, v in data["parts"].items()}
    return State(parts, frozenset(data["facts"]), atts)


def encode_trajectory(traj: Trajectory | None) -> dict[str, Any] | None:
    if traj is None:
        return None
    return {"group": traj.group, "waypoints": np.asarray(traj.waypoints),
            "virtual": traj.virtual, "duration_s": float(traj.duration_s)}


def decode_trajectory(data: Mapping[str, Any] | None) -> Trajectory | None:
    if data is None:
        return None
    return Trajectory(data["group"], np.array(data["waypoints"], dtype=np.float64),
                      bool(data["virtual"]), float(data["duration_s"]))


# -- the scene a worker plans in ------------------------------------------------------
@dataclass(frozen=True)
class SceneSpec:
    """A scene as workers receive it: its plain data and the path it came from.

    Workers build the scene from ``data`` (so a machine of a cluster needs no
    copy of the file); ``source`` resolves files the scene names relative to
    itself (PDDL files) and labels errors. ``key`` identifies it in caches.
    ``parallel`` is the scene's default schedule (``defaults.parallel``; None:
    chosen from the hierarchy). ``plugins`` are the plugin targets loaded where
    the spec was made (:func:`hcsp.scene.plugins.plugin_targets`): a worker loads
    them before it builds the scene, so plugin types build there too.
    """

    source: str
    data: dict[str, Any]
    key: str
    parallel: str | None = None
    plugins: tuple[str, ...] = ()

    @classmethod
    def from_scene(cls, scene: Any) -> SceneSpec:
        """The spec of a loaded :class:`~hcsp.scene.Scene`."""
        text = json.dumps(scene.data, sort_keys=True, default=repr)
        key = hashlib.blake2b(f"{scene.source}\n{text}".encode(), digest_size=10).hexdigest()
        from hcsp.scene.plugins import plugin_targets

        return cls(str(scene.source), scene.data, key, scene.defaults.parallel,
                   plugin_targets())


@dataclass(eq=False)
class WorkerScene:
    """A scene built in a worker, with its hierarchy in ``root.walk()`` order."""

    scene: Any
    actions: list[Any]


_SCENES: dict[str, WorkerScene] = {}


def worker_scene(spec: SceneSpec) -> WorkerScene:
    """This process's build of ``spec`` (built on first use, then cached).

    Raises:
        SceneError: the scene does not build here.
        PluginError: one of its plugins does not load here.
    """
    ws = _SCENES.get(spec.key)
    if ws is None:
        from hcsp.scene import scene_from_dict
        from hcsp.scene.plugins import load_plugins

        load_plugins(spec.plugins)
        scene = scene_from_dict(spec.data, source=spec.source)
        ws = WorkerScene(scene, scene.root.walk())
        _SCENES[spec.key] = ws
    return ws


# -- jobs and outcomes --------------------------------------------------------------------
@dataclass(frozen=True)
class ExpansionJob:
    """One expansion, as plain data (see the module docstring).

    Attributes:
        iteration: the planner iteration it belongs to (its id in the driver).
        node_id: the id the new node is expected to get (the
            :class:`~hcsp.core.action.ExpansionContext` primitives see; exact
            when outcomes are folded in dispatch order).
        source: the source state (:func:`encode_state`).
        action_index: the primitive's position in ``scene.root.walk()``.
        action_path: its names from the hierarchy's root (checked by workers).
        rng_state: ``bit_generator.state`` of the iteration's generator after
            the option was drawn.
        scene_key: :attr:`SceneSpec.key` of the scene.
        phase: ``"full"`` (sample and plan) or ``"shorten"`` (do the shortening
            an expansion deferred, ``shortening``, for the edge from ``source``:
            :mod:`hcsp.parallel.shortening_driver`).
        defer_shortening: a ``"full"`` job hands the trajectory's shortening back
            (:attr:`ExpansionOutcome.shortening`).
        shortening: what a ``"shorten"`` job does.
    """

    iteration: int
    node_id: int
    source: PlainState
    action_index: int
    action_path: tuple[str, ...]
    rng_state: dict[str, Any]
    scene_key: str
    phase: str = "full"
    defer_shortening: bool = False
    shortening: Any = None

    @classmethod
    def of(cls, expansion: Expansion, source: State, *, node_id: int, action_index: int,
           scene_key: str, phase: str = "full",
           defer_shortening: bool = False) -> ExpansionJob:
        """The job finishing ``expansion`` from ``source`` (or shortening its edge)."""
        return cls(expansion.iteration, node_id, encode_state(source), action_index,
                   expansion.option.path, expansion.rng.bit_generator.state, scene_key, phase,
                   defer_shortening=defer_shortening)


@dataclass(frozen=True)
class ExpansionOutcome:
    """What a job came back with.

    Attributes:
        iteration: the job's iteration.
        target: the sampled intermediate state (None: none was generated).
        sample_reason: why none was, if so.
        ok: the edge was planned.
        reached: the state reached when the planner adjusted the target.
        trajectory: the edge's trajectory (:func:`encode_trajectory`).
        reason: why the edge failed.
        plan_time_s: wall time of the sample and the plan in the worker (s).
        worker: which worker ran it.
        lost: the worker crashed, hung or failed outside the primitive; the
            expansion is a failed edge with ``reason``.
        shortening: the shortening the expansion deferred (None: none); after a
            ``"shorten"`` job, ``trajectory`` is the shortened trajectory (None:
            the edge's trajectory stands) and ``ok`` False if shortening failed
            (``reason``).
    """

    iteration: int
    target: PlainState | None
    sample_reason: str
    ok: bool
    reached: PlainState | None
    trajectory: dict[str, Any] | None
    reason: str
    plan_time_s: float
    worker: str
    lost: bool = False
    shortening: Any = None

    @classmethod
    def failure(cls, iteration: int, reason: str, *, worker: str,
                plan_time_s: float = 0.0) -> ExpansionOutcome:
        """A lost expansion: no sample, a failed edge with ``reason``."""
        return cls(iteration, None, reason, False, None, None, reason, plan_time_s, worker,
                   lost=True)

    def results(self) -> tuple[Sample, PlanResult]:
        """The :class:`Sample` and :class:`PlanResult` the planner would have had."""
        target = None if self.target is None else decode_state(self.target)
        reached = None if self.reached is None else decode_state(self.reached)
        return (Sample(target, self.sample_reason),
                PlanResult(self.ok, decode_trajectory(self.trajectory), self.reason, reached,
                           self.shortening))


def _inject_fault(iteration: int, phase: str) -> None:
    spec = os.environ.get(FAULT_ENV)
    if not spec:
        return
    for item in spec.split(","):
        kind, _, at = item.strip().partition("@")
        kind, shorten, _ = kind.partition("-shorten")
        if not at or int(at) != iteration or bool(shorten) != (phase == "shorten"):
            continue
        if kind == "crash":
            os._exit(70)
        if kind == "hang":
            time.sleep(3600.0)
        if kind == "slow":
            time.sleep(SLOW_FAULT_S)
        if kind == "raise":
            raise RuntimeError(f"injected fault at iteration {iteration}")


def run_job(job: ExpansionJob, ws: WorkerScene, *, worker: str = "") -> ExpansionOutcome:
    """Run one expansion in this process (the worker side of a backend).

    A primitive that raises is a failed edge, as in-process
    (:func:`~hcsp.core.search.expand_option`); a job naming another scene or
    a primitive the hierarchy does not have at its index is a lost expansion.
    """
    _inject_fault(job.iteration, job.phase)
    action = ws.actions[job.action_index] if 0 <= job.action_index < len(ws.actions) else None
    if not isinstance(action, PrimitiveAction) or action.name != job.action_path[-1]:
        return ExpansionOutcome.failure(
            job.iteration, f"worker has no primitive {'/'.join(job.action_path)!r} at "
            f"hierarchy position {job.action_index}", worker=worker)
    rng = np.random.Generator(np.random.PCG64())
    rng.bit_generator.state = job.rng_state
    source = decode_state(job.source)
    if job.phase == "shorten":
        return _shorten(job, action, source, worker)
    if job.phase != "full":
        return ExpansionOutcome.failure(job.iteration, f"unknown job phase {job.phase!r}",
                                        worker=worker)
    ctx = ExpansionContext(node_id=job.node_id, iteration=job.iteration,
                           defer_shortening=job.defer_shortening)
    option = Option(action, (), job.action_path)
    t0 = time.perf_counter()
    sample, result = expand_option(option, source, rng, ctx)
    elapsed = time.perf_counter() - t0
    return ExpansionOutcome(
        iteration=job.iteration,
        target=None if sample.target is None else encode_state(sample.target),
        sample_reason=sample.reason,
        ok=result.ok,
        reached=None if result.reached is None else encode_state(result.reached),
        trajectory=encode_trajectory(result.trajectory),
        reason=result.reason,
        plan_time_s=elapsed,
        worker=worker,
        shortening=result.shortening,
    )


def _shorten(job: ExpansionJob, action: PrimitiveAction, source: State,
             worker: str) -> ExpansionOutcome:
    """A ``"shorten"`` job: the edge's final trajectory (None: the one it has stands)."""
    t0 = time.perf_counter()
    try:
        traj, ok, reason = action.shorten(source, job.shortening), True, ""
    except Exception as exc:  # the edge keeps the trajectory it has
        traj, ok, reason = None, False, f"shortening raised {type(exc).__name__}: {exc}"
    return ExpansionOutcome(
        iteration=job.iteration, target=None, sample_reason="", ok=ok, reached=None,
        trajectory=encode_trajectory(traj), reason=reason,
        plan_time_s=time.perf_counter() - t0, worker=worker)


def run_job_safely(job: ExpansionJob, ws: WorkerScene, *, worker: str) -> ExpansionOutcome:
    """:func:`run_job`, with anything it raises turned into a lost expansion."""
    try:
        return run_job(job, ws, worker=worker)
    except Exception as exc:
        return ExpansionOutcome.failure(
            job.iteration, f"worker {worker} failed: {type(exc).__name__}: {exc}", worker=worker)
