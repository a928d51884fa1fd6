"""The workbench's render loop: snapshot the session under its lock, draw outside it.

One thread redraws the page when woken — by the session after every change
(:attr:`hcsp_app.session.PlanningSession.on_change`) or by a GUI callback — at
most ``fps`` times a second. A frame copies what it needs under
``session.lock`` (the tree's new nodes into :class:`hcsp_app.tree_view.TreeArrays`,
markdown text, the state to show, the history's length) and then sends to
viser with the lock released, so the planner never waits on the browser.

What is shown (``shown``): the node the user selected, else the solution's
goal, else the newest node. The 3-D world shows the newest node's state while
the planner runs, ``shown``'s otherwise, and nothing new while the user
scrubs (:attr:`RenderLoop.scrubbing`).
"""

from __future__ import annotations

import contextlib
import logging
import threading
import time
from collections import deque
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from hcsp_app.controls import StatusLine
from hcsp_app.inspector import node_markdown, selection_markdown
from hcsp_app.tree_layout import VIEW_DIRECTION, TreeArrays, TreeSnapshot, screen_axes
from hcsp_app.tree_view import policy_shading

if TYPE_CHECKING:
    from hcsp.core.state import State
    from hcsp.scene import Scene
    from hcsp_app.workbench import Workbench

log = logging.getLogger(__name__)

try:  # a colleague's modules; without them the page has no 3-D world and no Scrub frames
    from hcsp_app.scene_view import SceneView
except ImportError:  # pragma: no cover
    SceneView = None  # type: ignore[assignment,misc]
try:
    from hcsp.scene.frames import path_frames
except ImportError:  # pragma: no cover
    path_frames = None  # type: ignore[assignment]


@dataclass
class _Snapshot:
    """What one frame draws, copied under the session lock."""

    status: StatusLine
    tree: TreeSnapshot | None
    in_flight: tuple[int, ...]
    solution: tuple[int, ...]
    shown: int
    shade: np.ndarray | None
    shade_key: object
    inspector: str | None
    candidates: str | None
    view_state: State | None
    history: Any
    history_len: int
    strategy: str
    scrub: tuple[tuple[int, ...], list, str, object] | None


class RenderLoop:
    """Redraws a :class:`Workbench`'s page from its session.

    Keyword Args:
        wake: the event that wakes the loop (the session sets it on changes).
        fps: most frames per second.
        scene_base_s, scene_s_per_node: the 3-D layers (tree, world, samples)
            are redrawn at most every ``scene_base_s + n * scene_s_per_node``
            seconds for an n-node tree (between ``1 / fps`` and
            ``max_scene_interval_s``): each 3-D change keeps the browser
            rendering the whole view for a moment (viser's settle window), which
            a software renderer pays tens of milliseconds a frame for, while the
            GUI text keeps updating at ``fps``.
        max_scene_interval_s: the longest wait between 3-D redraws.
        text_interval_s: while the planner runs, the inspector and the last
            selection's table (long markdown) are redrawn at most this often;
            the status text at every frame.
    """

    def __init__(
        self,
        bench: Workbench,
        *,
        wake: threading.Event,
        fps: float = 60.0,
        scene_base_s: float = 0.08,
        scene_s_per_node: float = 4e-6,
        max_scene_interval_s: float = 0.6,
        text_interval_s: float = 0.25,
    ) -> None:
        self.bench = bench
        self.period = 1.0 / fps
        self.scene_base_s = scene_base_s
        self.scene_s_per_node = scene_s_per_node
        self.max_scene_interval_s = max_scene_interval_s
        self.text_interval_s = text_interval_s
        self.scene_view: Any = None
        self.scrubbing = False
        self.updates = 0
        self.frame_ms: deque[float] = deque(maxlen=200)
        self._wake = wake
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None
        self._scene: Scene | None = None
        self._arrays = TreeArrays()
        self._seen: dict[str, object] = {}
        self._aimed = False
        self._drawn_at: dict[str, float] = {}
        self._now = 0.0
        self._pending = False

    # -- thread ---------------------------------------------------------------------------

    def wake(self) -> None:
        self._wake.set()

    def start(self) -> None:
        self._thread = threading.Thread(target=self._loop, name="hcsp-render", daemon=True)
        self._thread.start()

    def stop(self) -> None:
        self._stop.set()
        self._wake.set()
        if self._thread is not None:
            self._thread.join(timeout=10)

    @property
    def alive(self) -> bool:
        return self._thread is not None and self._thread.is_alive()

    def _loop(self) -> None:
        last = 0.0
        self._wake.set()  # the first frame
        while not self._stop.is_set():
            woken = self._wake.wait(timeout=0.05 if self.pending else 0.5)
            if self._stop.is_set():
                return
            if not woken and not self.pending:
                continue
            wait = last + self.period - time.monotonic()
            if wait > 0 and self._stop.wait(wait):
                return
            self._wake.clear()
            try:
                self.frame()
            except Exception:  # a drawing bug must not stop the page updating
                log.exception("render frame failed")
            last = time.monotonic()

    @property
    def pending(self) -> bool:
        """Something changed that a throttled part (charts, 3-D layers) has yet to draw."""
        return self._pending or self.bench.charts.pending or self.bench.execution.pending

    def scene_interval(self, n: int) -> float:
        """Least time between 3-D redraws for an ``n``-node tree (seconds)."""
        return min(self.max_scene_interval_s,
                   max(self.period, self.scene_base_s + n * self.scene_s_per_node))

    # -- the world ------------------------------------------------------------------------

    def rebuild_scene(self, scene: Scene) -> None:
        """Draw ``scene``'s world (replacing the last one) and place the tree beside it."""
        if self.scene_view is not None:
            self.scene_view.remove()
            self.scene_view = None
        lo, hi = np.array([-1.0, -1.0, 0.0]), np.array([1.0, 1.0, 1.0])
        view = VIEW_DIRECTION
        if SceneView is not None:
            self.scene_view = SceneView(self.bench.server, scene)
            lo, hi = self.scene_view.bounds()
            position, look_at = self.scene_view.default_camera()
            view = np.asarray(position, dtype=float) - look_at
        self._scene = scene
        self.bench.tree_view.place(lo, hi, view=view)
        self._seen.pop("view", None)
        self._aim_cameras(lo, hi, view, first=not self._aimed)
        self._aimed = True

    def _aim_cameras(
        self, lo: np.ndarray, hi: np.ndarray, view: np.ndarray, *, first: bool
    ) -> None:
        """Frame the world and the tree: the initial camera, and every open tab's on a change.

        The framing leaves the right quarter of the canvas for viser's control panel.
        """
        panel = self.bench.tree_view.panel
        right, up = screen_axes(view)
        corners = np.array([[x, y, z] for x in (lo[0], hi[0]) for y in (lo[1], hi[1])
                            for z in (lo[2], hi[2])])
        pts = np.vstack([corners, panel.corners()])
        centre = (pts.min(axis=0) + pts.max(axis=0)) / 2
        r, u = (pts - centre) @ right, (pts - centre) @ up
        half_w, half_h = float(r.max() - r.min()) / 2, float(u.max() - u.min()) / 2
        mid = centre + right * float(r.max() + r.min()) / 2 + up * float(u.max() + u.min()) / 2
        tan = np.tan(np.radians(37.5))  # half of viser's default 75° vertical fov
        aspect = 0.72 * 1.4  # a canvas 1.3 to 1.6 wide, of which the panel hides a quarter
        dist = 1.25 * max(half_w / (tan * aspect), half_h / tan)
        look_at = mid + right * (0.26 * dist * tan * 1.4)
        position = look_at + dist * view / np.linalg.norm(view)
        cam = self.bench.server.initial_camera
        cam.look_at, cam.position = look_at, position
        if not first:
            for client in list(self.bench.server.get_clients().values()):
                try:
                    client.camera.look_at, client.camera.position = look_at, position
                except Exception:  # a tab that closed, or has not reported a camera yet
                    pass

    # -- one frame ------------------------------------------------------------------------

    def frame(self) -> None:
        """Snapshot the session and redraw what changed (one GUI update)."""
        t0 = time.perf_counter()
        session = self.bench.session
        with session.lock:
            scene = session.scene
        if scene is not self._scene:
            if (self._scene is not None and self.scene_view is not None
                    and scene.world is self._scene.world):  # an edited hierarchy, same world
                self._scene = self.scene_view.scene = scene
            else:
                self.rebuild_scene(scene)
        # One atomic message window per frame, so the browser applies (and renders) a
        # frame's changes at once; entered only once the lock is ours.
        with contextlib.ExitStack() as atomic:
            with session.lock:
                atomic.enter_context(self.bench.server.atomic())
                snap = self._snapshot()
            self._draw(snap)
        self.frame_ms.append((time.perf_counter() - t0) * 1e3)

    def _changed(self, key: str, value: object, *, every: float = 0.0) -> bool:
        """Has ``key``'s content changed since drawn, and may it be drawn now?

        A part drawn less than ``every`` seconds ago waits (the frame is then
        :attr:`pending`, so a later frame draws it). Marks it drawn when True.
        """
        if self._seen.get(key, self) == value:
            return False
        if self._now - self._drawn_at.get(key, -np.inf) < every:
            self._pending = True
            return False
        self._seen[key], self._drawn_at[key] = value, self._now
        return True

    def _snapshot(self) -> _Snapshot:
        b, s = self.bench, self.bench.session
        planner, tree = s.planner, s.planner.tree
        self._arrays.sync(tree)
        n = len(tree)
        version = s.version
        self._now = time.monotonic()
        self._pending = False
        every_3d = self.scene_interval(n)
        every_text = self.text_interval_s if s.running else 0.0
        selected = b.selected if b.selected is not None and b.selected < n else None
        solution = tuple(tree.solution())
        shown = selected if selected is not None else (solution[-1] if solution else n - 1)
        mode = str(b.shading.value)
        in_flight = s.in_flight
        status = StatusLine(s.running, planner.iteration, n, tree.failed_count, s.solved,
                            s.done, self.updates + 1, s.settings.budget,
                            in_flight=len(in_flight), workers=s.workers,
                            backend=s.backend_name, schedule=s.schedule)
        tree_key = (tree, version, shown, mode, b.tree_view.panel, b.highlighted)
        tree_snap = None
        if self._changed("tree", tree_key, every=every_3d):
            tree_snap = self._arrays.snapshot()
        shade = policy_shading(planner.policy, n, mode) if tree_snap is not None else None
        objects = getattr(s.scene.world, "movable", ())
        inspector = candidates = None
        if self._changed("inspector", (tree, version, shown), every=every_text):
            inspector = node_markdown(tree, planner.policy, shown, solution=solution,
                                      objects=objects)
        if self._changed("candidates", (tree, version), every=every_text):
            candidates = selection_markdown(tree, s.last_selection, iteration=planner.iteration,
                                            policy_name=planner.policy.name)
        if self._changed("failures", (tree, version),
                         every=b.failures.every_s(n) if s.running else 0.0):
            b.failures.take(tree, planner.policy)  # a copy; summarized outside the lock
        view = self.scene_view
        if (view is not None and view.scene is s.scene
                and self._changed("samples", (tree, version), every=every_3d)):
            view.set_samples(tree)  # reads the tree: under the lock (it sends little)
        b.execution.prepare()  # the executing robot (hcsp_app.execution_view)
        view_node = n - 1 if s.running else shown
        view_state = None
        if not self.scrubbing and self._changed("view", (tree, view_node), every=every_3d):
            view_state = tree[view_node].state
        return _Snapshot(status, tree_snap, in_flight, solution, shown, shade, version, inspector,
                         candidates, view_state, s.history, len(s.history), s.settings.strategy,
                         self._scrub_target(tree, selected, solution, shown, s.running))

    def _scrub_target(
        self, tree: Any, selected: int | None, solution: tuple[int, ...], shown: int,
        running: bool,
    ) -> tuple[tuple[int, ...], list, str, object] | None:
        """The path to scrub, its frames and their scene, when it changed (under the lock)."""
        if path_frames is None or self.scrubbing:
            return None
        if selected is not None:
            path, what = tuple(tree.path_to(selected)), f"Root → node {selected}"
        elif solution:
            path, what = solution, "Solution"
        else:
            path, what = tuple(tree.path_to(shown)), f"Root → node {shown}"
        # following the newest node, the path changes every frame: re-cut it once a second
        every = 1.0 if running and not solution else 0.0
        if not self._changed("scrub", (tree, path), every=every):
            return None
        scene = self.bench.session.scene
        return path, path_frames(scene, tree, list(path)), what, scene

    def _draw(self, snap: _Snapshot) -> None:
        b = self.bench
        self.updates += 1
        b.controls.status.content = snap.status.markdown()
        if snap.tree is not None:
            b.tree_view.update(snap.tree, solution=snap.solution, selected=snap.shown,
                               shade=snap.shade, shade_key=snap.shade_key,
                               in_flight=snap.in_flight, highlighted=b.highlighted)
        b.execution.draw()
        b.failures.draw()
        if snap.inspector is not None:
            b.inspector.content = snap.inspector
        if snap.candidates is not None:
            b.candidates.content = snap.candidates
        if snap.view_state is not None and self.scene_view is not None:
            self.scene_view.show_state(snap.view_state)
        if snap.scrub is not None:
            path, frames, what, scene = snap.scrub
            b.scrubber.set_frames(path, frames, what=what, owner=scene)
        b.charts.update(snap.history, length=snap.history_len, strategy=snap.strategy)
