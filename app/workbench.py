"""The viser workbench: one planning session, every browser tab watching it.

:class:`Workbench` starts a :class:`viser.ViserServer`, builds the GUI
(:mod:`hcsp_app.controls`, :mod:`hcsp_app.charts`, :mod:`hcsp_app.playback`, the inspector)
and runs a render loop thread that redraws the page whenever the session
changed, at most ``fps`` times a second. The loop takes a snapshot of what it
needs under ``session.lock`` and sends to viser outside it, so the planner
never waits on the browser. GUI callbacks only send commands to the session.

Every tab shares the GUI and the scene (one session); each tab has its own
camera. A tab closing mid-run only drops its websocket.
"""

from __future__ import annotations

import contextlib
import errno
import io
import logging
import socket
import threading
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
import viser

from hcsp.core.search import Planner
from hcsp.parallel import Schedule
from hcsp.scene import Scene, SceneError
from hcsp_app.charts import Charts
from hcsp_app.controls import Controls, scene_choices
from hcsp_app.execution_view import ExecutionView
from hcsp_app.failure_panel import FailurePanel
from hcsp_app.inspector import selection_markdown
from hcsp_app.playback import Scrubber
from hcsp_app.render import RenderLoop
from hcsp_app.session import PlanningSession
from hcsp_app.tree_layout import project_to_screen
from hcsp_app.tree_view import SHADINGS, TreeView

log = logging.getLogger(__name__)

TABS = (("Plan", viser.Icon.ADJUSTMENTS), ("Inspect", viser.Icon.ZOOM_QUESTION),
        ("Build", viser.Icon.HIERARCHY), ("Replay", viser.Icon.PLAYER_PLAY),
        ("Execute", viser.Icon.ROBOT))
"""The tabs below the Planner folder, in order, with their icons."""
TABS_ORDER = 1e9
"""The tab group's place in the panel: after the Planner folder, made after it."""

# viser 1.1.1's text input leaves its <input> without the id its <label for=...> names
# (number inputs and dropdowns have it), so a screen reader, or get_by_label, cannot find
# "Name" or "Scene file". Until viser sets it, the page gives each such input the id its
# label names: a script in an image's error handler (markdown/HTML scripts do not run),
# re-applied as the panel changes.
LABEL_IDS_HTML = (
    '<img src="data:," alt="" style="display:none" onerror="if (!window.hcspLabelIds) {'
    "window.hcspLabelIds = true; const fix = () => {"
    "document.querySelectorAll('label[for]').forEach((label) => {"
    "const id = label.htmlFor; if (!id || document.getElementById(id)) return;"
    "let row = label.parentElement;"
    "while (row && !row.querySelector('input, textarea')) row = row.parentElement;"
    "const box = row && row.querySelector('input:not([type=hidden]), textarea');"
    "if (box) box.id = id; }); };"
    'new MutationObserver(fix).observe(document.body, {childList: true, subtree: true});'
    'fix(); }">'
)

LEGEND = (
    "Colours: dark grey succeeded, red failed, light grey pending, orange (dashed) an "
    "expansion on a worker (--workers), green the solution path, blue ring the node "
    "inspected. Click a node in the 3-D view (left of the world) to inspect it."
)


def _quietly(fn: Any, *args: Any, **kwargs: Any) -> Any:
    """Call ``fn`` with stdout captured (viser prints a banner we replace with one line)."""
    with contextlib.redirect_stdout(io.StringIO()):
        return fn(*args, **kwargs)


def _check_listen(host: str, port: int) -> None:
    """Raise OSError (one line) unless ``host:port`` can be listened on."""
    try:
        with socket.socket(socket.AF_INET6 if ":" in host else socket.AF_INET) as sock:
            sock.bind((host, port))
    except OSError as exc:
        if exc.errno == errno.EADDRINUSE:
            why = "is in use"
        else:
            why = f"cannot be used ({exc.strerror or exc})"
        raise OSError(f"cannot serve on {host}:{port}: the address {why}") from None


class Workbench:
    """The web workbench for one scene.

    The Planner folder is always shown; the rest sits in the tabs :data:`TABS` (a
    tab's folders are in the page only once it was opened). The GUI's labels (browser
    tests use them): buttons **Run**, **Pause**,
    **Step**, **Reset**, **Play**, **Pause playback**; number inputs **Step
    iterations**, **Seed**, **Budget**, **Select node**, **Speed**; dropdowns
    **Scene**, **Strategy**, **Shading**; slider **Scrub**; the status text
    (``State:``, ``Iteration:``, ``Nodes:``, ``Failed:``, ``Solved:``,
    ``Updates:``) and the inspector's ``### Node <id>``; the Execution folder
    (:mod:`hcsp_app.execution_view`): checkbox **Execute while planning**, dropdown
    **Traversal policy**, numbers **Fixed b**, **Execution speed**, text ``Robot:``;
    the Failures folder (:mod:`hcsp_app.failure_panel`): a button
    ``<action>: <failed>/<tried> failed`` per failing action.

    Args:
        scene_path: the scene file to open.

    Keyword Args:
        host: address to listen on (127.0.0.1: this machine only).
        port: port; 0 picks a free one.
        seed, strategy: planner settings (None: the scene's defaults).
        scenes_dir: folder whose ``*.yaml`` files the Scene dropdown lists
            (default: the scene's folder).
        fps: most redraws per second.
        project_dir: the folder the builder saves and loads scene files in
            (default: the repository); ``allow_save_anywhere`` lifts that limit.
        replay: a recorded run (``.rrd``) to show at once (see :mod:`hcsp_app.replay_view`).
        workers: worker processes for parallel search (0: plan in the session's
            thread; see :mod:`hcsp_app.parallel_run`).
        ray: run those workers as Ray actors (``""``: a local Ray instance, else
            a cluster address; ``workers`` 0 then means one per CPU).
        schedule: the parallel schedule (None: each scene's default, as
            ``hcsp plan --workers N`` picks it).
        expansion_timeout_s: a worker taking longer over one expansion is
            replaced and the expansion counts as failed.
        scene, planner: the scene of ``scene_path`` already loaded, and a planner
            of it to step on (see :class:`~hcsp_app.session.PlanningSession`;
            :func:`hcsp_app.serve` passes them).

    Raises:
        hcsp.scene.SceneError: the scene file has errors.
        ValueError: a bad seed or strategy.
        OSError: the address cannot be listened on (e.g. the port is in use).
    """

    def __init__(
        self,
        scene_path: str | Path,
        *,
        host: str = "127.0.0.1",
        port: int = 8080,
        seed: int | None = None,
        strategy: str | None = None,
        scenes_dir: str | Path | None = None,
        fps: float = 60.0,
        project_dir: str | Path | None = None,
        allow_save_anywhere: bool = False,
        replay: str | Path | None = None,
        workers: int = 0,
        ray: str | None = None,
        schedule: Schedule | None = None,
        expansion_timeout_s: float = 300.0,
        scene: Scene | None = None,
        planner: Planner | None = None,
    ) -> None:
        scene_path = Path(scene_path)
        self.notices: list[str] = []
        self._selected: int | None = None
        self._highlighted: tuple[int, ...] = ()
        self._settings_lock = threading.Lock()
        self._closed = False
        wake = threading.Event()
        self.session = PlanningSession(
            scene_path, strategy=strategy, seed=seed, on_error=self.notify, on_change=wake.set,
            workers=workers, ray=ray, schedule=schedule,
            expansion_timeout_s=expansion_timeout_s, scene=scene, planner=planner,
        )
        try:
            _check_listen(host, port)
            self.server: viser.ViserServer = _quietly(
                viser.ViserServer, host=host, port=port, label="hcsp workbench", verbose=False
            )
        except BaseException:
            self.session.close()
            raise
        self.port = int(self.server.get_port())
        self.url = f"http://{host}:{self.port}"
        if port and self.port != port:
            self.close()
            raise OSError(f"cannot serve on {host}:{port}: the address is in use")
        self.scenes = scene_choices(Path(scenes_dir) if scenes_dir else scene_path.parent,
                                    scene_path)
        self.tree_view = TreeView(self.server)
        self._build_gui()
        self.render = RenderLoop(self, wake=wake, fps=fps)
        self._build_extensions(project_dir, allow_save_anywhere)
        self.render.rebuild_scene(self.session.scene)
        self.render.start()
        if replay is not None and not self.replay.open(Path(replay)):
            error = self.notices[-1] if self.notices else f"{replay}: cannot replay"
            self.close()
            raise ValueError(error)

    # -- GUI ----------------------------------------------------------------------------

    def _build_gui(self) -> None:
        gui = self.server.gui
        with self.session.lock:
            settings = self.session.settings
        # the Planner folder (status, Run/Pause/Step) stays on top; every other tool is
        # one click away in a tab
        tab_group = gui.add_tab_group(order=TABS_ORDER)  # below the Planner folder
        self.tabs = {name: tab_group.add_tab(name, icon) for name, icon in TABS}
        self.controls = c = Controls(gui, settings, self.scenes, settings_parent=self.tabs["Plan"])
        gui.add_html(LABEL_IDS_HTML)
        c.run.on_click(lambda _: self._command("run"))
        c.pause.on_click(lambda _: self.session.pause())
        c.step.on_click(lambda _: self._command("step"))
        c.reset.on_click(lambda _: self.apply_settings(
            scene=c.scene.value, strategy=c.strategy.value, seed=c.seed.value,
            budget=c.budget.value))
        for handle, key in ((c.scene, "scene"), (c.strategy, "strategy"), (c.seed, "seed"),
                            (c.budget, "budget")):
            handle.on_update(self._setting_changed(key))
        with self.tabs["Plan"], gui.add_folder("Tree", expand_by_default=False):
            self.shading = gui.add_dropdown(
                "Shading", SHADINGS, initial_value="none",
                hint="Colour nodes by the MCTS posterior mean μ or its uncertainty σ "
                "(dark purple low, yellow high; MCTS only)",
            )
            self.shadows = gui.add_checkbox(
                "Shadows", False,
                hint="Cast shadows in the 3-D view (off by default: a software renderer "
                "draws every frame about a quarter slower with them)")
            gui.add_markdown(LEGEND)
        self.shading.on_update(lambda _: self.render.wake())
        self.shadows.on_update(lambda _: self.server.scene.configure_default_lights(
            True, cast_shadow=bool(self.shadows.value)))
        self.server.scene.configure_default_lights(True, cast_shadow=False)
        with self.tabs["Inspect"]:
            self.failures = FailurePanel(gui, self.select_nodes)
            with gui.add_folder("Inspector"):
                self.select_input = gui.add_number("Select node", 0, step=1,
                                                   hint="Type a node id to inspect it")
                self.inspector = gui.add_markdown("No node selected.")
            self.select_input.on_update(self._on_select_input)
            with gui.add_folder("Last selection", expand_by_default=False):
                self.candidates = gui.add_markdown(selection_markdown(None, None, iteration=0))
            with gui.add_folder("Charts", expand_by_default=False):
                self.charts = Charts(gui)
        with self.tabs["Replay"]:
            self.scrubber = Scrubber(gui, on_frame=self._on_scrub_frame)
        with self.tabs["Execute"]:
            self.execution = ExecutionView(self)  # the Execution folder (execution_view)
        self.server.scene.on_click()(self._on_scene_click)

    def _build_extensions(self, project_dir: str | Path | None, anywhere: bool) -> None:
        """The builder and replay folders (issue 8)."""
        from hcsp_app.builder.files import FilePolicy
        from hcsp_app.builder.panel import BuilderPanel
        from hcsp_app.paths import REPO
        from hcsp_app.replay_view import ReplayPanel

        root = Path(project_dir) if project_dir is not None else REPO
        with self.tabs["Build"]:
            self.builder = BuilderPanel(self, files=FilePolicy(root, anywhere=anywhere))
        with self.tabs["Replay"]:
            self.replay = ReplayPanel(self)

    def _command(self, what: str) -> None:
        self.render.scrubbing = False
        if what == "run":
            self._selected = None  # follow the tree as it grows
            self.session.run()
        else:
            self.session.step(max(int(self.controls.step_iterations.value), 1))

    def _setting_changed(self, key: str) -> Any:
        def callback(event: viser.GuiEvent) -> None:
            if event.client is None:  # assigned from Python: nothing to do
                return
            value = event.target.value
            if key != "scene":
                self.apply_settings(**{key: value})
                return
            with self.session.lock:
                current = self.session.settings
            self.builder.confirm_discard(  # another scene file replaces the builder's draft
                f"Switching to {value}", lambda: self.apply_settings(scene=value),
                lambda: self.controls.show_settings(current))

        return callback

    def _on_select_input(self, event: viser.GuiEvent) -> None:
        if event.client is None:
            return
        value = self.select_input.value
        try:
            if int(value) != value:
                raise ValueError(f"a node id is an integer, got {value}")
            self.select_node(int(value))
        except ValueError as exc:
            self.notify(str(exc))

    def _on_scene_click(self, event: Any) -> None:
        if event.ray_origin is None or event.ray_direction is None:
            return
        node = self.tree_view.pick(np.asarray(event.ray_origin), np.asarray(event.ray_direction))
        if node is not None:
            self.select_node(node)

    def _on_scrub_frame(self, frame: Any) -> None:
        view = self.render.scene_view
        if view is not None and view.scene is self.scrubber.owner:  # not a reset scene's
            self.render.scrubbing = True
            view.show_frame(frame)

    # -- commands ------------------------------------------------------------------------

    def apply_settings(
        self,
        *,
        scene: str | Path | None = None,
        strategy: str | None = None,
        seed: float | None = None,
        budget: float | None = None,
    ) -> str | None:
        """Reset the session with new settings (None: keep); returns the error, if any.

        ``scene`` is a Scene dropdown label or a path. On bad input (a scene
        file with errors, a seed < 0, a budget < 1, ...) every tab gets a
        notification with the one-line error, the inputs go back to the
        session's settings, and the session stays as it was.
        """
        with self._settings_lock:
            try:
                path = None
                if scene is not None:
                    path = self.scenes.get(str(scene), Path(scene))
                self.session.reset(scene_path=path, strategy=strategy, seed=seed, budget=budget)
                error = None
            except (SceneError, ValueError, OSError) as exc:
                error = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
            with self.session.lock:
                settings = self.session.settings
            self.controls.show_settings(settings)
            if error is None:
                self._selected = None
                self.render.scrubbing = False
                self.scrubber.set_frames((), (), what="")  # stops playback of the old tree
                self.builder.sync()
        if error is not None:
            self.notify(error)
        self.render.wake()
        return error

    def select_node(self, node_id: int | None) -> None:
        """Inspect ``node_id`` (None: follow the newest node / the solution).

        Raises:
            ValueError: no such node in the current tree.
        """
        if node_id is not None:
            with self.session.lock:
                n = len(self.session.planner.tree)
            if not 0 <= int(node_id) < n:
                raise ValueError(f"no node {node_id}: the tree has nodes 0 to {n - 1}")
            node_id = int(node_id)
        self._selected = node_id
        self._highlighted = ()
        self.render.scrubbing = False
        if node_id is not None and self.select_input.value != node_id:
            self.select_input.value = node_id
        self.render.wake()

    def select_nodes(self, node_ids: Sequence[int]) -> None:
        """Highlight ``node_ids`` in the tree (a ring each) and inspect the first (the
        Failures folder's buttons call this).

        Raises:
            ValueError: one of them is not in the current tree.
        """
        ids = tuple(int(i) for i in node_ids)
        self.select_node(ids[0] if ids else None)
        self._highlighted = ids
        self.render.wake()

    @property
    def highlighted(self) -> tuple[int, ...]:
        """The nodes highlighted by :meth:`select_nodes` (cleared by :meth:`select_node`)."""
        return self._highlighted

    @property
    def selected(self) -> int | None:
        """The node the user chose (None: the inspector follows the newest node)."""
        return self._selected

    def notify(self, message: str, *, title: str = "hcsp") -> None:
        """Show ``message`` as a notification in every open tab (and keep it in ``notices``)."""
        self.notices.append(message)
        log.info("notification: %s", message)
        if self._closed:
            return
        for client in list(self.server.get_clients().values()):
            with contextlib.suppress(Exception):  # a tab that just closed
                client.add_notification(title, message, color="red", auto_close_seconds=12.0)

    # -- geometry for tests and tools ----------------------------------------------------

    def node_position(self, node_id: int) -> np.ndarray:
        """World position (m) of a drawn tree node (see :meth:`TreeView.node_position`)."""
        return self.tree_view.node_position(node_id)

    def node_screen_position(
        self,
        client_id: int,
        node_id: int,
        width_px: float | None = None,
        height_px: float | None = None,
    ) -> tuple[float, float] | None:
        """Where tree node ``node_id`` appears on a client's canvas, in pixels.

        Measured from the canvas's top-left corner (x right, y down), from the
        client's current camera, for a canvas of ``width_px`` x ``height_px``:
        pass the canvas's CSS size (e.g. playwright's viewport) to get CSS
        pixels to click at. They default to the size the client reports, its
        drawing buffer (device pixels: CSS pixels times ``devicePixelRatio``).
        None when the node is behind the camera or off the canvas, or the
        client or node is unknown.
        """
        client = self.server.get_clients().get(client_id)
        if client is None:
            return None
        cam = client.camera
        try:
            point = self.tree_view.node_position(node_id)
        except KeyError:
            return None
        return project_to_screen(
            point, position=cam.position, wxyz=cam.wxyz, fov=cam.fov,
            width=float(width_px if width_px is not None else cam.image_width),
            height=float(height_px if height_px is not None else cam.image_height),
        )

    def inspector_text(self) -> str:
        """The inspector's markdown for the node shown (for tests)."""
        return self.inspector.content

    # -- lifecycle ------------------------------------------------------------------------

    def close(self) -> None:
        """Stop playback, the render loop, the planner thread and the server."""
        if self._closed:
            return
        self._closed = True
        render = getattr(self, "render", None)
        if render is not None:
            render.stop()
        scrubber = getattr(self, "scrubber", None)
        if scrubber is not None:
            scrubber.stop()
        self.session.close()
        _quietly(self.server.stop)

    def serve_forever(self) -> None:
        """Block until Ctrl-C (KeyboardInterrupt), then :meth:`close`."""
        try:
            while not self._closed:
                time.sleep(0.5)
        except KeyboardInterrupt:
            pass
        finally:
            self.close()

    def __enter__(self) -> Workbench:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

