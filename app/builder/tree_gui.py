"""The hierarchy as an indented tree of buttons, and the selected action's form.

viser has no tree widget: each action is a button (``name · type``; blue the
selected one, red with ``✖`` the one a validation error is in), and the
sub-actions of a container sit in an unlabelled folder beneath it, which
indents them. :class:`TreeWidget` rebuilds the buttons only when the tree's
shape changes and otherwise relabels and recolours them in place.
:class:`FormWidget` renders :func:`hcsp_app.builder.fields.fields_for`'s fields
and rebuilds only when the set of fields changes, so typing into an input
never loses its focus.
"""

from __future__ import annotations

import threading
from collections.abc import Callable
from typing import Any

import viser

from hcsp.scene import ACTIONS
from hcsp_app.builder.fields import Field, FieldContext, choice_text, fields_for
from hcsp_app.builder.model import ActionNode, Hierarchy


def row_label(name: str, type_name: str, *, error: bool) -> str:
    """A tree button's text, e.g. ``reach_glass · sampled_pose_set`` (``✖ ...`` if wrong)."""
    return f"{'✖ ' if error else ''}{name} · {type_name}"


class _Rebuilt:
    """A folder made afresh (at the same place: ``order`` in ``parent``) on every rebuild."""

    def __init__(self, gui: viser.GuiApi, parent: viser.GuiFolderHandle, label: str,
                 order: float, *, form: bool = False) -> None:
        self.gui, self.parent, self.label, self.order = gui, parent, label, order
        self.form = form
        self.folder: viser.GuiFolderHandle | None = None

    def fresh(self) -> viser.GuiFolderHandle:
        """The new folder (a viser form, whose Enter key submits, with ``form``)."""
        if self.folder is not None:
            self.folder.remove()
        with self.parent:
            add = self.gui.add_form if self.form else self.gui.add_folder
            self.folder = add(self.label, order=self.order)
        return self.folder


class TreeWidget:
    """The tree's buttons in a folder **Hierarchy**; ``on_select(uid)`` on a click."""

    def __init__(self, gui: viser.GuiApi, parent: viser.GuiFolderHandle, order: float,
                 on_select: Callable[[int], None]) -> None:
        self.gui = gui
        self._box = _Rebuilt(gui, parent, "Hierarchy", order)
        self.on_select = on_select
        self._shape: tuple | None = None
        self._buttons: dict[int, viser.GuiButtonHandle] = {}

    def draw(self, hierarchy: Hierarchy, selected: int | None, error_uid: int | None) -> None:
        """Show ``hierarchy`` with ``selected`` and ``error_uid`` marked."""
        rows = hierarchy.rows()
        shape = tuple((r.node.uid, r.depth, r.node.is_container) for r in rows)
        if shape != self._shape:
            self._rebuild(hierarchy)
            self._shape = shape
        for r in rows:
            button = self._buttons[r.node.uid]
            label = row_label(r.display_name, r.node.type, error=r.node.uid == error_uid)
            color = "red" if r.node.uid == error_uid else (
                "blue" if r.node.uid == selected else "gray")
            if button.label != label:
                button.label = label
            if button.color != color:
                button.color = color

    def _rebuild(self, hierarchy: Hierarchy) -> None:
        self._buttons = {}
        names = {r.node.uid: r.display_name for r in hierarchy.rows()}
        with self._box.fresh():
            if hierarchy.root is None:
                self.gui.add_markdown(
                    "*Empty: choose an **Action type** and press **Add root**.*")
            else:
                self._add(hierarchy.root, names)

    def _add(self, node: ActionNode, names: dict[int, str]) -> None:
        button = self.gui.add_button(row_label(names[node.uid], node.type, error=False),
                                     color="gray")
        button.on_click(lambda _event, uid=node.uid: self.on_select(uid))
        self._buttons[node.uid] = button
        if not node.is_container:
            return
        with self.gui.add_folder(""):  # an unlabelled folder: indents the sub-actions
            for kid in node.children():
                self._add(kid, names)
            if not node.children():
                self.gui.add_markdown("*(no sub-actions yet)*")


class FormWidget:
    """The selected action's name and parameter inputs in a form **Selected action**.

    ``on_name(uid, text)`` and ``on_field(uid, field, value)`` are called when the
    user commits an input (not when Python sets one). A dropdown, checkbox or number
    commits when changed; a text input (**Name** included) when the user presses
    Enter in the form, clicks **Apply edits**, or does anything else in the builder
    (:meth:`commit`), so typing a name is one edit, not one per key. (viser reports
    neither key presses nor leaving a field; its form's submit on Enter is the
    signal there is.) Each field's hint states its default.
    """

    def __init__(self, gui: viser.GuiApi, parent: viser.GuiFolderHandle, order: float, *,
                 on_name: Callable[[int, str], None],
                 on_field: Callable[[int, Field, Any], None]) -> None:
        self.gui = gui
        self._box = _Rebuilt(gui, parent, "Selected action", order, form=True)
        self.on_name = on_name
        self.on_field = on_field
        self._key: tuple | None = None
        self._header: Any = None
        self.inputs: dict[str, Any] = {}
        # typed inputs: label -> (handle, the value last committed, how to commit a value)
        self._typed: dict[str, tuple[Any, Any, Callable[[Any], None]]] = {}
        self._commit_lock = threading.Lock()

    def commit(self) -> bool:
        """Commit every typed input whose text differs from what was last committed;
        True when one did. (Reads the inputs' current values: viser has stored a
        client's typing before it runs any callback.)"""
        with self._commit_lock:
            due = [(label, h.value, call) for label, (h, last, call) in self._typed.items()
                   if h.value != last]
            for label, value, _ in due:
                h, _, call = self._typed[label]
                self._typed[label] = (h, value, call)
        for _, value, call in due:
            call(value)
        return bool(due)

    def invalidate(self) -> None:
        """Rebuild on the next :meth:`draw` (e.g. after an undo)."""
        self._key = None

    def draw(self, node: ActionNode | None, display_name: str, ctx: FieldContext) -> None:
        fields = fields_for(node, ctx) if node is not None else []
        key = None if node is None else (
            node.uid, node.type, tuple((f.label, f.widget, f.options) for f in fields))
        header = "" if node is None else \
            f"**{display_name}** · `{node.type}`  \n{ACTIONS.get(node.type).doc}"
        if key == self._key:
            if self._header is not None and self._header.content != header:
                self._header.content = header  # renamed
            return
        self._key = key
        self.inputs = {}
        with self._commit_lock:
            self._typed = {}
        with self._box.fresh() as form:
            if node is None:
                self._header = None
                self.gui.add_markdown("No action selected.")
                return
            self._header = self.gui.add_markdown(header)
            name = self.gui.add_text("Name", node.name or "", hint=(
                f"unique in the scene; blank: {display_name}; Enter applies"))
            self._typed["Name"] = (name, name.value,
                                   lambda v, uid=node.uid: self.on_name(uid, v))
            for f in fields:
                handle = self._input(f)
                self.inputs[f.label] = handle
                if f.widget in ("choice", "bool", "int", "float"):  # made at once
                    handle.on_update(lambda e, uid=node.uid, f=f, h=handle: self._user(
                        e, lambda: self.on_field(uid, f, h.value)))
                else:
                    self._typed[f.label] = (handle, handle.value,
                                            lambda v, uid=node.uid, f=f: self.on_field(uid, f, v))
            apply = self.gui.add_button("Apply edits", icon=viser.Icon.CHECK,
                                        hint="apply what was typed (as Enter does)")
        apply.on_click(lambda _: self.commit())
        form.on_submit(lambda _: self.commit())

    @staticmethod
    def _user(event: viser.GuiEvent, call: Callable[[], None]) -> None:
        if event.client is not None:  # set from Python: nothing to do
            call()

    def _input(self, f: Field) -> Any:
        gui, hint = self.gui, f.hint
        if f.widget == "int":
            return gui.add_number(f.label, int(f.value), step=1, hint=hint)
        if f.widget == "float":
            return gui.add_number(f.label, float(f.value), step=0.0001, hint=hint)
        if f.widget == "bool":
            return gui.add_checkbox(f.label, bool(f.value), hint=hint)
        if f.widget == "choice":
            return gui.add_dropdown(f.label, f.options,
                                    initial_value=choice_text(f.spec, f.value), hint=hint)
        return gui.add_text(f.label, f.text(), hint=hint)
