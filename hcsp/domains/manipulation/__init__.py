"""The manipulation backend (§3.2, §4): robot, collision world, IK, motion planning, samplers.

Importing the package registers the table-clearing pose samplers
(:mod:`hcsp.domains.manipulation.samplers_table`) in the sampled pose set action's
registry :data:`hcsp.domains.manipulation.samplers.SAMPLERS` beside the built-in ones,
so every user of the registry sees them (they need numpy only).
"""

from hcsp.domains.manipulation import samplers_table as _samplers_table  # registers its samplers

del _samplers_table
