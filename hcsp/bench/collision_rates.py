"""Collision-query rates: our checker against a raw pybullet loop (for ``hcsp bench``).

Both run on the same :class:`~hcsp.domains.manipulation.world.PybulletWorld` client
and the same configurations, so their ratio says what our filtering and
bookkeeping cost.
"""

from __future__ import annotations

import time
from collections.abc import Sequence

import numpy as np

from hcsp.core.state import State
from hcsp.domains.manipulation.quiet_pybullet import pb
from hcsp.domains.manipulation.world import GROUPS, PybulletWorld


def raw_query_rate(world: PybulletWorld, configs: np.ndarray, *, batched: bool = False) -> float:
    """Checks per second of a bare loop on ``world``'s client (a baseline for benches).

    Each iteration sets the 7 arm joints with ``resetJointState`` one by one
    (``batched=True``: one ``resetJointStatesMultiDof`` call, as
    :class:`PybulletWorld` does), then runs ``performCollisionDetection`` and
    ``getContactPoints`` with no filtering. ``configs`` has shape (n, 7) (rad).
    """
    cid, body = world.client_id, world.robot_id
    idx = world._group_idx["arm"]
    configs = np.asarray(configs, dtype=float).tolist()
    t0 = time.perf_counter()
    if batched:
        for q in configs:
            pb.resetJointStatesMultiDof(body, idx, [[v] for v in q], physicsClientId=cid)
            pb.performCollisionDetection(physicsClientId=cid)
            pb.getContactPoints(physicsClientId=cid)
    else:
        for q in configs:
            for j, v in zip(idx, q, strict=True):
                pb.resetJointState(body, j, v, physicsClientId=cid)
            pb.performCollisionDetection(physicsClientId=cid)
            pb.getContactPoints(physicsClientId=cid)
    elapsed = time.perf_counter() - t0
    world._last = dict.fromkeys(GROUPS)
    world._current = None
    return len(configs) / elapsed


def checked_query_rate(world: PybulletWorld, states: Sequence[State]) -> float:
    """Checks per second of :meth:`PybulletWorld.collision` over ``states``."""
    t0 = time.perf_counter()
    for s in states:
        world.collision(s)
    return len(states) / (time.perf_counter() - t0)
