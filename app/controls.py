"""The planner's GUI controls and the status text.

The labels here are the workbench's public surface (browser tests click
them): buttons **Run**, **Pause**, **Step**, **Reset**; number inputs
**Step iterations**, **Seed**, **Budget**; dropdowns **Scene**, **Strategy**;
and a status text with ``State: running|paused``, ``Iteration: <n>``,
``Nodes: <n>``, ``Failed: <n>``, ``Solved: yes|no`` and ``Updates: <n>`` (how
many GUI updates the render loop has pushed, to measure the update rate);
with worker processes (``hcsp app --workers N``) also ``In flight: <k> on <N>
workers`` (``on <N> Ray actors`` with ``--ray``).

:class:`Controls` only builds the widgets; :class:`hcsp_app.workbench.Workbench`
wires their callbacks to the session.
"""

from __future__ import annotations

import contextlib
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import viser

from hcsp_app.session_settings import STRATEGIES, SessionSettings


@dataclass(frozen=True)
class StatusLine:
    """What the status text shows (plain numbers, copied under the session lock)."""

    running: bool
    iteration: int
    nodes: int
    failed: int
    solved: bool
    done: bool
    updates: int
    budget: int
    in_flight: int = 0
    workers: int = 0
    backend: str = "local"
    schedule: str = ""

    def markdown(self) -> str:
        """The status text; each ``Name: value`` pair is plain text (no markup inside)."""
        state = "running" if self.running else "paused"
        if not self.running and self.done:
            why = "solved" if self.solved else "budget spent or nothing to expand"
            state += f" ({why})"
        return "  \n".join(
            [
                f"State: {state}",
                f"Iteration: {self.iteration} of {self.budget} · Nodes: {self.nodes} · "
                f"Failed: {self.failed}",
                f"Solved: {'yes' if self.solved else 'no'} · Updates: {self.updates}",
                *([f"In flight: {self.in_flight} on {self.workers} "
                   f"{'Ray actors' if self.backend == 'ray' else 'workers'}"
                   + (f" · Schedule: {self.schedule}" if self.schedule else "")]
                  if self.workers else []),
            ]
        )


def scene_choices(scenes_dir: Path, current: Path) -> dict[str, Path]:
    """Dropdown label -> scene file: every ``*.yaml`` in ``scenes_dir`` plus ``current``."""
    choices = {p.name: p.resolve() for p in sorted(Path(scenes_dir).glob("*.yaml"))}
    current = current.resolve()
    if current not in choices.values():
        label = current.name if current.name not in choices else str(current)
        choices[label] = current
    return choices


def scene_label(choices: dict[str, Path], path: Path) -> str:
    """The dropdown label of ``path`` (which must be among ``choices``)."""
    path = path.resolve()
    return next(k for k, v in choices.items() if v == path)


class Controls:
    """Planner buttons, settings and the status text, in two folders.

    Args:
        gui: where to add them (``server.gui``).
        settings: the session's current settings (initial values).
        scenes: dropdown label -> scene file (:func:`scene_choices`).
        settings_parent: the container of the Settings folder (e.g. a tab; None: after
            the Planner folder).
    """

    def __init__(
        self, gui: viser.GuiApi, settings: SessionSettings, scenes: dict[str, Path], *,
        settings_parent: Any = None,
    ) -> None:
        self.scenes = scenes
        with gui.add_folder("Planner"):
            self.status = gui.add_markdown("State: paused")
            self.run = gui.add_button("Run", icon=viser.Icon.PLAYER_PLAY)
            self.pause = gui.add_button("Pause", icon=viser.Icon.PLAYER_PAUSE)
            self.step = gui.add_button("Step", icon=viser.Icon.PLAYER_TRACK_NEXT)
            self.step_iterations = gui.add_number(
                "Step iterations", 1, min=1, max=1_000_000, step=1,
                hint="How many iterations one press of Step plans",
            )
        with settings_parent or contextlib.nullcontext(), gui.add_folder("Settings"):
            self.scene = gui.add_dropdown(
                "Scene", tuple(scenes), initial_value=scene_label(scenes, settings.scene_path)
            )
            self.strategy = gui.add_dropdown(
                "Strategy", STRATEGIES, initial_value=settings.strategy
            )
            self.seed = gui.add_number(
                "Seed", settings.seed, step=1, hint="The planner's seed (an integer >= 0)"
            )
            self.budget = gui.add_number(
                "Budget", settings.budget, step=1, hint="Most iterations to plan (>= 1)"
            )
            self.reset = gui.add_button("Reset", icon=viser.Icon.REFRESH)

    def add_scene(self, path: Path) -> str:
        """Make ``path`` a **Scene** choice (e.g. a file the builder saved); its label."""
        path = Path(path).resolve()
        for label, known in self.scenes.items():
            if known == path:
                return label
        label = path.name if path.name not in self.scenes else str(path)
        self.scenes[label] = path
        self.scene.options = tuple(self.scenes)
        return label

    def show_settings(self, settings: SessionSettings) -> None:
        """Make the inputs read ``settings`` (after a reset, or to undo bad input)."""
        self.scene.value = scene_label(self.scenes, settings.scene_path)
        self.strategy.value = settings.strategy
        self.seed.value = settings.seed
        self.budget.value = settings.budget
