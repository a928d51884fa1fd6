"""The **Builder** folder of the workbench: edit, validate, plan, save and load hierarchies.

Its parts (labels are the public surface; browser tests use them):

* status text — ``Hierarchy: valid ...`` or ``✖ <action>: <key path>: <problem>``;
* **Hierarchy** — the tree (:class:`hcsp_app.builder.tree_gui.TreeWidget`): click an
  action to select it;
* **Selected action** — its **Name** and one input per parameter, generated from
  the registry's schemas (:mod:`hcsp_app.builder.fields`);
* **Edit** — dropdown **Action type** (every registered type of the scene's
  domain) with buttons **Add child** (**Add root** while the hierarchy is empty)
  and **Wrap in**; **Move up**, **Move down**,
  **Delete**; **New hierarchy** (the same world, an empty hierarchy);
* **Scene file** — text **Scene file**, buttons **Save** and **Load**.

A dropdown, checkbox or number is an edit when changed; typing into **Name** or a
text input is one edit when Enter is pressed, **Apply edits** clicked or
anything else done in the builder. Every edit is validated at once by the scene
loader (:class:`Validator`; its errors say what to do next); a
valid hierarchy goes straight to the planning session — the tree starts
afresh, so **Run** and **Step** plan what was built. While a run is in
progress a modal asks first (**Apply and reset** or **Undo edit**). An invalid
hierarchy is marked and not planned (the session keeps the last valid one).
"""

from __future__ import annotations

import contextlib
import threading
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import TYPE_CHECKING, Any

import viser

from hcsp.scene import ACTIONS, Scene, SceneError, load_scene
from hcsp_app.builder.fields import Field, FieldContext, apply_field, starter_params
from hcsp_app.builder.files import FilePolicy, PathError, rebase_file_refs, save_scene_data
from hcsp_app.builder.model import EditError, SceneDraft
from hcsp_app.builder.prompts import DiscardPrompt
from hcsp_app.builder.sections import SectionsWidget, parse_section
from hcsp_app.builder.tree_gui import FormWidget, TreeWidget
from hcsp_app.builder.validate import Validator, Verdict

if TYPE_CHECKING:
    from hcsp_app.workbench import Workbench


def palette(domain: str) -> tuple[str, ...]:
    """Every registered action type usable in ``domain``, containers first."""
    usable = [a for a in ACTIONS if a.domain in (None, domain)]
    return tuple(a.name for a in sorted(usable, key=lambda a: (a.primitive, a.name)))


class BuilderPanel:
    """The builder GUI of one workbench, on its session's scene.

    Args:
        bench: the workbench (its server, session, controls and notifications).
        files: where scene files may be saved and loaded.
    """

    def __init__(self, bench: Workbench, *, files: FilePolicy) -> None:
        self.bench = bench
        self.files = files
        self.gui = gui = bench.server.gui
        self._lock = threading.RLock()
        self._undo: SceneDraft | None = None
        self._modal: Any = None
        self.discard = DiscardPrompt(gui)
        self._saved: dict[str, Any] = {}
        with gui.add_folder("Builder", expand_by_default=True) as folder:
            self.status = gui.add_markdown("", order=1)
        self.tree = TreeWidget(gui, folder, 2, self.select)
        self.form = FormWidget(gui, folder, 3, on_name=self._on_name, on_field=self._on_field)
        with folder, gui.add_folder("Edit", order=4):
            self.type_menu = gui.add_dropdown("Action type", ("sequence",),
                                              hint="the palette: every registered action type")
            self.type_doc = gui.add_markdown("")
            self.add_child = gui.add_button("Add child", icon=viser.Icon.PLUS)
            self.wrap_in = gui.add_button("Wrap in", icon=viser.Icon.BOX,
                                          hint="put the selected action inside a new "
                                               "container of the chosen type")
            self.move_up = gui.add_button("Move up", icon=viser.Icon.ARROW_UP)
            self.move_down = gui.add_button("Move down", icon=viser.Icon.ARROW_DOWN)
            self.delete = gui.add_button("Delete", icon=viser.Icon.TRASH, color="red")
            self.new = gui.add_button("New hierarchy", icon=viser.Icon.FILE,
                                      hint="keep the world, start from an empty hierarchy")
        with folder, gui.add_folder("Scene file", order=5):
            self.path_input = gui.add_text("Scene file", "", hint=(
                "relative to the project folder; Save writes the hierarchy with its world "
                "and defaults, Load opens a scene"))
            self.save = gui.add_button("Save", icon=viser.Icon.DEVICE_FLOPPY)
            self.load = gui.add_button("Load", icon=viser.Icon.FOLDER_OPEN)
        self.sections = SectionsWidget(gui, folder, 6, self.apply_sections)
        self.type_menu.on_update(lambda _: self._show_type_doc())
        self.add_child.on_click(lambda _: self._edit(self._add))
        self.wrap_in.on_click(lambda _: self._edit(self._wrap))
        self.move_up.on_click(lambda _: self._edit(lambda: self._move(-1)))
        self.move_down.on_click(lambda _: self._edit(lambda: self._move(1)))
        self.delete.on_click(lambda _: self._edit(self._delete))
        self.new.on_click(lambda _: self._edit(self._new))
        self.save.on_click(lambda _: self.save_to(self.path_input.value))
        self.load.on_click(lambda _: self._load_clicked())
        with bench.session.lock:
            scene, path = bench.session.scene, bench.session.settings.scene_path
        self._adopt(scene, path)

    # -- state ------------------------------------------------------------------------

    def _adopt(self, scene: Scene, path: Path) -> None:
        """Edit ``scene`` (as the session plans it), saved to ``path`` by default."""
        with self._lock:
            self.draft = SceneDraft.from_data(scene.data)
            self._saved = self.draft.to_data()
            self.path = Path(path)
            self.validator = Validator(str(path), scene)
            self.ctx = FieldContext.of(scene)
            self.verdict = Verdict(scene)
            self.applied: Scene = scene
            root = self.draft.hierarchy.root
            self.selected: int | None = None if root is None else root.uid
            options = palette(self.draft.domain)
            self.type_menu.options = options
            if self.type_menu.value not in options:
                self.type_menu.value = options[0]
            self.path_input.value = self.files.shown(self.path)
            self.sections.show(self.draft.top)
            self.form.invalidate()
            self._show_type_doc()
            self._redraw()

    def sync(self) -> None:
        """Follow the session after the workbench loaded another scene (Scene, Reset)."""
        session = self.bench.session
        with session.lock:
            scene, path, replaying = session.scene, session.settings.scene_path, \
                session.replaying
        if scene is not self.applied and not replaying:
            self._adopt(scene, path)

    def select(self, uid: int | None) -> None:
        """Select action ``uid`` (its form opens; what was typed in the last one is
        applied first)."""
        self.form.commit()
        with self._lock:
            self.selected = uid
            self._redraw()

    def _redraw(self) -> None:
        h, v = self.draft.hierarchy, self.verdict
        if self.selected is not None and self.selected not in {n.uid for n in h}:
            self.selected = None
        self.tree.draw(h, self.selected, v.node_uid if not v.ok else None)
        label = "Add root" if h.root is None else "Add child"
        if self.add_child.label != label:
            self.add_child.label = label
        row = h.row(self.selected) if self.selected is not None else None
        self.form.draw(row.node if row else None, row.display_name if row else "", self.ctx)
        self.status.content = self._status_text()

    def _status_text(self) -> str:
        v = self.verdict
        if v.ok:
            return "Hierarchy: valid. **Run** and **Step** plan it."
        where = ""
        if v.node_uid is not None:
            where = f"**{self.draft.hierarchy.row(v.node_uid).display_name}**: "
        return (f"✖ {where}{v.message}  \n"
                "*Not planned: Run plans the last valid hierarchy.*")

    def _show_type_doc(self) -> None:
        name = str(self.type_menu.value)
        self.type_doc.content = f"`{name}`: {ACTIONS.get(name).doc}" if name in ACTIONS else ""

    # -- edits ------------------------------------------------------------------------

    def _edit(self, change: Callable[[], None]) -> None:
        """Make one edit, validate, redraw, and plan the result when valid (what was typed
        in the form and not applied yet goes first, as its own edit)."""
        self.form.commit()
        with self._lock:
            before = self.draft.snapshot()
            try:
                change()
            except EditError as exc:
                self.draft = before
                self.bench.notify(str(exc))
                return
            self.verdict = self._check()
            self._redraw()
            if self.verdict.ok and self.verdict.scene is not None:
                self._offer(before)

    def _check(self) -> Verdict:
        # the planner thread uses the same world: build the actions between its steps
        with self.bench.session.lock:
            return self.validator.check(self.draft)

    def _add(self) -> None:
        h, tname = self.draft.hierarchy, str(self.type_menu.value)
        parent = self.selected if h.root is not None else None
        if parent is None and h.root is not None:
            parent = h.root.uid
        node = h.add(parent, tname, starter_params(tname, self.ctx))
        taken = {r.display_name for r in h.rows()} | {r.node.name for r in h.rows()}
        name, k = tname, 2
        while name in taken:  # named after its type unless the user names it
            name, k = f"{tname}_{k}", k + 1
        h.rename(node.uid, name)
        self.selected = node.uid

    def _wrap(self) -> None:
        if self.selected is None:
            raise EditError("select the action to wrap first")
        self.selected = self.draft.hierarchy.wrap(self.selected, str(self.type_menu.value)).uid

    def _move(self, delta: int) -> None:
        if self.selected is None:
            raise EditError("select the action to move first")
        self.draft.hierarchy.move(self.selected, delta)

    def _delete(self) -> None:
        if self.selected is None:
            raise EditError("select the action to delete first")
        parent = self.draft.hierarchy.row(self.selected).parent
        self.draft.hierarchy.remove(self.selected)
        self.selected = None if parent is None else parent.uid

    def _new(self) -> None:
        self.draft = self.draft.empty_copy()
        self.selected = None

    def _on_name(self, uid: int, text: str) -> None:
        self._edit(lambda: self.draft.hierarchy.rename(uid, text))

    def _on_field(self, uid: int, field: Field, value: Any) -> None:
        def change() -> None:
            node = self.draft.hierarchy.find(uid)
            self.draft.hierarchy.replace_params(uid, apply_field(node, field, value, self.ctx))

        self._edit(change)

    # -- planning what was built --------------------------------------------------------

    def _offer(self, before: SceneDraft) -> None:
        """Plan the valid draft now, or ask first while a run is in progress."""
        session = self.bench.session
        with session.lock:
            running = session.running
        if not running and self._modal is None:
            self._plan(self.verdict.scene)
            return
        if self._undo is None:
            self._undo = before
        if self._modal is None:
            self._ask()

    def _ask(self) -> None:
        with self.gui.add_modal("A run is in progress") as modal:
            self.gui.add_markdown("Planning the edited hierarchy starts a new tree: the run "
                                  "in progress and its tree are dropped.")
            apply = self.gui.add_button("Apply and reset", color="red")
            undo = self.gui.add_button("Undo edit")
        apply.on_click(lambda _: self._answer(True))
        undo.on_click(lambda _: self._answer(False))
        self._modal = modal

    def _answer(self, apply: bool) -> None:
        with self._lock:
            if self._modal is None:
                return
            with contextlib.suppress(Exception):
                self._modal.close()
            self._modal = None
            if apply:
                if self.verdict.ok and self.verdict.scene is not None:
                    self._plan(self.verdict.scene)
            elif self._undo is not None:
                self.draft = self._undo
                self.verdict = self._check()
                self.form.invalidate()
                self._redraw()
            self._undo = None

    def apply_sections(self, texts: Mapping[str, str]) -> bool:
        """Replace the draft's ``domain`` / ``defaults`` with the YAML ``texts``; a valid
        scene is planned afresh with its defaults (a new domain: a new world, which
        later edits build in). A bad text or value is one notification; nothing
        changes. Refused while a run is in progress."""
        with self._lock:
            source = self.validator.source
            try:
                values = {k: parse_section(t, k, source) for k, t in texts.items()}
            except ValueError as exc:
                self.bench.notify(str(exc))
                return False
            with self.bench.session.lock:
                running = self.bench.session.running
            if running:
                self.bench.notify("pause the run first: a new domain or defaults starts a "
                                  "new tree")
                return False
            before = self.draft.snapshot()
            for key, value in values.items():
                self.draft.set_section(key, value)
            verdict = self._check()
            if not verdict.ok or verdict.scene is None:
                self.draft = before
                self.bench.notify(f"{source}: {verdict.message}")
                return False
            scene = verdict.scene
            if scene.data.get("domain") != before.top.get("domain"):
                self.validator = Validator(source, scene)  # edits now build in its world
                self.ctx = FieldContext.of(scene)
            self.verdict = verdict
            self.form.invalidate()
            self._redraw()
            self._plan(scene)
        d = scene.defaults
        self.bench.apply_settings(strategy=d.strategy, seed=d.seed, budget=d.budget)
        return True

    # -- unsaved edits ------------------------------------------------------------------

    @property
    def unsaved(self) -> bool:
        """The hierarchy differs from the file it was loaded from or last saved to."""
        with self._lock:
            return self.draft.to_data() != self._saved

    def confirm_discard(self, what: str, proceed: Callable[[], None],
                        keep: Callable[[], None]) -> None:
        """Run ``proceed`` now if nothing is unsaved, else ask first
        (:class:`hcsp_app.builder.prompts.DiscardPrompt`; **Keep editing** runs ``keep``)."""
        if self.unsaved:
            self.discard.ask(what, proceed, keep)
        else:
            proceed()

    def replan(self) -> None:
        """Plan the last valid hierarchy again (a fresh tree), e.g. after a replay."""
        with self._lock:
            self._plan(self.applied)

    def _plan(self, scene: Scene | None) -> None:
        if scene is None:
            return
        self.applied = scene
        self.bench.session.use_scene(scene, self.path)
        self.bench.select_node(None)

    # -- files ----------------------------------------------------------------------------

    def save_to(self, text: str) -> Path | None:
        """Save the hierarchy with its world to the file ``text`` names; the path saved."""
        self.form.commit()
        with self._lock:
            try:
                if not self.verdict.ok:
                    raise PathError(f"not saved: the hierarchy has errors ({self.verdict.message})")
                path = self.files.resolve(text)
                draft = self.draft.snapshot()  # files it names, relative to the new folder
                rebase_file_refs(draft.hierarchy, Path(self.validator.source).parent,
                                 path.parent)
                save_scene_data(draft.to_data(), path)
            except (PathError, ValueError) as exc:
                self.bench.notify(str(exc))
                return None
            self.draft = draft
            self._saved = draft.to_data()
            self.path = path
            self.validator.source = str(path)
            self.path_input.value = self.files.shown(path)
            self.form.invalidate()  # a rebased file name shows as saved
            self._redraw()
            label = self.bench.controls.add_scene(path)
            with self.bench.session.lock:
                self.bench.session.settings.scene_path = path
            self.bench.controls.scene.value = label
            self._tell(f"Saved {self.files.shown(path)}")
            return path

    def _load_clicked(self) -> None:
        text = str(self.path_input.value)
        self.confirm_discard(f"Loading {text}", lambda: self.load_from(text), lambda: None)

    def load_from(self, text: str) -> bool:
        """Open the scene file ``text`` names in the builder and the planner.

        A file with errors (unknown keys, bad values, ...) is one notification
        naming the file and key path, and nothing changes.
        """
        with self._lock:
            try:
                path = self.files.resolve(text)
                scene = load_scene(path)
            except (PathError, SceneError) as exc:
                self.bench.notify(str(exc))
                return False
            self.bench.controls.add_scene(path)
            self.bench.session.use_scene(scene, path)
            self.bench.controls.show_settings(self.bench.session.settings)
            self._adopt(scene, path)
            self.bench.select_node(None)
            self._tell(f"Loaded {self.files.shown(path)}")
            return True

    def _tell(self, message: str) -> None:
        for client in list(self.bench.server.get_clients().values()):
            with contextlib.suppress(Exception):
                client.add_notification("hcsp", message, color="green", auto_close_seconds=5.0)
