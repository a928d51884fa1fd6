"""The gate traversal domain of thesis §5.3 (Fig. 5.2).

A world is a list of one-dimensional walls at x = 1, 2, …, n, each covering
positions [0, 1]. A point crosses the walls left to right; a transition from
position p on wall i lands on wall i + 1 at p' ~ U[p − c, p + c] (clipped to
[0, 1]) and is valid when p' lies in an opening (a gate) of wall i + 1. The
planner only sees successes and failures, never the openings.

Conventions the thesis leaves open (documented in docs/experiments/gates.md):

* each wall lists gate, gap, gate, gap, gate, gap from position 0, so one
  opening always touches 0 and every world is solvable (along p ≈ 0);
* gate sizes are ``gate_fraction · Dirichlet(1, 1, 1)``, gap sizes
  ``(1 − gate_fraction) · Dirichlet(1, 1, 1)`` (gates cover 20 % of a wall);
* the start set is the whole left edge: the first sample is U[0, 1];
* one c for every wall count (default 0.12, chosen so the normalized
  strategy's 3-wall mean lands near the thesis's 289.9).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from hcsp.actions.general import RepetitionAction
from hcsp.core.action import ExpansionContext, PlanResult, PrimitiveAction, Sample
from hcsp.core.predicate import Predicate
from hcsp.core.state import State
from hcsp.core.trajectory import Trajectory

DEFAULT_C = 0.12


@dataclass(frozen=True, eq=False)
class GateWorld:
    """Walls and their openings.

    Attributes:
        openings: one array per wall of shape ``(gates, 2)``: ``[lo, hi]``
            intervals of open positions, in wall units (the wall is [0, 1]).
        c: half-width of a transition's sampling interval.
    """

    openings: tuple[np.ndarray, ...]
    c: float = DEFAULT_C

    @property
    def n_walls(self) -> int:
        return len(self.openings)

    def is_open(self, wall: int, p: float) -> bool:
        """Is position ``p`` of wall ``wall`` (1-based) inside an opening?"""
        ops = self.openings[wall - 1]
        return bool(np.any((ops[:, 0] <= p) & (p <= ops[:, 1])))

    def to_dict(self) -> dict:
        return {"c": self.c, "openings": [o.tolist() for o in self.openings]}


def generate_gate_world(
    n_walls: int,
    rng: np.random.Generator,
    *,
    c: float = DEFAULT_C,
    n_gates: int = 3,
    gate_fraction: float = 0.2,
    concentration: float = 1.0,
) -> GateWorld:
    """Draw a world as §5.3 describes (alternating gates and gaps from 0)."""
    if n_walls < 1 or n_gates < 1 or not 0.0 < gate_fraction <= 1.0:
        raise ValueError("need n_walls >= 1, n_gates >= 1 and 0 < gate_fraction <= 1")
    walls = []
    alpha = np.full(n_gates, concentration)
    for _ in range(n_walls):
        gates = gate_fraction * rng.dirichlet(alpha)
        gaps = (1.0 - gate_fraction) * rng.dirichlet(alpha)
        ops = np.empty((n_gates, 2))
        pos = 0.0
        for g in range(n_gates):
            ops[g] = (pos, pos + gates[g])
            pos += gates[g] + gaps[g]
        walls.append(ops)
    return GateWorld(tuple(walls), c)


def start_state() -> State:
    """Before the first wall; the start set is the whole left edge."""
    return State({"wall": [0]})


def passed_all(world: GateWorld) -> Predicate:
    """The goal set: the point has crossed the last wall."""
    return Predicate("passed_all_walls", lambda s: int(s.scalar("wall")) >= world.n_walls)


class GateMove(PrimitiveAction):
    """One transition to the next wall: sample p', valid if it lands in an opening."""

    type_name = "gate_move"

    def __init__(self, name: str, world: GateWorld) -> None:
        super().__init__(name)
        self.world = world

    def sample(self, source: State, rng: np.random.Generator, ctx: ExpansionContext) -> Sample:
        wall = int(source.scalar("wall"))
        if wall >= self.world.n_walls:
            return Sample(None, "already past the last wall")
        if "p" not in source.parts:
            p_new = float(rng.uniform(0.0, 1.0))
        else:
            p = source.scalar("p")
            c = self.world.c
            p_new = float(np.clip(rng.uniform(p - c, p + c), 0.0, 1.0))
        return Sample(State({"wall": [wall + 1], "p": [p_new]}))

    def plan(
        self, source: State, target: State, rng: np.random.Generator, ctx: ExpansionContext
    ) -> PlanResult:
        wall = int(target.scalar("wall"))
        p_new = target.scalar("p")
        p_old = source.scalar("p") if "p" in source.parts else p_new
        traj = Trajectory("p", [[wall - 1, p_old], [wall, p_new]], duration_s=1.0)
        if self.world.is_open(wall, p_new):
            return PlanResult(True, traj)
        return PlanResult(False, reason=f"p={p_new:.4f} hits wall {wall}")


def gate_hierarchy(world: GateWorld, *, name: str = "traverse") -> RepetitionAction:
    """Repetition(gate_move) until every wall is crossed."""
    return RepetitionAction(
        name, GateMove("move", world), passed_all(world), max_repeats=world.n_walls
    )
