"""A named test on a state: a goal set, a Repetition's ``until``, a transition rule."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

from hcsp.core.state import State


@dataclass(frozen=True)
class Predicate:
    """A named test on a state (a goal set, a transition rule)."""

    name: str
    test: Callable[[State], bool]

    def __call__(self, state: State) -> bool:
        return bool(self.test(state))
