"""The Execution folder: the robot executing while the planner plans, on the tree and in 3-D.

**Execute while planning** (a checkbox) attaches an
:class:`hcsp_app.executing.ExecutionDriver` to the session; **Traversal policy**
picks where the robot heads while no solution is known (conservative, greedy,
minimum expected edge traversals with dynamic b, or with **Fixed b**);
**Execution speed** scales the shared clock (1 = the planner's measured
iteration times, then real time). The text below them says where the robot
is (``Robot: at node 3`` or ``Robot: on edge 3 → 7 (42 %)``), the phase, the
policy, the clock and the edges traversed.

Drawn in :data:`ROBOT_RGB` (magenta, a colour neither the tree nor the world
uses otherwise):

* **on the tree**, a sphere at the node the robot stands at, or part-way along
  the drawn edge it walks (the orthogonal path parent → bar → child, by arc
  length, at the fraction of the edge's time behind it);
* **in the 3-D world**, a translucent ghost of the robot (a second copy of the
  robot's URDF; objects stay with the main view) in the configuration along
  the edge's trajectory at that fraction — the Scrub frame at the same share
  of the edge's time — or, for the gates, a magenta sphere for the point.
  The main robot keeps showing the planner's node.

Unticking hides both and detaches the executor; a Reset (or a new scene)
starts the robot again at the root. The render loop calls :meth:`prepare`
under the session lock and :meth:`draw` outside it, after the tree is drawn.
"""

from __future__ import annotations

import logging
import threading
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np
import viser

from hcsp.core.state import State
from hcsp_app.executing import POLICIES, ExecutionDriver, RobotPosition, make_policy

if TYPE_CHECKING:
    from hcsp.scene import Scene
    from hcsp_app.workbench import Workbench

log = logging.getLogger(__name__)

#: colour (RGB 0..255) of the executing robot: its tree marker and its ghost.
ROBOT_RGB = (230, 40, 200)
#: opacity of the ghost robot.
GHOST_OPACITY = 0.45
ROOT = "/execution"


def along(points: np.ndarray, fraction: float) -> np.ndarray:
    """The point ``fraction`` of the way (by length) along the polyline ``points`` (k, 3)."""
    pts = np.asarray(points, dtype=float)
    seg = np.linalg.norm(np.diff(pts, axis=0), axis=1)
    total = float(seg.sum())
    if total <= 0:
        return pts[0].copy()
    goal = min(max(float(fraction), 0.0), 1.0) * total
    ends = np.cumsum(seg)
    i = min(int(np.searchsorted(ends, goal)), len(seg) - 1)
    start = ends[i] - seg[i]
    f = (goal - start) / seg[i] if seg[i] > 0 else 0.0
    return pts[i] + f * (pts[i + 1] - pts[i])


@dataclass(frozen=True)
class _Prepared:
    """What :meth:`ExecutionView.draw` draws (copied under the session lock)."""

    position: RobotPosition | None
    down: bool  # the edge walked goes parent (at) -> child (toward)
    state: State | None
    scene: Scene


class _Ghost:
    """The executing robot in the 3-D world, under ``/execution/ghost``."""

    def __init__(self, server: viser.ViserServer, scene: Scene) -> None:
        self.scene = scene
        self.frame = server.scene.add_frame(f"{ROOT}/ghost", show_axes=False)
        self._urdf: Any = None
        self._point: viser.IcosphereHandle | None = None
        self._cfg: np.ndarray | None = None
        if scene.domain == "manipulation":
            from viser.extras import ViserUrdf

            from hcsp.domains.manipulation.urdf_models import load_urdf

            r, g, b = (c / 255 for c in ROBOT_RGB)
            self._urdf = ViserUrdf(server, load_urdf(scene.world.robot.urdf_path),
                                   root_node_name=f"{ROOT}/ghost",
                                   mesh_color_override=(r, g, b, GHOST_OPACITY))
            self._joints = self._urdf.get_actuated_joint_names()
        elif scene.domain == "gates":
            self._point = server.scene.add_icosphere(
                f"{ROOT}/ghost/point", radius=0.09, color=ROBOT_RGB, opacity=0.8,
                visible=False)

    def show(self, state: State) -> None:
        if self._urdf is not None:
            from hcsp.domains.manipulation.solution import joint_values

            values = joint_values(self.scene.world, state)
            cfg = np.array([values.get(n, 0.0) for n in self._joints])
            if self._cfg is None or not np.array_equal(cfg, self._cfg):
                self._urdf.update_cfg(cfg)
                self._cfg = cfg
        elif self._point is not None:
            from hcsp.domains.gates.geometry import gate_point, gate_xyz

            xy = gate_point(state)
            if xy is not None:
                self._point.position = gate_xyz(np.asarray(xy, dtype=float)[None, :])[0]
            self._point.visible = xy is not None

    @property
    def point(self) -> viser.IcosphereHandle | None:
        return self._point

    def remove(self) -> None:
        self.frame.remove()


class ExecutionView:
    """The Execution folder, the tree marker and the ghost robot of a :class:`Workbench`.

    Attributes:
        driver: the session-side :class:`ExecutionDriver`.
        toggle, policy, fixed_b, speed, status: the folder's widgets.
        marker_position: where the tree marker was last put (world frame, m;
            None while hidden).
    """

    def __init__(self, bench: Workbench) -> None:
        self.bench = bench
        self.driver = ExecutionDriver(bench.session)
        gui = bench.server.gui
        with gui.add_folder("Execution"):
            self.toggle = gui.add_checkbox(
                "Execute while planning", False,
                hint="A robot walks the tree while planning goes on (thesis ch. 6): after "
                "each iteration its clock advances by the iteration's measured duration")
            self.policy = gui.add_dropdown(
                "Traversal policy", POLICIES, initial_value="greedy",
                hint="Where the robot heads before a solution exists (§6.1)")
            self.fixed_b = gui.add_number("Fixed b", 1.5, min=1.0, step=0.1,
                                          hint="The branching factor b of 'fixed b' (>= 1)")
            self.speed = gui.add_number(
                "Execution speed", 1.0, min=0.001, step=0.1,
                hint="Clock seconds per second of planning or, after the solution, of wall "
                "time (1: real time)")
            self.status = gui.add_markdown("Robot: off")
        self.toggle.on_update(lambda _: self._apply())
        self.policy.on_update(lambda _: self._apply())
        self.fixed_b.on_update(lambda _: self._apply())
        self.speed.on_update(lambda _: self._apply_speed())
        self.marker_position: np.ndarray | None = None
        self._root = bench.server.scene.add_frame(ROOT, show_axes=False)
        self._marker: viser.IcosphereHandle | None = None
        self._marker_radius = 0.0
        self._ghost: _Ghost | None = None
        self._ghost_state: State | None = None
        self._prepared: _Prepared | None = None
        self._lag = False  # the robot is at a node the tree has not drawn yet
        self._moving = False  # the robot walks on its own (after the solution)
        self._lock = threading.Lock()

    # -- commands -------------------------------------------------------------------------

    def _apply(self) -> None:
        """Attach, detach or re-policy the driver from the widgets (a bad fixed b keeps
        the policy in use, with a notification)."""
        try:
            policy = make_policy(str(self.policy.value), float(self.fixed_b.value))
        except ValueError as exc:
            self.bench.notify(str(exc))
            policy = self.driver.policy
        if self.toggle.value:
            self.driver.enable(policy)
        else:
            self.driver.set_policy(policy)
            self.driver.disable()
        self._wake()

    def _apply_speed(self) -> None:
        try:
            self.driver.set_speed(float(self.speed.value))
        except ValueError as exc:
            self.bench.notify(str(exc))
            self.speed.value = self.driver.speed
        self._wake()

    def _wake(self) -> None:
        render = getattr(self.bench, "render", None)
        if render is not None:
            render.wake()

    @property
    def pending(self) -> bool:
        """The robot moves on its own (after the solution), or waits for the tree's redraw."""
        return self._moving or self._lag

    # -- frames -------------------------------------------------------------------------------

    def prepare(self) -> None:
        """Advance the real-time clock and copy what to draw (session lock held)."""
        session = self.bench.session
        self.driver.tick()
        self._moving = self.driver.moving
        pos = self.driver.position()
        down, state = True, None
        if pos is not None:
            tree = session.planner.tree
            down = pos.toward is None or tree[pos.toward].parent == pos.at
            last = self._prepared.position if self._prepared is not None else None
            if pos != last or self._ghost is None or self._ghost.scene is not session.scene:
                state = self.driver.robot_state(pos)
        self._prepared = _Prepared(pos, down, state, session.scene)

    def draw(self) -> None:
        """Send the text, the tree marker and the ghost (lock released, tree drawn)."""
        prep = self._prepared
        if prep is None:
            return
        with self._lock:
            pos = prep.position
            text = pos.markdown() if pos is not None else "Robot: off"
            if self.status.content != text:
                self.status.content = text
            self._draw_marker(pos, prep.down)
            self._draw_ghost(prep)

    def _draw_marker(self, pos: RobotPosition | None, down: bool) -> None:
        tree_view = self.bench.tree_view
        point = None
        self._lag = False
        if pos is not None:
            try:
                if pos.toward is None:
                    point = tree_view.node_position(pos.at)
                elif down:
                    point = along(tree_view.edge_points(pos.at, pos.toward), pos.fraction)
                else:
                    point = along(tree_view.edge_points(pos.toward, pos.at)[::-1], pos.fraction)
            except KeyError:  # the tree redraw is throttled: it shows the robot's nodes soon
                self._lag = True
                return
        if point is None:
            if self._marker is not None and self._marker.visible:
                self._marker.visible = False
            self.marker_position = None
            return
        radius = max(1.6 * tree_view.point_size, 0.012 * tree_view.panel.width)
        if self._marker is None or abs(radius - self._marker_radius) > 1e-9:
            if self._marker is not None:
                self._marker.remove()
            self._marker = self.bench.server.scene.add_icosphere(
                f"{ROOT}/tree_robot", radius=radius, color=ROBOT_RGB, position=point)
            self._marker_radius = radius
        elif self.marker_position is None or not np.array_equal(point, self.marker_position):
            self._marker.position = point
        if not self._marker.visible:
            self._marker.visible = True
        self.marker_position = point

    def _draw_ghost(self, prep: _Prepared) -> None:
        if prep.position is None:
            if self._ghost is not None and self._ghost.frame.visible:
                self._ghost.frame.visible = False
            return
        if self._ghost is None or self._ghost.scene is not prep.scene:
            if self._ghost is not None:
                self._ghost.remove()
            self._ghost, self._ghost_state = None, None
            try:
                self._ghost = _Ghost(self.bench.server, prep.scene)
            except Exception:  # a world we cannot draw: the tree marker still shows the robot
                log.exception("cannot draw the executing robot's ghost")
                return
        if prep.state is not None and prep.state is not self._ghost_state:
            self._ghost.show(prep.state)
            self._ghost_state = prep.state
        if not self._ghost.frame.visible:
            self._ghost.frame.visible = True

    @property
    def ghost(self) -> _Ghost | None:
        """The ghost robot (None until execution is first switched on)."""
        return self._ghost
