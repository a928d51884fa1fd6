"""The Scrub folder: a slider over a path's frames, and playback in a thread.

The workbench hands :meth:`Scrubber.set_frames` the frames of the path being
scrubbed (:func:`hcsp.scene.frames.path_frames` of the solution, or of root →
selected node). Dragging **Scrub** or pressing **Play** calls ``on_frame``
with each frame shown; **Pause playback** stops the animation (the label
"Pause" belongs to the planner). Playback runs at ``Speed`` times the frames'
own clock (their ``t``, seconds), at most ``fps`` frames per second.
"""

from __future__ import annotations

import threading
import time
from collections.abc import Callable, Sequence
from typing import Any

import viser


class Scrubber:
    """Scrub slider, Play / Pause playback, and a line about the frame shown.

    Args:
        gui: where to add the folder (``server.gui``).
        on_frame: called with each frame the user scrubs or plays to (from a
            viser callback thread or the playback thread).

    Keyword Args:
        fps: most frames per second while playing.
    """

    def __init__(
        self, gui: viser.GuiApi, *, on_frame: Callable[[Any], None], fps: float = 30.0
    ) -> None:
        self.on_frame = on_frame
        self.fps = fps
        self.frames: Sequence[Any] = ()
        self.path: tuple[int, ...] = ()
        self.owner: object = None
        self._lock = threading.Lock()
        self._player: threading.Thread | None = None
        self._stop = threading.Event()
        with gui.add_folder("Scrub"):
            self.slider = gui.add_slider("Scrub", min=0, max=1, step=1, initial_value=0,
                                         disabled=True)
            self.play = gui.add_button("Play", icon=viser.Icon.PLAYER_PLAY)
            self.pause = gui.add_button("Pause playback", icon=viser.Icon.PLAYER_STOP)
            self.speed = gui.add_number("Speed", 1.0, min=0.05, max=100.0, step=0.05,
                                        hint="Playback speed (x real time)")
            self.info = gui.add_markdown("Nothing to scrub yet.")
        self.slider.on_update(self._on_slider)
        self.play.on_click(lambda _: self.start())
        self.pause.on_click(lambda _: self.stop())

    # -- content ------------------------------------------------------------------

    def set_frames(
        self, path: Sequence[int], frames: Sequence[Any], *, what: str, owner: object = None
    ) -> None:
        """Scrub ``frames`` (of the node path ``path``); the slider goes back to 0.

        ``owner`` (e.g. the scene the frames belong to) is kept as :attr:`owner`
        so a caller can tell stale frames from current ones.
        """
        self.stop()
        with self._lock:
            self.frames, self.path = tuple(frames), tuple(int(i) for i in path)
            self.owner = owner
        self.slider.value = 0
        self.slider.max = max(len(self.frames) - 1, 1)
        self.slider.disabled = len(self.frames) < 2
        if self.frames:
            last = self.frames[-1]
            self.info.content = (
                f"{what}: {len(self.path)} nodes, {len(self.frames)} frames, "
                f"{float(getattr(last, 't', 0.0)):.2f} s"
            )
        else:
            self.info.content = "Nothing to scrub yet."

    def show(self, index: int) -> None:
        """Show frame ``index`` (clamped) and move the slider there."""
        with self._lock:
            frames = self.frames
        if not frames:
            return
        index = min(max(int(index), 0), len(frames) - 1)
        self.slider.value = index
        self._emit(index)

    def _on_slider(self, event: viser.GuiEvent) -> None:
        if event.client is None:
            return  # assigned from Python: show() emits itself, set_frames shows nothing
        self._emit(int(self.slider.value))

    def _emit(self, index: int) -> None:
        with self._lock:
            frames = self.frames
        if not 0 <= index < len(frames):
            return
        frame = frames[index]
        node = getattr(frame, "node_id", "?")
        label = getattr(frame, "label", "")
        self.info.content = (
            f"Frame {index + 1} of {len(frames)} · t = {float(getattr(frame, 't', 0.0)):.2f} s"
            f" · node {node} · {label}"
        )
        self.on_frame(frame)

    # -- playback -----------------------------------------------------------------

    @property
    def playing(self) -> bool:
        return self._player is not None and self._player.is_alive()

    def start(self) -> None:
        """Play from the slider's position (from the start when at the end)."""
        if self.playing or len(self.frames) < 2:
            return
        self._stop.clear()
        self._player = threading.Thread(target=self._play, name="hcsp-playback", daemon=True)
        self._player.start()

    def stop(self) -> None:
        """Stop playing (the frame shown stays)."""
        self._stop.set()
        player = self._player
        if player is not None and player is not threading.current_thread():
            player.join(timeout=2.0)
        self._player = None

    def _play(self) -> None:
        with self._lock:
            frames = self.frames
        start = int(self.slider.value)
        if start >= len(frames) - 1:
            start = 0
        times = [float(getattr(f, "t", i)) for i, f in enumerate(frames)]
        if times[-1] - times[start] <= 0:  # no clock: one frame per tick
            times = [float(i) / self.fps for i in range(len(frames))]
        t0, wall0, index = times[start], time.monotonic(), start
        self.show(index)
        while not self._stop.wait(1.0 / self.fps) and index < len(frames) - 1:
            now = t0 + (time.monotonic() - wall0) * float(self.speed.value)
            while index < len(frames) - 1 and times[index + 1] <= now:
                index += 1
            self.show(index)
