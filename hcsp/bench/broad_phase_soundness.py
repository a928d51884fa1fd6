"""Does the sphere broad phase ever call a colliding configuration free? (pybullet decides).

:func:`compare_with_pybullet` draws configurations of one group of a scene's
robot, the rest of the state fixed, and asks both the broad phase
(:meth:`~hcsp.domains.manipulation.broad_phase.BroadPhase.certainly_free`, in
batches) and the exact checker
(:meth:`~hcsp.domains.manipulation.world.PybulletWorld.group_checker`, one by
one) about each:

* ``random``: uniform within the group's joint limits (the base: within the
  scene's workspace, any heading);
* ``near``: near contact: for random short segments whose ends pybullet
  labels differently, the contact crossing is bracketed by bisection and the
  bracket's ends and Gaussian jitters about them are kept (their distances to
  contact are a few mm of joint motion).

A *false free* is a configuration the broad phase calls free and pybullet
finds in collision: the broad phase promises zero.
"""

from __future__ import annotations

import time
from dataclasses import asdict, dataclass
from typing import Any

import numpy as np

from hcsp.core.state import State


@dataclass(frozen=True)
class Soundness:
    """Counts of one comparison (configurations; times in s).

    Attributes:
        group: the group checked; ``held``: the attached object, or None.
        random, near: configurations of each kind compared.
        colliding: of all compared, pybullet's collisions.
        free_by_filter: the broad phase's "free" answers.
        false_free: "free" answers pybullet calls colliding (must be 0).
        free_missed: free for pybullet, "ask pybullet" for the broad phase.
        filter_seconds, pybullet_seconds: time of both sides over all configurations.
    """

    group: str
    held: str | None
    random: int
    near: int
    colliding: int
    free_by_filter: int
    false_free: int
    free_missed: int
    filter_seconds: float
    pybullet_seconds: float

    def as_json(self) -> dict[str, Any]:
        """The fields as a plain dict."""
        return asdict(self)


def _sample(world: Any, group: str, rng: np.random.Generator, n: int) -> np.ndarray:
    if group == "base":
        x0, x1, y0, y1 = world.workspace
        return np.column_stack([rng.uniform(x0, x1, n), rng.uniform(y0, y1, n),
                                rng.uniform(-np.pi, np.pi, n)])
    space = world.space(group) if group != "gripper" else None
    if space is None:
        lo, hi = world.robot.gripper_range
        return rng.uniform(min(lo, hi), max(lo, hi), (n, 1))
    return rng.uniform(space.lower, space.upper, (n, space.lower.size))


def _clip(world: Any, group: str, q: np.ndarray) -> np.ndarray:
    if group == "arm":
        space = world.space("arm")
        return np.clip(q, space.lower, space.upper)
    if group == "gripper":
        lo, hi = world.robot.gripper_range
        return np.clip(q, min(lo, hi), max(lo, hi))
    return q


def near_contact(world: Any, check: Any, group: str, rng: np.random.Generator, n: int, *,
                 step: float = 0.3, bisections: int = 6, jitter: float = 0.004,
                 per_crossing: int = 6) -> np.ndarray:
    """About ``n`` configurations ``(n, d)`` within a few mm of joint motion of a contact.

    ``step``: the segments' typical length (rad or m per joint); ``bisections``
    halve the bracket that many times; ``jitter`` (rad or m) is the standard
    deviation of the ``per_crossing - 2`` Gaussian samples about its ends.
    """
    out: list[np.ndarray] = []
    have = tries = 0
    while have < n:
        tries += 256
        if tries > 200 * n + 10_000:
            raise ValueError(f"{group}: hardly any segment crosses a contact "
                             f"({have} near-contact configurations from {tries} segments)")
        a = _sample(world, group, rng, 256)
        b = _clip(world, group, a + rng.normal(0.0, step, a.shape))
        for qa, qb in zip(a, b, strict=True):
            ca, cb = check(qa) is None, check(qb) is None
            if ca == cb:
                continue
            lo, hi = (qa, qb) if ca else (qb, qa)  # lo free, hi colliding
            for _ in range(bisections):
                mid = 0.5 * (lo + hi)
                if check(mid) is None:
                    lo = mid
                else:
                    hi = mid
            extra = per_crossing - 2
            centers = np.where(rng.random((extra, 1)) < 0.5, lo, hi)
            jit = _clip(world, group, centers + rng.normal(0.0, jitter, centers.shape))
            out.append(np.vstack([lo, hi, jit]))
            have += per_crossing
            if have >= n:
                break
    return np.concatenate(out)[:n]


def compare_with_pybullet(world: Any, state: State, group: str, *, random: int = 60_000,
                          near: int = 40_000, seed: int = 0, batch: int = 64) -> Soundness:
    """Compare the broad phase with pybullet on ``random + near`` configurations of
    ``group`` (the rest as in ``state``) of a
    :class:`~hcsp.domains.manipulation.domain.ManipulationWorld`; ``batch``
    configurations per broad-phase call (about a long edge's worth)."""
    from hcsp.domains.manipulation.broad_phase import broad_phase

    rng = np.random.default_rng([seed, 26])
    check = world.collision.group_checker(state, group)
    Q = np.concatenate([_sample(world, group, rng, random),
                        near_contact(world, check, group, rng, near)])
    bp = broad_phase(world.collision, state, group)
    t0 = time.perf_counter()
    free = np.concatenate([bp.certainly_free(Q[i:i + batch]) for i in range(0, len(Q), batch)])
    t1 = time.perf_counter()
    check = world.collision.group_checker(state, group)
    colliding = np.array([check(q) is not None for q in Q])
    t2 = time.perf_counter()
    held = next(iter(state.attachments), None)
    return Soundness(group, held, random, near, int(colliding.sum()), int(free.sum()),
                     int((free & colliding).sum()), int((~free & ~colliding).sum()),
                     t1 - t0, t2 - t1)
