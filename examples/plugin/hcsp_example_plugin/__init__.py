"""An example hcsp plugin: one pose sampler and one primitive action for the
manipulation domain, registered when this package is imported.

* pose sampler ``ring_grasp`` (:mod:`hcsp_example_plugin.samplers`): side
  grasps of an upright object from a fixed ring of approach directions;
* action type ``lift`` (:mod:`hcsp_example_plugin.lift`): raise the held object
  straight up by a sampled height.

Installed, the entry point ``example`` in the group ``hcsp.plugins`` makes every
``hcsp`` command import it; uninstalled (on ``sys.path``), ``--plugin
hcsp_example_plugin`` does. ``scenes/lift_glass.yaml`` uses both types.
"""

from hcsp_example_plugin import lift, samplers

__all__ = ["lift", "samplers"]
