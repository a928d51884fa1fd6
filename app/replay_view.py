"""The **Replay** folder: open a recorded run (``.rrd``) and scrub its iteration timeline.

A recording (``hcsp plan SCENE --record RUN.rrd``) is read with
:func:`hcsp.record.load_run` — no planner runs. :class:`ReplayPlanner` stands
in for the session's planner: its ``tree`` is the recorded tree as it was
after the iteration chosen on the **Replay iteration** slider
(:meth:`hcsp.record.RecordedRun.tree_at`), its policy answers with the
recorded statistics of that iteration (:meth:`~hcsp.record.RecordedRun.stats_at`),
and it is ``exhausted`` so the session never steps it. The render loop then
draws it like a live tree: the tree panel, the inspector, and the 3-D scene
at the selected node (the recording's embedded scene is built for that).

Open a file with the upload button **Open recording** or ``hcsp app --replay
RUN.rrd``; **Close replay** goes back to planning the builder's hierarchy
(as does any builder edit, or **Reset**).
"""

from __future__ import annotations

import tempfile
import threading
from collections import OrderedDict
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
import viser

from hcsp.core.tree import TrajectoryTree
from hcsp.record import RecordedRun, RecordingError, load_run
from hcsp.scene import Scene, SceneError, scene_from_dict
from hcsp.scene.files import parse_scene_text

if TYPE_CHECKING:
    from hcsp_app.workbench import Workbench


class ReplayPolicy:
    """A recorded policy's statistics as of one iteration (what inspectors ask a policy)."""

    def __init__(self, name: str, stats: dict[str, np.ndarray]) -> None:
        self.name = name
        self._stats = stats

    def node_stats(self, node_id: int) -> dict[str, float]:
        """The node's recorded α, β, μ, σ, score and visits (those ever logged)."""
        out = {}
        for key, values in self._stats.items():
            if 0 <= node_id < len(values) and np.isfinite(values[node_id]):
                out[key] = float(values[node_id])
        return out

    def value_arrays(self) -> tuple[np.ndarray, np.ndarray] | None:
        """μ and σ of every node, when the run recorded them (for shading)."""
        mu, sigma = self._stats.get("mu"), self._stats.get("sigma")
        if mu is None or sigma is None or not np.isfinite(mu).any():
            return None
        return mu.copy(), sigma.copy()


class ReplayPlanner:
    """Stands in for a :class:`~hcsp.core.search.Planner`: a recorded tree, never grown.

    Args:
        run: the recording.
        cache: how many iterations' trees to keep decoded.
    """

    exhausted = True  # the session's worker never steps a replay

    def __init__(self, run: RecordedRun, *, cache: int = 16) -> None:
        self.run = run
        self._trees: OrderedDict[int, TrajectoryTree] = OrderedDict()
        self._cache = cache
        self.iteration = 0
        self.tree: TrajectoryTree
        self.policy: ReplayPolicy
        self.goto(run.committed)

    def goto(self, iteration: int) -> None:
        """Show the tree as it was after ``iteration`` (clamped to the recording)."""
        n = min(max(int(iteration), 0), self.run.committed)
        tree = self._trees.pop(n, None)
        if tree is None:
            tree = self.run.tree_at(n)
        self._trees[n] = tree
        while len(self._trees) > self._cache:
            self._trees.popitem(last=False)
        self.iteration, self.tree = n, tree
        self.policy = ReplayPolicy(str(self.run.meta.get("strategy", "recorded")),
                                   self.run.stats_at(n))

    def step(self) -> None:
        raise RuntimeError("a replayed run does not plan")


class ReplayPanel:
    """The Replay folder of a workbench."""

    def __init__(self, bench: Workbench) -> None:
        self.bench = bench
        gui = bench.server.gui
        self._lock = threading.RLock()
        self.planner: ReplayPlanner | None = None
        self.path: Path | None = None
        with gui.add_folder("Replay", expand_by_default=True):
            self.upload = gui.add_upload_button(
                "Open recording", icon=viser.Icon.UPLOAD,
                hint="a .rrd file from hcsp plan SCENE --record RUN.rrd")
            self.info = gui.add_markdown("No recording open.")
            self.slider = gui.add_slider("Replay iteration", min=0, max=1, step=1,
                                         initial_value=0, disabled=True)
            self.close_button = gui.add_button("Close replay", icon=viser.Icon.X, disabled=True)
        self.upload.on_upload(self._on_upload)
        self.slider.on_update(self._on_slider)
        self.close_button.on_click(lambda _: self.close())

    @property
    def active(self) -> bool:
        """The session is showing this panel's recording."""
        session = self.bench.session
        with session.lock:
            return self.planner is not None and session.planner is self.planner

    def open(self, path: Path, *, label: str | None = None) -> bool:
        """Show the recording at ``path`` (its last iteration); False (and a notification)
        when it cannot be read or its scene does not load."""
        shown = label or str(path)
        try:
            run = load_run(path)
        except RecordingError as exc:
            self.bench.notify(str(exc).replace(str(path), shown))
            return False
        meta = run.meta
        source = str(meta.get("scene_source", "<recording>"))
        try:
            scene: Scene = scene_from_dict(parse_scene_text(str(meta["scene_text"]), source),
                                           source=source)
        except (SceneError, KeyError) as exc:
            self.bench.notify(f"{shown}: the recorded scene does not load: {exc}")
            return False
        with self._lock:
            self.planner, self.path = ReplayPlanner(run), Path(shown)
            self.bench.session.show_replay(scene, self.planner)
            self.bench.select_node(None)
            self.slider.max = max(run.committed, 1)
            self.slider.value = run.committed
            self.slider.disabled = run.committed < 1
            self.close_button.disabled = False
            self._describe()
        return True

    def show_iteration(self, iteration: int) -> None:
        """Move the replay to ``iteration`` (what dragging the slider does)."""
        with self._lock:
            planner = self.planner
            if planner is None or not self.active:
                return
            session = self.bench.session
            with session.lock:
                planner.goto(iteration)
                session.touch()
            if self.slider.value != planner.iteration:
                self.slider.value = planner.iteration
            self._describe()

    def close(self) -> None:
        """Stop replaying: plan the builder's hierarchy again."""
        with self._lock:
            if self.active:
                self.bench.builder.replan()
            self.planner = None
            self.slider.disabled = True
            self.close_button.disabled = True
            self.info.content = "No recording open."

    def _describe(self) -> None:
        planner = self.planner
        if planner is None:
            return
        run, tree = planner.run, planner.tree
        meta = run.meta
        solved = "yes" if tree.solved else "no"
        note = "" if run.complete else f"  \n*Incomplete: {run.why_incomplete()}.*"
        self.info.content = (
            f"Replaying **{self.path.name if self.path else '?'}**: "
            f"{meta.get('scene_name')}, {meta.get('strategy')}, seed {meta.get('seed')}  \n"
            f"Replay: iteration {planner.iteration} of {run.committed} · "
            f"{len(tree)} nodes · solved {solved}{note}")

    def _on_slider(self, event: viser.GuiEvent) -> None:
        if event.client is not None:
            self.show_iteration(int(self.slider.value))

    def _on_upload(self, event: viser.GuiEvent) -> None:
        file: Any = self.upload.value
        name = Path(str(file.name) or "upload.rrd").name
        with tempfile.TemporaryDirectory(prefix="hcsp-replay-") as folder:
            path = Path(folder) / name
            path.write_bytes(bytes(file.content))
            self.open(path, label=name)
