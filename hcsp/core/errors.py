"""The one error a scene can raise: :class:`SceneError`."""

from __future__ import annotations


class SceneError(ValueError):
    """A scene that cannot be loaded, with where the problem is.

    ``str(error)`` is one line, ``"<source>: <key path>: <message>"``, e.g.
    ``scenes/x.yaml: hierarchy.children[1].type: unknown action type 'foo'
    (known: automata, checkpoint, gate_move, guard, parallel, pddl, repetition, sequence)``. Empty
    parts are left out.

    Attributes:
        source: the file (or a label such as ``"<dict>"``) the scene came from.
        key_path: where in the scene, e.g. ``"domain.params.walls"``; for YAML
            syntax errors ``"line N"``; ``""`` for the file as a whole.
        message: what is wrong (one line).
    """

    def __init__(self, source: str, key_path: str, message: str) -> None:
        self.source = str(source)
        self.key_path = key_path
        self.message = " ".join(str(message).split())
        super().__init__(str(self))

    def __str__(self) -> str:
        return ": ".join(p for p in (self.source, self.key_path, self.message) if p)

    def __reduce__(self):  # keep pickling (multiprocessing) working
        return (type(self), (self.source, self.key_path, self.message))


class ParamError(ValueError):
    """Raised by a domain or action builder about one of its parameters.

    The loader reports it as a :class:`SceneError` at the parameter's key path
    (e.g. ``domain.params.bodies[2].urdf``).

    Attributes:
        key: the path below the builder's ``params``, e.g. ``"bodies[2].urdf"``.
        message: what is wrong (one line).
    """

    def __init__(self, key: str, message: str) -> None:
        self.key = key
        self.message = " ".join(str(message).split())
        super().__init__(f"{key}: {self.message}")

    def __reduce__(self):
        return (type(self), (self.key, self.message))
