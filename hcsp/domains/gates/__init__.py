"""The gate traversal domain of thesis §5.3 (Fig. 5.2), a package of its own:

* :mod:`hcsp.domains.gates.world` — the walls, the ``gate_move`` primitive, the
  goal predicate (numpy only);
* :mod:`hcsp.domains.gates.geometry` — where a state's point is drawn, for the
  workbench and the recorder;
* :mod:`hcsp.domains.gates.registration` — its scene types (imported by
  :mod:`hcsp.scene`).
"""

from hcsp.domains.gates.world import (
    DEFAULT_C,
    GateMove,
    GateWorld,
    gate_hierarchy,
    generate_gate_world,
    passed_all,
    start_state,
)

__all__ = [
    "DEFAULT_C",
    "GateMove",
    "GateWorld",
    "gate_hierarchy",
    "generate_gate_world",
    "passed_all",
    "start_state",
]
