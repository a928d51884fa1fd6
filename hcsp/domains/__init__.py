"""The domains, each a vertical package with its own actions, samplers, predicates
and scene registration: :mod:`~hcsp.domains.gates` (§5.3),
:mod:`~hcsp.domains.manipulation` (§3.2, ch. 4, §6.2) and
:mod:`~hcsp.domains.symbolic` (the PDDL action, §3.3.1). None imports another.
"""
