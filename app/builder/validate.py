"""Validation of a draft on every edit: the scene loader's own checks, in the draft's world.

:class:`Validator` runs :func:`hcsp.scene.scene_from_dict` on the draft's
data — the same checks ``hcsp plan`` makes, down to building every action and
resolving the root — but builds the actions in the world already built for
the scene (:meth:`hcsp.scene.Scene.built_domain`), so an edit costs
milliseconds, not a new pybullet world. The first problem comes back as a
:class:`Verdict` naming the action it is in (the deepest action whose mapping
holds the error's key path).
"""

from __future__ import annotations

import re
from dataclasses import dataclass

from hcsp.scene import BuiltDomain, Scene, SceneError, scene_from_dict
from hcsp_app.builder.model import SceneDraft


@dataclass(frozen=True)
class Verdict:
    """The outcome of validating a draft.

    Attributes:
        scene: the built scene when valid (ready to plan), else None.
        error: the first problem, else None.
        node_uid: the action the problem is in (None: valid, or not in an action).
    """

    scene: Scene | None
    error: SceneError | None = None
    node_uid: int | None = None

    @property
    def ok(self) -> bool:
        return self.error is None

    @property
    def message(self) -> str:
        """The problem without the file name, as what to do next where the builder can
        say it (:func:`advice`), after its key path ("" when valid)."""
        if self.error is None:
            return ""
        text = advice(self.error.key_path, self.error.message)
        return ": ".join(p for p in (self.error.key_path, text) if p)


_MISSING_KEY = re.compile(r"missing required key of action type '(?P<type>[^']+)'")
_TOO_FEW = re.compile(r"number of actions must be >= (?P<n>\d+), got \d+")
_MISSING_PARAM = re.compile(r"missing required parameter of action type '(?P<type>[^']+)'")


def advice(key_path: str, message: str) -> str:
    """The loader's ``message`` at ``key_path`` said as the builder's next step, e.g.
    "a repetition needs a child: choose an action type and press Add child"; other
    messages unchanged."""
    key = key_path.rpartition(".")[2]
    if m := _MISSING_KEY.fullmatch(message):
        what = "a child" if key == "child" else "sub-actions" if key == "children" else \
            f"its {key!r}"
        return (f"a {m['type']} needs {what}: select it, choose an action type and press "
                "Add child")
    if (m := _TOO_FEW.fullmatch(message)) and key == "children":
        return (f"needs at least {m['n']} sub-action{'s' if m['n'] != '1' else ''}: select "
                "it, choose an action type and press Add child")
    if m := _MISSING_PARAM.fullmatch(message):
        return (f"a {m['type']} needs {key!r}: fill it in under Selected action (its hint "
                "says what it takes)")
    return message


class Validator:
    """Validates drafts of one scene, reusing its world.

    Args:
        source: the file name errors are reported against (and PDDL files are
            found relative to).
        scene: the scene as loaded; its world is reused while the draft's
            ``domain`` section is unchanged.
    """

    def __init__(self, source: str, scene: Scene) -> None:
        self.source = source
        self._domain = scene.data.get("domain")
        self._built: BuiltDomain = scene.built_domain()

    def check(self, draft: SceneDraft) -> Verdict:
        """Validate and build ``draft`` (never raises for a bad draft)."""
        data = draft.to_data()
        if data.get("hierarchy") is None:
            error = SceneError(self.source, "hierarchy",
                               "empty: choose an action type and press Add root")
            return Verdict(None, error, None)
        built = self._built if data.get("domain") == self._domain else None
        try:
            scene = scene_from_dict(data, source=self.source, built=built)
        except SceneError as exc:
            node = draft.hierarchy.node_at(exc.key_path)
            return Verdict(None, exc, None if node is None else node.uid)
        return Verdict(scene)
