"""The Builder's question before unsaved edits are dropped (a viser modal).

:class:`DiscardPrompt` asks **Discard edits** / **Keep editing** when a file
load or a Scene dropdown switch would replace a hierarchy with edits not yet
saved; :class:`hcsp_app.builder.panel.BuilderPanel` owns one and says whether
anything is unsaved.
"""

from __future__ import annotations

import contextlib
import threading
from collections.abc import Callable
from typing import Any


class DiscardPrompt:
    """One question at a time; a newer request replaces the pending answers.

    Args:
        gui: the viser GUI the modal opens in (every tab sees it).
    """

    def __init__(self, gui: Any) -> None:
        self.gui = gui
        self._lock = threading.Lock()
        self._open: tuple[Any, Callable[[], None], Callable[[], None]] | None = None

    @property
    def pending(self) -> bool:
        """A question is open."""
        return self._open is not None

    def ask(self, what: str, proceed: Callable[[], None], keep: Callable[[], None]) -> None:
        """Open the modal: **Discard edits** runs ``proceed``, **Keep editing** ``keep``;
        ``what`` says what would replace the edits (e.g. "Switching to gates_8.yaml")."""
        with self._lock:
            if self._open is not None:
                self._open = (self._open[0], proceed, keep)
                return
            with self.gui.add_modal("Unsaved builder edits") as modal:
                self.gui.add_markdown(f"{what} drops the edits made in the Builder since the "
                                      "scene was loaded or saved.")
                discard = self.gui.add_button("Discard edits", color="red")
                stay = self.gui.add_button("Keep editing")
            discard.on_click(lambda _: self.answer(True))
            stay.on_click(lambda _: self.answer(False))
            self._open = (modal, proceed, keep)

    def answer(self, discard: bool) -> None:
        """Close the modal and run the chosen callback (nothing if none is open)."""
        with self._lock:
            if self._open is None:
                return
            modal, proceed, keep = self._open
            self._open = None
            with contextlib.suppress(Exception):
                modal.close()
        (proceed if discard else keep)()
