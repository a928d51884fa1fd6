"""The scene's ``domain`` and ``defaults`` sections, edited as YAML in the Builder.

The hierarchy has a form per action; the world (the domain's type and
parameters: bodies, poses, gates, ...) and the planner defaults are edited as
one YAML text each in the Builder's **Domain and defaults** folder and applied
together (:meth:`hcsp_app.builder.panel.BuilderPanel.apply_sections`): the scene
loader validates the result — a changed domain builds a new world — and a bad
value is one line naming the key path; nothing changes. Text is read with
``yaml.safe_load`` only.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from typing import Any

import viser
import yaml

SECTIONS: tuple[str, ...] = ("domain", "defaults")
"""The top-level scene keys edited here, in the order shown."""


def section_text(value: Any) -> str:
    """``value`` as block YAML ("" for a missing section)."""
    if value is None:
        return ""
    return yaml.safe_dump(value, sort_keys=False, default_flow_style=None, allow_unicode=True)


def parse_section(text: str, key: str, source: str) -> Any:
    """The plain data ``text`` holds (None when blank).

    Raises:
        ValueError: not YAML; one line naming the file, the section and the line.
    """
    if not text.strip():
        return None
    try:
        return yaml.safe_load(text)
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f" at line {mark.line + 1}" if mark is not None else ""
        problem = getattr(exc, "problem", None) or type(exc).__name__
        raise ValueError(f"{source}: {key}: not YAML{where}: {problem}") from None


class SectionsWidget:
    """The **Domain and defaults** folder: a YAML text per section and **Apply**.

    Args:
        gui: the viser GUI.
        folder: the Builder folder (this one goes inside it at ``order``).
        on_apply: called with ``{section: text}`` when **Apply domain and
            defaults** is clicked.
    """

    def __init__(self, gui: viser.GuiApi, folder: Any, order: float,
                 on_apply: Callable[[Mapping[str, str]], Any]) -> None:
        with folder, gui.add_folder("Domain and defaults", order=order,
                                    expand_by_default=False):
            self.inputs = {
                key: gui.add_text(key.capitalize(), "", multiline=True, hint=hint)
                for key, hint in (
                    ("domain", "YAML: the domain type and its params (the world)"),
                    ("defaults", "YAML: strategy, seed, budget, time_limit"))}
            self.apply = gui.add_button("Apply domain and defaults",
                                        icon=viser.Icon.CHECK,
                                        hint="validate; a valid scene is planned afresh")
        self.apply.on_click(lambda _: on_apply(self.texts()))

    def texts(self) -> dict[str, str]:
        """The text of every section as typed."""
        return {key: str(handle.value) for key, handle in self.inputs.items()}

    def show(self, top: Mapping[str, Any]) -> None:
        """Show the sections of a draft's top-level data."""
        for key, handle in self.inputs.items():
            handle.value = section_text(top.get(key))
