"""Symbolic task planning for the PDDL action (thesis §3.3.1).

* :mod:`hcsp.symbolic.atoms` — ground atoms, the registry of *geometric
  predicates* (named functions of a state that decide a PDDL predicate from
  geometry) and goal formulas; only the standard library.
* :mod:`hcsp.symbolic.pddl` — reading PDDL with ``unified_planning`` and
  planning with Fast Downward (``up_fast_downward``). Those packages are
  imported only when a PDDL task is read, never by importing this package.

The meta action itself is :class:`hcsp.actions.pddl.PDDLAction` (core only);
scene files build it through the ``pddl`` action type
(:mod:`hcsp.scene.symbolic`).
"""
