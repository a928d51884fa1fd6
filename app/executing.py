"""Execute while planning (thesis ch. 6) in the workbench: the session-side driver.

:class:`ExecutionDriver` rides along a :class:`hcsp_app.session.PlanningSession`
with an :class:`hcsp.execution.Executor` — the robot walking the trajectory
tree while the planner grows it. It watches the planner's events (the
session's ``watchers``) and follows the rules of
:func:`hcsp.execution.interleave.run_interleaved`:

* **one clock.** After each planning iteration the executor's clock advances
  by that iteration's measured wall duration (the planner's own
  ``StepFinished.elapsed_s``: the time :meth:`Planner.step` took, not the
  session's pauses between steps), times :attr:`ExecutionDriver.speed`
  (1 = real time; more makes a robot whose edges take seconds visible on a
  planner whose iterations take microseconds). Pausing planning pauses the
  robot: the clock is the planner's.
* **late knowledge.** During an iteration the robot knows only the nodes that
  existed when the iteration began; it learns the iteration's new nodes when
  the iteration ends. The planner is never told where the robot is.
* **after the solution** the planner stops and the robot runs on to the goal
  (:meth:`Executor.finish` semantics) in real time: each
  :meth:`ExecutionDriver.tick` (the render loop calls it every frame while the
  robot moves) advances the clock by the wall time since the last one, times
  ``speed``. Once the robot stands at the goal the clock stops.

Turning execution on mid-run puts the robot at the root, clock 0 s, knowing
the tree as it is. Changing the policy keeps the robot where it is (the new
policy decides from there on). A session reset (a new tree) starts the robot
over at the new root. All methods take the session's lock; the watcher runs
with it held, on the planner's thread.

:class:`RobotPosition` is what the workbench draws: the node the robot is at
or the edge it is on and how far along, and :func:`robot_state` the full
configuration there (interpolated along the edge's trajectory with
:func:`hcsp.scene.frames.path_frames`, as the Scrub slider shows it).
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from hcsp.core.events import Event, StepFinished
from hcsp.core.state import State
from hcsp.core.tree import EdgeStatus, TrajectoryTree
from hcsp.execution import Conservative, Executor, Greedy, MinExpectedTraversals, TraversalPolicy
from hcsp.execution.traversal import TreeShape
from hcsp.scene.frames import Frame, path_frames

if TYPE_CHECKING:
    from hcsp.scene import Scene
    from hcsp_app.session import PlanningSession

#: The traversal policies of §6.1, as the workbench's dropdown names them.
POLICIES: tuple[str, ...] = ("conservative", "greedy", "dynamic b", "fixed b")


def make_policy(name: str, b: float = 1.5) -> TraversalPolicy:
    """The traversal policy called ``name`` (:data:`POLICIES`); ``b`` is fixed b's (>= 1).

    Raises:
        ValueError: an unknown name, or a fixed ``b`` below 1.
    """
    if name == "conservative":
        return Conservative()
    if name == "greedy":
        return Greedy()
    if name == "dynamic b":
        return MinExpectedTraversals(b=None)
    if name == "fixed b":
        if not b >= 1.0:
            raise ValueError(f"the branching factor b must be >= 1, got {b}")
        return MinExpectedTraversals(b=float(b))
    raise ValueError(f"unknown traversal policy {name!r} (known: {', '.join(POLICIES)})")


@dataclass(frozen=True)
class RobotPosition:
    """Where the executing robot is (copied under the session's lock).

    Attributes:
        at: the node the robot stands at, or the one it left.
        toward: the neighbour it is moving to (None: standing at ``at``).
        fraction: how much of the edge ``at`` → ``toward`` is behind it, in [0, 1)
            (by time; 0 when standing).
        clock_s: the shared clock (s): planning time, then execution time.
        traversed: edges completed so far.
        policy: the traversal policy's name.
        phase: ``planning`` (no solution known yet), ``executing`` (walking to the
            solution's goal), ``at goal``, or ``stopped`` (planning ended without
            a solution).
    """

    at: int
    toward: int | None
    fraction: float
    clock_s: float
    traversed: int
    policy: str
    phase: str

    @property
    def where(self) -> str:
        """``at node 3``, or ``on edge 3 → 7 (42 %)``."""
        if self.toward is None:
            return f"at node {self.at}"
        return f"on edge {self.at} → {self.toward} ({100 * self.fraction:.0f} %)"

    def markdown(self) -> str:
        """The Execution folder's text: ``Name: value`` pairs, plain text."""
        return "  \n".join([
            f"Robot: {self.where} · Phase: {self.phase}",
            f"Policy: {self.policy} · Clock: {self.clock_s:.3f} s · Traversed: {self.traversed}",
        ])


class _Executor(Executor):
    """An :class:`Executor` that keeps up with a growing tree cheaply.

    Tree nodes are append-only and never change status, so the robot's
    :class:`TreeShape` is extended by the new nodes only (Python work per new
    node; the arrays are re-joined by numpy), and a decision (the
    policy's target) depends only on where the robot is and on the reached
    and goal nodes it knows of — not on failed samples: it is reused while
    those are the same. The walk is exactly :class:`Executor`'s.
    """

    def __init__(self, tree: TrajectoryTree, policy: TraversalPolicy) -> None:
        super().__init__(tree, policy)
        self._parent = np.zeros(0, dtype=np.int64)
        self._depth = np.zeros(0, dtype=np.int64)
        self._reached = np.zeros(0, dtype=bool)
        self._goal = np.zeros(0, dtype=bool)
        self._seen = 0
        self._counts = np.zeros((1, 2), dtype=np.int64)  # reached, goals among the first n
        self._decision: tuple[tuple[int, ...], int] | None = None

    def _grow(self) -> None:
        nodes = self.tree.nodes
        fresh = nodes[self._seen:]
        if not fresh:
            return
        self._parent = np.concatenate([self._parent, [-1 if n.parent is None else n.parent
                                                      for n in fresh]]).astype(np.int64)
        self._depth = np.concatenate([self._depth, [n.depth for n in fresh]]).astype(np.int64)
        reached = np.array([n.status is EdgeStatus.SUCCEEDED for n in fresh], dtype=bool)
        goal = np.array([n.is_goal for n in fresh], dtype=bool)
        self._reached = np.concatenate([self._reached, reached])
        self._goal = np.concatenate([self._goal, goal])
        counts = self._counts[-1] + np.cumsum(np.stack([reached, goal], axis=1), axis=0)
        self._counts = np.vstack([self._counts, counts])
        self._seen = len(nodes)

    def _known_count(self) -> int:
        return len(self.tree) if self.known is None else min(self.known, len(self.tree))

    def shape(self) -> TreeShape:
        self._grow()
        n = self._known_count()
        return TreeShape(self._parent[:n], self._depth[:n], self._reached[:n], self._goal[:n])

    def target(self) -> int:
        self._grow()
        reached, goals = self._counts[self._known_count()]
        key = (id(self.policy), self.at, int(reached), int(goals))
        if self._decision is None or self._decision[0] != key:
            self._decision = (key, super().target())
        return self._decision[1]


class ExecutionDriver:
    """An :class:`Executor` driven by a session's planner (module docstring).

    Args:
        session: the planning session; the driver adds itself to its ``watchers``.

    Keyword Args:
        speed: clock seconds per second of planning (or, after the solution,
            of wall time); 1 is real time.
        clock: wall clock for the real-time run after the solution (s).
        iteration_time_s: a modelled duration of every planning iteration (s,
            before ``speed``) instead of the measured one: for tests and
            comparisons with :func:`hcsp.execution.interleave.run_interleaved`.
    """

    def __init__(
        self,
        session: PlanningSession,
        *,
        speed: float = 1.0,
        clock: Callable[[], float] = time.monotonic,
        iteration_time_s: float | None = None,
    ) -> None:
        self.session = session
        self.iteration_time_s = iteration_time_s
        self.speed = self._check_speed(speed)
        self._clock = clock
        self.executor: _Executor | None = None
        self._policy: TraversalPolicy = Conservative()
        self._known = 0
        self._last_tick: float | None = None
        self._frames: tuple[TrajectoryTree, int, int, list[Frame]] | None = None
        session.watchers.append(self._observe)

    @staticmethod
    def _check_speed(speed: float) -> float:
        if not (math.isfinite(speed) and speed > 0):
            raise ValueError(f"execution speed must be > 0, got {speed}")
        return float(speed)

    # -- commands (any thread) -----------------------------------------------------------

    @property
    def enabled(self) -> bool:
        return self.executor is not None

    @property
    def policy(self) -> TraversalPolicy:
        return self._policy

    def enable(self, policy: TraversalPolicy | None = None) -> None:
        """Start executing (no-op when on, except for a new ``policy``)."""
        with self.session.lock:
            if policy is not None:
                self._policy = policy
            if self.executor is None:
                self._restart()
            else:
                self.executor.policy = self._policy

    def disable(self) -> None:
        """Stop executing and forget the robot."""
        with self.session.lock:
            self.executor = None
            self._frames = None

    def set_policy(self, policy: TraversalPolicy) -> None:
        """Use ``policy`` from now on; the robot stays where it is."""
        with self.session.lock:
            self._policy = policy
            if self.executor is not None:
                self.executor.policy = policy

    def set_speed(self, speed: float) -> None:
        """Clock seconds per second of planning or wall time (> 0)."""
        speed = self._check_speed(speed)
        with self.session.lock:
            self.speed = speed

    # -- the clock ---------------------------------------------------------------------------

    def _restart(self) -> None:
        """A robot at the root of the session's current tree, clock 0 (lock held)."""
        tree = self.session.planner.tree
        self.executor = _Executor(tree, self._policy)
        self._known = len(tree)
        self._last_tick = None
        self._frames = None

    def _sync(self) -> _Executor | None:
        """The executor, restarted when the session's tree is another one (a reset)."""
        ex = self.executor
        if ex is not None and ex.tree is not self.session.planner.tree:
            self._restart()
            ex = self.executor
        return ex

    def _observe(self, event: Event) -> None:
        """Session watcher (planner thread, lock held): advance by each iteration's time."""
        ex = self._sync()  # a new planner's first event (SearchStarted) comes before its nodes
        if ex is None or not isinstance(event, StepFinished):
            return
        step = event.elapsed_s if self.iteration_time_s is None else self.iteration_time_s
        ex.advance(step * self.speed, known=self._known)  # new nodes come at its end
        self._known = len(ex.tree)
        self._last_tick = self._clock()

    @property
    def moving(self) -> bool:
        """A solution is known and the robot is not at its goal yet (ticks move it)."""
        with self.session.lock:
            ex = self._sync()
            return ex is not None and ex.tree.solved and not ex.at_goal

    def tick(self) -> bool:
        """After the solution: advance the clock by the wall time since the last tick
        (times :attr:`speed`); True when the robot moved. Call it every frame."""
        with self.session.lock:
            ex = self._sync()
            now = self._clock()
            if ex is None or not ex.tree.solved or ex.at_goal:
                return False
            last, self._last_tick = self._last_tick, now
            if last is None:
                return False
            before = (ex.at, ex.toward, ex.remaining)
            start = ex.clock
            ex.advance(max(now - last, 0.0) * self.speed, known=None)
            self._known = len(ex.tree)
            if ex.at_goal and ex.moves and ex.moves[-1].t > start:
                ex.clock = ex.moves[-1].t  # the clock stops when the robot arrives
            return (ex.at, ex.toward, ex.remaining) != before

    # -- reading -------------------------------------------------------------------------------

    def position(self) -> RobotPosition | None:
        """Where the robot is (None: execution is off)."""
        with self.session.lock:
            ex = self._sync()
            if ex is None:
                return None
            fraction = 0.0
            if ex.toward is not None:
                total = ex.edge_duration(ex.at, ex.toward)
                fraction = min(max(1.0 - ex.remaining / total, 0.0), 1.0) if total > 0 else 0.0
                fraction = min(fraction, math.nextafter(1.0, 0.0))
            if ex.at_goal:
                phase = "at goal"
            elif ex.tree.solved:
                phase = "executing"
            elif self.session.done and not ex.tree.solved:
                phase = "stopped"
            else:
                phase = "planning"
            return RobotPosition(ex.at, ex.toward, fraction, ex.clock, len(ex.moves),
                                 ex.policy.name, phase)

    def robot_state(self, position: RobotPosition | None = None) -> State | None:
        """The robot's full configuration at ``position`` (default: now).

        Standing, the node's state; on an edge, the Scrub frame of the edge's
        trajectory (parent → child, reversed when walking up) at the same
        fraction of its time. None when execution is off.
        """
        with self.session.lock:
            pos = self.position() if position is None else position
            ex = self.executor
            if pos is None or ex is None:
                return None
            tree = ex.tree
            if pos.toward is None:
                return tree[pos.at].state
            down = tree[pos.toward].parent == pos.at
            parent, child = (pos.at, pos.toward) if down else (pos.toward, pos.at)
            frames = self._edge_frames(self.session.scene, tree, parent, child)
            return frame_at(frames, pos.fraction if down else 1.0 - pos.fraction).state

    def _edge_frames(self, scene: Scene, tree: TrajectoryTree, parent: int,
                     child: int) -> list[Frame]:
        cached = self._frames
        if cached is not None and cached[:3] == (tree, parent, child):
            return cached[3]
        frames = path_frames(scene, tree, [parent, child])
        self._frames = (tree, parent, child, frames)
        return frames


def frame_at(frames: list[Frame], fraction: float) -> Frame:
    """The last of ``frames`` (times ``t`` from 0, s) at or before ``fraction`` of their span.

    Frames without a time span (a virtual step) are taken by index.
    """
    if not frames:
        raise ValueError("no frames")
    span = frames[-1].t - frames[0].t
    f = min(max(float(fraction), 0.0), 1.0)
    if span <= 0:
        return frames[min(int(f * len(frames)), len(frames) - 1)]
    t = frames[0].t + f * span
    best = frames[0]
    for frame in frames:
        if frame.t <= t + 1e-12:
            best = frame
        else:
            break
    return best
