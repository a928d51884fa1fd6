"""Immutable configuration-space states (thesis §2.1: a point of C).

A :class:`State` is a point of the configuration space ``C``: named parts
(the robot's base pose, arm joints, gripper opening, each object's pose, or a
toy domain's coordinates), a set of symbolic facts, and grasp attachments.

A new state copies what it does not change (§2.2: "a state with the robot in a
different location can retain the full state of all other aspects"): the
``with_*`` methods return new states and share the untouched arrays.
"""

from __future__ import annotations

import hashlib
from collections.abc import Iterable, Iterator, Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np


def _frozen_array(value: Any) -> np.ndarray:
    """Return ``value`` as a read-only float64 array (a copy when needed)."""
    if _is_frozen(value):
        return value
    array = np.array(value, dtype=np.float64, copy=True)
    array.setflags(write=False)
    return array


def _is_frozen(value: Any) -> bool:
    """Can ``value`` be shared as is: a float64 array no one can write through?

    A read-only *view* of a writable array is not enough: its memory can still
    change through the base, so every base must be read-only too.
    """
    if not isinstance(value, np.ndarray) or value.dtype != np.float64:
        return False
    arr: Any = value
    while isinstance(arr, np.ndarray):
        if arr.flags.writeable:
            return False
        arr = arr.base
    return arr is None or isinstance(arr, bytes)


def same_bits(a: np.ndarray, b: np.ndarray) -> bool:
    """Bitwise equality of two arrays (shape and bytes), consistent with hashing them.

    ``np.array_equal`` would call ``0.0`` and ``-0.0`` equal while their bytes (and
    so :meth:`State.digest` and ``hash``) differ, and NaN unequal to itself.
    """
    return a.shape == b.shape and a.dtype == b.dtype and a.tobytes() == b.tobytes()


@dataclass(frozen=True)
class Attachment:
    """A grasped object rigidly attached to a robot link.

    Attributes:
        obj: name of the attached object (a part of the state).
        link: name of the robot link that holds it.
        T_link_obj: 4x4 homogeneous transform of the object in the link frame
            (metres), fixed at grasp time.
    """

    obj: str
    link: str
    T_link_obj: np.ndarray

    def __post_init__(self) -> None:
        object.__setattr__(self, "T_link_obj", _frozen_array(self.T_link_obj))

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, Attachment):
            return NotImplemented
        return (
            self.obj == other.obj
            and self.link == other.link
            and same_bits(self.T_link_obj, other.T_link_obj)
        )

    def __hash__(self) -> int:
        return hash((self.obj, self.link, self.T_link_obj.tobytes()))


class _ReadOnlyMap(Mapping[str, Any]):
    """A read-only mapping over a private dict."""

    __slots__ = ("_data",)
    _data: dict[str, Any]

    def __getitem__(self, key: str) -> Any:
        return self._data[key]

    def __iter__(self) -> Iterator[str]:
        return iter(self._data)

    def __len__(self) -> int:
        return len(self._data)

    # the dict's own views (read-only views: nothing can be assigned through them),
    # much faster than the generic Mapping versions on a hot path
    def __contains__(self, key: object) -> bool:
        return key in self._data

    def keys(self):  # type: ignore[override]
        return self._data.keys()

    def values(self):  # type: ignore[override]
        return self._data.values()

    def items(self):  # type: ignore[override]
        return self._data.items()

    def get(self, key: str, default: Any = None) -> Any:
        return self._data.get(key, default)


class _Parts(_ReadOnlyMap):
    """A read-only mapping of part name to read-only float64 array."""

    __slots__ = ()

    def __init__(self, data: Mapping[str, Any]) -> None:
        self._data = {str(k): _frozen_array(v) for k, v in data.items()}

    def __repr__(self) -> str:
        inner = ", ".join(f"{k}={np.round(v, 4).tolist()}" for k, v in self._data.items())
        return f"Parts({inner})"


class _Attachments(_ReadOnlyMap):
    """A read-only mapping of object name to :class:`Attachment`."""

    __slots__ = ()

    def __init__(self, data: Mapping[str, Attachment]) -> None:
        self._data = dict(data)

    def __repr__(self) -> str:
        return f"Attachments({self._data!r})"


@dataclass(frozen=True, eq=False)
class State:
    """An immutable point of configuration space.

    Attributes:
        parts: part name -> read-only float64 array. Units are the part's own:
            radians for revolute joints, metres for positions; an object pose
            is a 7-vector ``(x, y, z, qx, qy, qz, qw)`` in the world frame.
        facts: symbolic facts that hold in this state, e.g. ``"On(A,T)"``.
        attachments: object name -> :class:`Attachment` for grasped objects.
    """

    parts: Mapping[str, np.ndarray] = field(default_factory=dict)
    facts: frozenset[str] = frozenset()
    attachments: Mapping[str, Attachment] = field(default_factory=dict)

    def __post_init__(self) -> None:
        if not isinstance(self.parts, _Parts):
            object.__setattr__(self, "parts", _Parts(self.parts))
        object.__setattr__(self, "facts", frozenset(self.facts))
        if not isinstance(self.attachments, _Attachments):
            object.__setattr__(self, "attachments", _Attachments(self.attachments))

    # -- access -----------------------------------------------------------
    def __getitem__(self, name: str) -> np.ndarray:
        return self.parts[name]

    def get(self, name: str, default: Any = None) -> Any:
        return self.parts.get(name, default)

    def scalar(self, name: str) -> float:
        """The part ``name`` as a Python float (it must hold one value)."""
        return float(self.parts[name].reshape(-1)[0])

    # -- derivation -------------------------------------------------------
    def with_parts(self, **updates: Any) -> State:
        """A copy with the given parts replaced or added."""
        merged: dict[str, Any] = dict(self.parts)
        merged.update(updates)
        return State(merged, self.facts, self.attachments)

    def with_facts(self, add: Iterable[str] = (), remove: Iterable[str] = ()) -> State:
        """A copy with facts added and removed."""
        facts = (set(self.facts) - set(remove)) | set(add)
        return State(self.parts, frozenset(facts), self.attachments)

    def attach(self, attachment: Attachment) -> State:
        """A copy with ``attachment.obj`` held by ``attachment.link``."""
        atts = dict(self.attachments)
        atts[attachment.obj] = attachment
        return State(self.parts, self.facts, atts)

    def detach(self, obj: str) -> State:
        """A copy with ``obj`` no longer attached."""
        atts = {k: v for k, v in self.attachments.items() if k != obj}
        return State(self.parts, self.facts, atts)

    # -- comparison and serialisation ------------------------------------
    def __eq__(self, other: object) -> bool:
        if not isinstance(other, State):
            return NotImplemented
        if set(self.parts) != set(other.parts) or self.facts != other.facts:
            return False
        if dict(self.attachments) != dict(other.attachments):
            return False
        # bitwise, like digest() and hash(): 0.0 != -0.0, and NaN equals itself
        return all(same_bits(self.parts[k], other.parts[k]) for k in self.parts)

    def __hash__(self) -> int:
        return hash(self.digest())

    def digest(self) -> str:
        """A stable hex digest of the exact contents (bitwise for floats).

        Every field is written with a tag and its length, and arrays with their
        shape, so different states never produce the same byte stream.
        """
        h = hashlib.blake2b(digest_size=12)

        def field(tag: bytes, data: bytes) -> None:
            h.update(tag + len(data).to_bytes(8, "little") + data)

        for name in sorted(self.parts):
            array = self.parts[name]
            field(b"P", name.encode())
            field(b"S", np.asarray(array.shape, dtype="<i8").tobytes())
            field(b"D", np.ascontiguousarray(array, dtype="<f8").tobytes())
        for fact in sorted(self.facts):
            field(b"F", fact.encode())
        for obj in sorted(self.attachments):
            att = self.attachments[obj]
            field(b"A", obj.encode())
            field(b"L", att.link.encode())
            field(b"T", np.ascontiguousarray(att.T_link_obj, dtype="<f8").tobytes())
        return h.hexdigest()

    def to_dict(self) -> dict[str, Any]:
        """Plain-data form (lists and strings), for JSON and recordings."""
        return {
            "parts": {k: v.tolist() for k, v in self.parts.items()},
            "facts": sorted(self.facts),
            "attachments": {
                k: {"link": a.link, "T_link_obj": a.T_link_obj.tolist()}
                for k, a in self.attachments.items()
            },
        }

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> State:
        """Inverse of :meth:`to_dict`."""
        atts = {
            k: Attachment(k, v["link"], np.asarray(v["T_link_obj"]))
            for k, v in data.get("attachments", {}).items()
        }
        return cls(dict(data.get("parts", {})), frozenset(data.get("facts", ())), atts)
