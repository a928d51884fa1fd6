"""Symbolic task planning: the PDDL action of thesis §3.3.1, a package of its own.

* :mod:`hcsp.domains.symbolic.action` — :class:`PDDLAction`, the meta action
  (standard library only): plans cached per symbolic state, symbolic failures
  as failed edges;
* :mod:`hcsp.domains.symbolic.atoms` — ground atoms and goal formulas
  (standard library only); the geometric predicates that decide PDDL
  predicates from a state are registered by the domains that define them
  (:data:`hcsp.core.registry.GEOMETRIC_PREDICATES`);
* :mod:`hcsp.domains.symbolic.planner` — reading PDDL with ``unified_planning``
  and planning with Fast Downward (``up_fast_downward``), imported only when a
  PDDL task is read, never by importing this package;
* :mod:`hcsp.domains.symbolic.registration` — the ``pddl`` scene type, usable
  in any domain with geometric predicates.
"""
